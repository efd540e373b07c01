"""The report's figures name what they show and draw honest intervals (issue #27): object, tilts, n and the CI
method in the titles, SR as k/n with an interval that is not zero-width at 100 %, no Rot interval below 5
episodes, the landing colour bar in contact seconds, each tip's own patch region, every text inside the figure."""

import numpy as np
import pytest
from matplotlib.text import Text

from eval.report.plots import landing_figure, patch_points_mm, per_tilt_figure, sr_rot_figure
from eval.report.results import Results
from tests.eval.report.test_report import journal


def texts_inside(fig) -> list[str]:
    """The texts of ``fig`` whose bounding box leaves the figure (empty when every text is inside)."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    box = fig.bbox
    out = []
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip():
            b = t.get_window_extent(r)
            if b.x0 < box.x0 - 1 or b.y0 < box.y0 - 1 or b.x1 > box.x1 + 1 or b.y1 > box.y1 + 1:
                out.append(t.get_text())
    return out


def all_text(fig) -> str:
    return "\n".join(t.get_text() for t in fig.findobj(Text))


@pytest.fixture()
def res(tmp_path):
    rows = [("stock", "cylinder", 0.0, 1.0 + 0.1 * i, 35.0, "timeout", i) for i in range(6)]
    rows += [("aligned", "cylinder", 0.0, 2.0, 35.0, "timeout", i) for i in range(3)]
    journal(tmp_path, rows, tips=["stock", "aligned"])
    return Results(tmp_path)


def test_sr_rot_names_what_it_shows_and_its_intervals_are_honest(res):
    import matplotlib.pyplot as plt

    fig = sr_rot_figure(res)
    text = all_text(fig)
    assert "cylinder" in text and "0°" in text and "n 3-6" in text and "Wilson" in text and "bootstrap" in text
    assert "6/6" in text and "3/3" in text  # SR as k/n
    assert texts_inside(fig) == []
    sr_ax, rot_ax = fig.axes[0], fig.axes[1]
    # SR 100 % at n 6: the Wilson interval reaches well below 100 % and is drawn (no zero-width bar)
    segs = [s for c in sr_ax.collections for s in getattr(c, "get_segments", lambda: [])()]
    lengths = sorted(float(abs(s[:, 1].max() - s[:, 1].min())) for s in segs)
    assert len(lengths) == 2 and lengths[0] > 20.0, lengths  # both tips at 100 %: [61, 100] and [44, 100]
    # Rot: an interval only for the n >= 5 tip (stock); the aligned tip (n 3) shows its episodes, no bar
    rot_segs = [s for c in rot_ax.collections for s in getattr(c, "get_segments", lambda: [])()]
    assert len(rot_segs) == 1 and rot_segs[0][:, 0].mean() == pytest.approx(0.0)
    plt.close(fig)


def test_per_tilt_names_what_it_shows(res):
    import matplotlib.pyplot as plt

    fig = per_tilt_figure(res)
    text = all_text(fig)
    assert "cylinder" in text and "palm tilts 0, 180°" in text and "n 3-6" in text and "Wilson" in text
    assert texts_inside(fig) == []
    plt.close(fig)


def test_landing_has_a_colour_bar_in_contact_seconds_and_each_tips_own_patch(res):
    import matplotlib.pyplot as plt

    import fingertips as ft

    fig = landing_figure(res)
    text = all_text(fig)
    assert "contact time per bin (s" in text and "cap counted as patch" in text and "designed patch" in text
    assert texts_inside(fig) == []
    # the colour bar's top is the densest bin's contact time: 6 episodes x (4 s / 2 samples) at one point
    cbar = fig.axes[-1]
    assert cbar.get_ylim()[1] == pytest.approx(12.0)
    teal = [
        line
        for a in fig.axes[:2]  # the stock tip's palmar and side views
        for line in a.get_lines()
        if line.get_linestyle() == "--"
    ]
    assert teal
    (yz,) = [line for line in fig.axes[0].get_lines() if line.get_linestyle() == "--"]
    y, z = yz.get_data()
    assert np.ptp(y) < 8.0 and np.ptp(z) < 8.0  # the stock cap (about 6 x 6 mm), not the 21 x 20 mm face
    cast = patch_points_mm(ft.preset("aligned"))
    assert np.ptp(cast[:, 1]) > 20.0 and np.ptp(cast[:, 2]) > 19.0
    plt.close(fig)

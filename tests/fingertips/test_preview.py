"""The fingertip preview (issue #27): titles inside the figure, orientation arrows, a scale bar, each tip's own
patch outlined, profiles of the palmar face that tell designs apart, and byte-identical files."""

import hashlib

import numpy as np
from matplotlib.text import Text

import fingertips as ft
from fingertips.preview import PROFILE_EXAGGERATION, preview_figure, profile, render_png


def _outside(fig) -> list[str]:
    """Texts leaving the figure (the 3-D axes' labels, whose 2-D extent matplotlib does not project, left out)."""
    from mpl_toolkits.mplot3d.art3d import Text3D

    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    out = []
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip() and not isinstance(t, Text3D):
            b = t.get_window_extent(r)
            if b.x0 < -1 or b.y0 < -1 or b.x1 > fig.bbox.x1 + 1 or b.y1 > fig.bbox.y1 + 1:
                out.append(t.get_text())
    return out


def test_preview_names_orientation_scale_patch_and_profiles(tmp_path):
    import matplotlib.pyplot as plt

    solids = [ft.build(ft.preset(n)) for n in ("stock", "aligned", "orth")]
    fig = preview_figure(solids)
    text = "\n".join(t.get_text() for t in fig.findobj(Text))
    for s in ("stock", "aligned", "orth", "+z finger", "+x palmar", "10 mm", "cap counted as patch", "designed patch"):
        assert s in text, s
    assert f"exaggerated {PROFILE_EXAGGERATION:g}x" in text
    assert _outside(fig) == []  # no title cut at the top (or anywhere)
    plt.close(fig)
    a, b = render_png(solids, tmp_path / "a.png"), render_png(solids, tmp_path / "b.png")
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()


def test_profiles_tell_aligned_and_orth_apart():
    """aligned (kx 25, ky 0) curves along the finger and is straight across; orth the other way round."""
    aligned, orth = (ft.build(ft.preset(n)).meshes()["outer"] for n in ("aligned", "orth"))

    def depth_at(mesh, axis, at_mm):
        pos, depth = profile(mesh, axis)
        return float(np.interp(at_mm, pos, depth))

    # a biconic of curvature 25 1/m sags 25 / 2 * (8 mm)^2 = 0.8 mm at 8 mm from the contact point
    assert abs(depth_at(aligned, 2, 8.0) - 0.8) < 0.2 and depth_at(aligned, 1, 8.0) < 0.1
    assert abs(depth_at(orth, 1, 8.0) - 0.8) < 0.2 and depth_at(orth, 2, 8.0) < 0.1

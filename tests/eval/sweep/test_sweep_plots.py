"""The sweep's figures read at 100 % zoom (issue 27 item 4): cell text >= 9 pt and clear of every marker and of
each other (bounding boxes from the rendered figure), markers inside the axes, colour bars that resolve small
values, colour ranges no narrower than the typical CI, and the prior map's promised points and titles."""

from __future__ import annotations

import numpy as np

from eval.sweep import make_sweep
from eval.sweep.plots import MIN_FONT, colour_range, heatmap_figure, prior_figure


def _rows(spec, search=False):
    """Synthetic result rows: every metric with a CI, Rot spread far inside its CI (1.47..1.52, CI +-0.3),
    grasp quality ~1e-5 m^2, some points off the patch, one infeasible point."""
    rng = np.random.default_rng(0)
    pts = spec.points() if not search else [(float(x), float(y)) for x, y in rng.uniform(-10, 50, (14, 2))]
    rows = []
    for i, (kx, ky) in enumerate(pts):
        r = {"name": f"p{i}", "kx": kx, "ky": ky, "feasible": not (kx == 50 and ky == 50), "n": 12}
        if not r["feasible"]:
            r.update(n=0, stage="fingertip", reason="skin")
            rows.append(r)
            continue
        vals = {
            "sr": 1.0,
            "rot": 1.47 + 0.05 * rng.uniform(),
            "ttt": 30 + rng.uniform(),
            "drift": 0.4 + 0.01 * rng.uniform(),
            "patch": 0.4 if ky < 0 else 0.9,
            "quality": 1e-5 * (1 + 0.1 * rng.uniform()),
        }
        half = {"sr": 0.1, "rot": 0.3, "ttt": 2.0, "drift": 0.05, "patch": 0.1, "quality": 2e-6}
        for k, v in vals.items():
            r[k], r[f"{k}_ci"] = v, [v - half[k], min(1.0, v + half[k]) if k == "sr" else v + half[k]]
        r["objective"], r["objective_ci"] = r["sr"], r["sr_ci"]
        rows.append(r)
    return rows


def _check(fig, n_texts_min):
    fig.canvas.draw()
    rend = fig.canvas.get_renderer()
    placed = 0
    for ax in fig.axes:
        if not ax.lines and not ax.texts:
            continue
        axbox = ax.get_window_extent(rend)
        marks = [ln.get_window_extent(rend) for ln in ax.lines]
        for m in marks:  # markers inside the axes, not clipped
            assert (
                axbox.x0 - 0.5 <= m.x0 and m.x1 <= axbox.x1 + 0.5 and axbox.y0 - 0.5 <= m.y0 and m.y1 <= axbox.y1 + 0.5
            )
        texts = [t for t in ax.texts if t.get_text()]
        boxes = [t.get_window_extent(rend) for t in texts]
        for t, b in zip(texts, boxes):
            assert t.get_fontsize() >= MIN_FONT
            assert not any(b.overlaps(m) for m in marks), t.get_text()
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                assert not boxes[i].overlaps(boxes[j]), (texts[i].get_text(), texts[j].get_text())
        placed += len(texts)
    assert placed >= n_texts_min
    sup = fig._suptitle.get_window_extent(rend)
    for ax in fig.axes:  # titles clear of the suptitle; no text of the figure clipped at its edges
        assert not ax.title.get_text() or not ax.title.get_window_extent(rend).overlaps(sup)
    fbox = fig.bbox
    for t in fig.findobj(lambda a: hasattr(a, "get_text") and hasattr(a, "get_window_extent")):
        if t.get_text() and t.get_visible():
            b = t.get_window_extent(rend)
            assert b.x0 >= fbox.x0 - 1 and b.x1 <= fbox.x1 + 1 and b.y0 >= fbox.y0 - 1 and b.y1 <= fbox.y1 + 1


def test_grid_heat_maps_are_readable_and_honest():
    spec = make_sweep(kx="-10:50:5", ky="-10:50:5", tilts="0,90,180")
    rows = _rows(spec)
    fig = heatmap_figure(spec, rows, best="p12")  # (20, 20): between the presets, next to flat's and sphere's
    _check(fig, n_texts_min=6 * 24 * 0.9)  # (nearly) every cell of every panel keeps its text
    lo, hi = colour_range(rows, "rot")
    assert hi - lo >= 0.6 - 1e-9  # Rot 1.47..1.52 with CIs +-0.3 does not fill the scale
    assert colour_range(rows, "sr", bounded=True) == (0.0, 1.0)
    labels = []
    for cax in fig.axes:
        if cax.get_label() == "<colorbar>":
            labels.append([t.get_text() for t in cax.get_yticklabels() if t.get_text()])
    q = labels[5]  # the grasp-quality bar: distinct ticks and a power of ten, not "0.000" everywhere
    assert len(set(q)) == len(q) >= 3
    offsets = [cax.yaxis.get_offset_text().get_text() for cax in fig.axes if cax.get_label() == "<colorbar>"]
    assert "10^{\u22125}" in offsets[5] or "10^{-5}" in offsets[5]
    off = [ln for ln in fig.axes[0].lines if "off patch" in (ln.get_label() or "")]
    assert len(off) == 5  # the ky = -10 row (5 cells): patch fraction 0.4


def test_search_heat_maps_keep_labels_apart():
    spec = make_sweep(kx="-10:50", ky="-10:50", search=True)
    rows = _rows(spec, search=True)
    _check(heatmap_figure(spec, rows, best="p0"), n_texts_min=6 * 8)


def test_priors_draw_the_points_and_keep_titles_apart():
    spec = make_sweep(kx="-10:50:5", ky="-10:50:5", tilts="0,90,180")
    rows = _rows(spec)
    fig = prior_figure(spec, rows)
    fig.canvas.draw()
    rend = fig.canvas.get_renderer()
    sup = fig._suptitle.get_window_extent(rend)
    fbox = fig.bbox
    maps = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(maps) == 3
    for ax in maps:
        assert not ax.title.get_window_extent(rend).overlaps(sup)
        pts = [ln for ln in ax.lines if "sweep's points" in ln.get_label()]
        assert len(pts) == 1 and len(pts[0].get_xdata()) == len(rows) == 25
        axbox = ax.get_window_extent(rend)
        for ln in ax.lines:
            m = ln.get_window_extent(rend)
            assert (
                axbox.x0 - 0.5 <= m.x0 and m.x1 <= axbox.x1 + 0.5 and axbox.y0 - 0.5 <= m.y0 and m.y1 <= axbox.y1 + 0.5
            )
    for t in fig.findobj(lambda a: hasattr(a, "get_text") and hasattr(a, "get_window_extent")):
        if t.get_text() and t.get_visible():
            b = t.get_window_extent(rend)
            assert b.x0 >= fbox.x0 - 1 and b.x1 <= fbox.x1 + 1 and b.y0 >= fbox.y0 - 1 and b.y1 <= fbox.y1 + 1, (
                t.get_text()
            )

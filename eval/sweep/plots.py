"""A sweep's pictures over the (kx, ky) plane (1/m; kx along X_c, the rolling direction, ky along Y_c).

- ``heatmaps.png``: SR, Rot, TTT, off-axis drift, patch fraction, grasp quality and each perturbation term of the
  objective per point, each cell annotated (9 pt, placed clear of every marker and of each other) with its value,
  the half-width of its 95 % interval (or only n where there is none) and n; infeasible points hatched grey;
  points whose patch fraction is below 70 % marked "off patch"; the best point framed red; the four cast presets
  (flat, sphere, aligned, orth) as markers named in the legend. Colour bars carry the unit and switch to
  scientific notation for small or large values; each colour range spans the values but at least the median
  95 % interval width (rates and fractions: 0..1), so differences inside the intervals do not fill the scale.
  A grid sweep draws cells; a search draws its points (smaller for fewer episodes: pruned).
- ``priors.png``: the analytic contact-geometry prior for the same objects (:func:`fingertips.analysis.analyze`):
  rolling mobility along X_c and along Y_c (the paper's mobility table) and the fingertip arc length s_f per
  object turn (mm), over the sweep's bounds, with the sweep's points as dots and the presets as markers.
Headless (Agg), no timestamps in the files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import fingertips as ft

from .options import SweepSpec
from .results import SHOWN

PRESET_MARKS = {n: ft.preset(n) for n in ft.CAST_PRESETS}
#: One marker per cast preset (legend, never a label on the map: nothing to clip or to cover a cell's text).
PRESET_SYMBOL = {"flat": "D", "sphere": "o", "aligned": "^", "orth": "v"}
MOBILITY = ("conformal", "low", "zero", "moderate", "nonzero", "high")
#: Smallest font on a sweep figure (pt): readable at 100 % zoom.
MIN_FONT = 9.0
_FONT = 9.0


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, dpi: int = 90) -> Path:
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    _plt().close(fig)
    return path


def _edges(values: list[float]) -> np.ndarray:
    v = np.asarray(sorted(values), float)
    if len(v) == 1:
        return np.array([v[0] - 2.5, v[0] + 2.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _presets(ax, xlim, ylim) -> list:
    """The four cast presets as small markers at their (kx, ky) (one symbol each, :data:`PRESET_SYMBOL`, named in
    the figure's legend); only those inside the axes. Returns the legend handles."""
    handles = []
    for name, s in PRESET_MARKS.items():
        if xlim[0] <= s.kx <= xlim[1] and ylim[0] <= s.ky <= ylim[1]:
            (h,) = ax.plot(
                s.kx,
                s.ky,
                linestyle="none",
                marker=PRESET_SYMBOL.get(name, "o"),
                ms=8,
                mfc="white",
                mec="black",
                mew=1.0,
                zorder=7,
                label=f"preset {name} ({s.kx:g}, {s.ky:g})",
            )
            handles.append(h)
    return handles


def _formatter():
    from matplotlib.ticker import ScalarFormatter

    f = ScalarFormatter(useMathText=True)
    f.set_powerlimits((-2, 3))
    return f


def typical_ci(rows: list[dict], key: str) -> float:
    """The typical width of a point's 95 % interval of ``key``: the median over the points that have one; where
    none has one (n below the bootstrap's minimum), the median of 2 x 1.96 x sd / sqrt(n) of their values; 0 when
    neither is known."""
    widths = []
    for r in rows:
        ci = r.get(f"{key}_ci") or [math.nan, math.nan]
        if r.get("n") and all(c is not None and math.isfinite(c) for c in ci):
            widths.append(ci[1] - ci[0])
    if widths:
        return float(np.median(widths))
    est = []
    for r in rows:
        v = (r.get("values") or {}).get(key) or []
        if len(v) >= 2:
            est.append(2 * 1.96 * float(np.std(v, ddof=1)) / math.sqrt(len(v)))
    return float(np.median(est)) if est else 0.0


def colour_range(rows: list[dict], key: str, bounded: bool = False) -> tuple[float, float]:
    """(vmin, vmax) of a heat map: 0..1 for a rate or fraction (``bounded``); else centred on the middle of the
    points' values with a span of at least :func:`typical_ci`, so differences inside the intervals never fill
    the colour scale."""
    if bounded:
        return 0.0, 1.0
    vals = [r[key] for r in rows if r.get("n") and r.get(key) is not None and math.isfinite(r[key])]
    if not vals:
        return 0.0, 1.0
    lo, hi = min(vals), max(vals)
    span = max(hi - lo, typical_ci(rows, key))
    if span <= 0:
        span = max(abs(hi) * 0.2, 1e-12)
    mid = (lo + hi) / 2
    vmin, vmax = mid - span / 2, mid + span / 2
    if lo >= 0 > vmin:  # a non-negative metric: the widened range starts at 0, never below
        vmin, vmax = 0.0, span
    return vmin, vmax


def _inside(inner, outer, pad: float = 0.0) -> bool:
    return (
        inner.x0 >= outer.x0 + pad
        and inner.x1 <= outer.x1 - pad
        and inner.y0 >= outer.y0 + pad
        and inner.y1 <= outer.y1 - pad
    )


def _place(ax, renderer, text: str, spots, box, obstacles: list, **kw):
    """Put ``text`` at the first of ``spots`` (data (x, y) or (x, y, dx_pt, dy_pt)) where its box lies inside
    ``box`` (display coordinates: the cell, or the axes) and meets none of ``obstacles`` (display bboxes: markers
    and the texts already placed); none fits: no text (the value stays in the colour and in points.csv)."""
    for spot in spots:
        x, y, dx, dy = (*spot, 0.0, 0.0) if len(spot) == 2 else spot
        t = ax.annotate(
            text, (x, y), xytext=(dx, dy), textcoords="offset points", ha="center", va="center", zorder=8, **kw
        )
        bb = t.get_window_extent(renderer)
        if _inside(bb, box, 1.0) and not any(bb.overlaps(o) for o in obstacles):
            obstacles.append(bb)
            return t
        t.remove()
    return None


def _panels(spec: SweepSpec) -> list[tuple[str, str, str, bool]]:
    """(key, label, unit, bounded 0..1) of every heat map: the rotation metrics and the perturbation terms."""
    out = [(k, lab, u, k in ("sr", "patch")) for k, lab, u in SHOWN]
    out += [(t.name, t.name, t.unit, t.binary) for t in spec.objective.perturb_terms]
    return out


def heatmap_figure(spec: SweepSpec, rows: list[dict], best: str | None = None):
    """The heat-map figure (see the module docstring), laid out and annotated; :func:`heatmaps` saves it."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    from .results import OFF_PATCH

    plt = _plt()
    grid_mode = spec.search is None
    xs, ys = spec.kx.values(), spec.ky.values()
    xe, ye = (
        (_edges(xs), _edges(ys))
        if grid_mode
        else (np.array([spec.kx.lo, spec.kx.hi]), np.array([spec.ky.lo, spec.ky.hi]))
    )
    pad_x, pad_y = 0.06 * (xe[-1] - xe[0]) + 1e-9, 0.06 * (ye[-1] - ye[0]) + 1e-9
    xlim = (xe[0] - (0 if grid_mode else pad_x), xe[-1] + (0 if grid_mode else pad_x))
    ylim = (ye[0] - (0 if grid_mode else pad_y), ye[-1] + (0 if grid_mode else pad_y))
    annotate = (grid_mode and len(xs) <= 8 and len(ys) <= 8) or (not grid_mode and len(rows) <= 40)
    panels = _panels(spec)
    ncols = 3
    nrows = math.ceil(len(panels) / ncols)
    aw = max(3.4, 0.8 * len(xs)) if grid_mode else 4.2
    ah = max(2.8, 0.68 * len(ys)) if grid_mode else 3.4
    fig = plt.figure(figsize=(ncols * (aw + 1.7), nrows * (ah + 1.1) + 1.3), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[len(panels) :]:
        ax.remove()
    handles: dict[str, object] = {}
    per_ax = []
    for ax, (key, label, unit, bounded) in zip(axes, panels):
        vmin, vmax = colour_range(rows, key, bounded)
        norm = plt.Normalize(vmin, vmax)
        cmap = plt.get_cmap("viridis_r" if key == "drift" else "viridis").with_extremes(bad="#dddddd")
        if grid_mode:
            z = np.full((len(ys), len(xs)), np.nan)
            for r in rows:
                if r.get("n") and r.get(key) is not None:
                    z[ys.index(r["ky"]), xs.index(r["kx"])] = r[key]
            im = ax.pcolormesh(xe, ye, np.ma.masked_invalid(z), cmap=cmap, norm=norm, shading="flat")
            for r in rows:
                if not r["feasible"]:
                    ix, iy = xs.index(r["kx"]), ys.index(r["ky"])
                    ax.fill_between(
                        [xe[ix], xe[ix + 1]], ye[iy], ye[iy + 1], color="#bbbbbb", hatch="xx", edgecolor="#888888", lw=0
                    )
        else:
            im = plt.cm.ScalarMappable(cmap=cmap, norm=norm)
            feas = [r for r in rows if r.get("n") and r.get(key) is not None and math.isfinite(r[key])]
            n_max = max((r["n"] for r in feas), default=0)
            for r in feas:
                full = r["n"] == n_max
                ax.plot(
                    r["kx"],
                    r["ky"],
                    linestyle="none",
                    marker="o",
                    ms=9 if full else 4 + 5 * r["n"] / n_max,
                    mfc=cmap(norm(r[key])),
                    mec="black" if full else "grey",
                    mew=0.6,
                    zorder=3,
                )
            for r in rows:
                if not r["feasible"]:
                    (h,) = ax.plot(
                        r["kx"],
                        r["ky"],
                        linestyle="none",
                        marker="x",
                        color="#777777",
                        ms=7,
                        zorder=2,
                        label="infeasible",
                    )
                    handles["infeasible"] = h
        for r in rows:  # off patch: most contact time outside the designed patch
            p = r.get("patch")
            if r.get("n") and p is not None and math.isfinite(p) and p < OFF_PATCH:
                if grid_mode:
                    ix, iy = xs.index(r["kx"]), ys.index(r["ky"])
                    at = (xe[ix] + 0.14 * (xe[ix + 1] - xe[ix]), ye[iy + 1] - 0.16 * (ye[iy + 1] - ye[iy]))
                    (h,) = ax.plot(
                        *at, linestyle="none", marker="h", ms=8, mfc="#ff7f0e", mec="black", mew=0.6, zorder=7
                    )
                else:
                    (h,) = ax.plot(
                        r["kx"],
                        r["ky"],
                        linestyle="none",
                        marker="h",
                        ms=15,
                        mfc="none",
                        mec="#ff7f0e",
                        mew=1.6,
                        zorder=4,
                    )
                h.set_label(f"off patch (patch fraction < {OFF_PATCH:.0%})")
                handles["off"] = h
        b = next((r for r in rows if r["name"] == best), None) if best is not None else None
        if b is not None:
            if grid_mode:
                ix, iy = xs.index(b["kx"]), ys.index(b["ky"])
                wx, wy = xe[ix + 1] - xe[ix], ye[iy + 1] - ye[iy]
                ax.add_patch(
                    Rectangle(
                        (xe[ix] + 0.04 * wx, ye[iy] + 0.04 * wy),
                        0.92 * wx,
                        0.92 * wy,
                        fill=False,
                        ec="red",
                        lw=2.0,
                        zorder=6,
                    )
                )
            else:
                ax.plot(b["kx"], b["ky"], linestyle="none", marker="s", ms=15, mfc="none", mec="red", mew=1.8, zorder=6)
            handles["best"] = Line2D(
                [], [], linestyle="none", marker="s", ms=10, mfc="none", mec="red", mew=1.8, label="best point"
            )
        for h in _presets(ax, xlim, ylim):
            handles[h.get_label()] = h
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_title(f"{label}{f' ({unit})' if unit else ''}", fontsize=10)
        ax.set_xlabel("kx (1/m, along X_c)", fontsize=_FONT)
        ax.set_ylabel("ky (1/m, along Y_c)", fontsize=_FONT)
        ax.tick_params(labelsize=_FONT)
        cb = fig.colorbar(im, ax=ax, fraction=0.05, pad=0.02, format=_formatter())
        cb.ax.tick_params(labelsize=_FONT)
        cb.ax.yaxis.get_offset_text().set_fontsize(_FONT)
        unknown = not bounded and typical_ci(rows, key) == 0.0
        cb.set_label(
            f"{label}{f' ({unit})' if unit else ''}" + ("; no CI known: range = the values'" if unknown else ""),
            fontsize=_FONT,
        )
        per_ax.append((ax, key, norm, cmap))
    objs = ", ".join(o.name for o in spec.grid.objects)
    tilts = ", ".join(f"{t:g}" for t in spec.grid.tilts)
    fig.suptitle(
        f"(kx, ky) {'grid sweep' if grid_mode else 'search'}: {objs} at tilts {tilts} deg, {spec.grid.episodes} "
        f"episodes per cell, cap {spec.grid.episode.cap_s:g} s\n"
        + ("cell: mean, ±95 % CI half-width (exact binomial for rates, bootstrap from n = 5), n; " if annotate else "")
        + "colour range: the values' range, widened to at least the median 95 % CI width",
        fontsize=10,
    )
    if handles:
        fig.legend(
            handles=list(handles.values()),
            loc="outside lower center",
            ncols=min(4, len(handles)),
            fontsize=_FONT,
            frameon=False,
        )
    if annotate:
        fig.canvas.draw()
        fig.set_layout_engine("none")
        renderer = fig.canvas.get_renderer()
        for ax, key, norm, _cmap in per_ax:
            _annotate(ax, renderer, rows, key, norm, grid_mode, xs, ys, xe, ye)
    return fig


def _cell_text(r: dict, key: str) -> str:
    v = r.get(key)
    if v is None or not math.isfinite(v):
        return "-"
    ci = r.get(f"{key}_ci") or [math.nan, math.nan]
    n = r.get(f"{key}_n", r["n"])
    if all(c is not None and math.isfinite(c) for c in ci):
        return f"{v:.2g}\n±{(ci[1] - ci[0]) / 2:.1g} n{n}"
    return f"{v:.2g}\nn{n}"


def _annotate(ax, renderer, rows, key, norm, grid_mode, xs, ys, xe, ye) -> None:
    """Each point's value text, placed clear of the markers and of each other (:func:`_place`)."""
    from matplotlib.transforms import Bbox

    obstacles = [ln.get_window_extent(renderer) for ln in ax.lines]
    axes_box = ax.get_window_extent(renderer)
    for r in rows:
        if not r["feasible"] and not grid_mode:
            continue
        if grid_mode:
            ix, iy = xs.index(r["kx"]), ys.index(r["ky"])
            corners = ax.transData.transform([(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])])
            box = Bbox(corners)
            hy = ye[iy + 1] - ye[iy]
            spots = [(r["kx"], r["ky"]), (r["kx"], r["ky"] - 0.22 * hy), (r["kx"], r["ky"] + 0.22 * hy)]
        else:
            box = axes_box
            spots = [
                (r["kx"], r["ky"], 0, -15),
                (r["kx"], r["ky"], 0, 15),
                (r["kx"], r["ky"], 30, 0),
                (r["kx"], r["ky"], -30, 0),
            ]
        if not r["feasible"]:
            _place(ax, renderer, "infeasible", spots, box, obstacles, fontsize=_FONT, color="#444444")
            continue
        if not r.get("n"):
            continue
        v = r.get(key)
        txt = _cell_text(r, key)
        frac = norm(v) if v is not None and math.isfinite(v) else 1.0
        dark = frac > 0.45 if key == "drift" else frac < 0.55  # viridis(_r) is dark there
        colour = "white" if (dark and grid_mode) else "black"
        _place(ax, renderer, txt, spots, box, obstacles, fontsize=_FONT, color=colour, linespacing=1.0)


def heatmaps(spec: SweepSpec, rows: list[dict], dest: Path, best: str | None = None) -> Path:
    """Write ``heatmaps.png`` (see the module docstring)."""
    return _save(heatmap_figure(spec, rows, best), dest / "heatmaps.png")


def analysis_objects(spec: SweepSpec) -> list:
    """The sweep's objects as analysis surfaces (cylinder and sphere by radius, box = cuboid face); meshes have
    no analytic prior and are left out."""
    from fingertips.analysis import ObjectSurface

    out = []
    for o in spec.grid.objects:
        if o.shape == "cylinder":
            out.append((o.name, ObjectSurface.named("cylinder", float(o.size[0]))))
        elif o.shape == "sphere":
            out.append((o.name, ObjectSurface.named("sphere", float(o.size[0]))))
        elif o.shape == "box":
            out.append((o.name, ObjectSurface.named("cuboid")))
    return out


def prior_maps(surf, gx: np.ndarray, gy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mobility along X_c and Y_c (indices into :data:`MOBILITY`) and s_f per object turn (mm, NaN = none) of
    the fingertips (kx, ky) = (gx[i], gy[j]) against ``surf``, NaN outside the envelope's curvature bounds.
    The same definitions as :func:`fingertips.analysis.analyze` (``mobility``, s_f = 2 pi / (K_o + K_f)_xx),
    evaluated on the grid without building a spec per point."""
    from fingertips.analysis import mobility
    from fingertips.spec import face_extents, max_curvature

    base = ft.custom(0.0, 0.0)
    u, v = face_extents(base)
    kx_max, ky_max = max_curvature(base)
    KX, KY = np.meshgrid(gx, gy)
    ok = (np.abs(KX) < kx_max) & (np.abs(KY) < ky_max) & ((KX * u) ** 2 + (KY * v) ** 2 < 0.95)
    mob_x = {float(k): MOBILITY.index(mobility(surf.kx, float(k))) for k in gx}
    mob_y = {float(k): MOBILITY.index(mobility(surf.ky, float(k))) for k in gy}
    mx = np.where(ok, np.vectorize(lambda k: mob_x[float(k)])(KX), np.nan)
    my = np.where(ok, np.vectorize(lambda k: mob_y[float(k)])(KY), np.nan)
    kxx = surf.kx + KX
    with np.errstate(divide="ignore", invalid="ignore"):
        sf = np.where(ok & (kxx > 1e-9), 2 * np.pi / kxx * 1e3, np.nan)
    return mx, my, sf


def prior_figure(spec: SweepSpec, rows: list[dict] | None = None, n: int = 61):
    """The prior-map figure (see the module docstring), or None when no object has an analytic surface. The dots
    are the sweep's points: ``rows``' (kx, ky) when given (what was evaluated), else the grid's points."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D

    objs = analysis_objects(spec)
    if not objs:
        return None
    plt = _plt()
    lo_x, hi_x = spec.kx.lo, spec.kx.hi
    lo_y, hi_y = spec.ky.lo, spec.ky.hi
    if hi_x - lo_x < 1e-9:
        lo_x, hi_x = lo_x - 5, hi_x + 5
    if hi_y - lo_y < 1e-9:
        lo_y, hi_y = lo_y - 5, hi_y + 5
    px, py = 0.05 * (hi_x - lo_x), 0.05 * (hi_y - lo_y)  # markers on the bounds stay inside the axes
    gx, gy = np.linspace(lo_x, hi_x, n), np.linspace(lo_y, hi_y, n)
    if rows is not None:
        pts = [(r["kx"], r["ky"]) for r in rows]
    else:
        pts = spec.points() if spec.search is None else []
    fig = plt.figure(figsize=(14.5, 3.9 * len(objs) + 1.2), layout="constrained")
    axes = fig.subplots(len(objs), 3, squeeze=False)
    cmap = ListedColormap(["#6a3d9a", "#cab2d6", "#eeeeee", "#a6cee3", "#b2df8a", "#33a02c"])
    norm = BoundaryNorm(np.arange(len(MOBILITY) + 1) - 0.5, len(MOBILITY))
    handles: dict[str, object] = {}
    for row, (name, surf) in enumerate(objs):
        mx, my, sf = prior_maps(surf, gx, gy)
        ext = (lo_x, hi_x, lo_y, hi_y)
        for col, (z, title) in enumerate(((mx, "rolling mobility along X_c"), (my, "rolling mobility along Y_c"))):
            ax = axes[row, col]
            im = ax.imshow(
                np.ma.masked_invalid(z),
                origin="lower",
                extent=ext,
                aspect="auto",
                cmap=cmap,
                norm=norm,
                interpolation="nearest",
            )
            cb = fig.colorbar(im, ax=ax, ticks=range(len(MOBILITY)), fraction=0.05, pad=0.02)
            cb.ax.set_yticklabels(MOBILITY, fontsize=_FONT)
            ax.set_title(f"{name}: {title}", fontsize=10)
        ax = axes[row, 2]
        cm = plt.get_cmap("magma").with_extremes(bad="#dddddd")
        im = ax.imshow(np.ma.masked_invalid(sf), origin="lower", extent=ext, aspect="auto", cmap=cm)
        cb = fig.colorbar(im, ax=ax, fraction=0.05, pad=0.02, format=_formatter())
        cb.ax.tick_params(labelsize=_FONT)
        cb.set_label("s_f per object turn (mm)", fontsize=_FONT)
        ax.set_title(f"{name}: s_f per object turn (mm; grey = none)", fontsize=10)
        for ax in axes[row]:
            if pts:
                (h,) = ax.plot(
                    [p[0] for p in pts],
                    [p[1] for p in pts],
                    linestyle="none",
                    marker="o",
                    ms=3.5,
                    color="black",
                    zorder=4,
                    label=f"the sweep's points ({len(pts)})",
                )
                handles["points"] = h
            for h in _presets(ax, (lo_x, hi_x), (lo_y, hi_y)):
                handles[h.get_label()] = h
            ax.set_xlim(lo_x - px, hi_x + px)
            ax.set_ylim(lo_y - py, hi_y + py)
            ax.set_facecolor("white")
            ax.set_xlabel("kx (1/m)", fontsize=_FONT)
            ax.set_ylabel("ky (1/m)", fontsize=_FONT)
            ax.tick_params(labelsize=_FONT)
    handles.setdefault(
        "grey",
        Line2D(
            [], [], linestyle="none", marker="s", ms=9, color="#dddddd", label="grey: outside the envelope / no s_f"
        ),
    )
    fig.legend(
        handles=list(handles.values()),
        loc="outside lower center",
        ncols=min(4, len(handles)),
        fontsize=_FONT,
        frameon=False,
    )
    fig.suptitle("Analytic contact-geometry prior (paper Sec. 2.3) for the sweep's objects", fontsize=11)
    return fig


def priors(spec: SweepSpec, dest: Path, rows: list[dict] | None = None, n: int = 61) -> Path | None:
    """Write ``priors.png`` (see the module docstring); None when no object has an analytic surface."""
    fig = prior_figure(spec, rows, n)
    return None if fig is None else _save(fig, dest / "priors.png")

"""A sweep's pictures over the (kx, ky) plane (1/m; kx along X_c, the rolling direction, ky along Y_c).

- ``heatmaps.png``: SR, Rot, TTT, off-axis drift, patch fraction and grasp quality per point, each cell
  annotated with its value, the half-width of its 95 % CI and n; infeasible points crossed out in grey; the
  four cast presets (flat, sphere, aligned, orth) marked. A grid sweep draws cells; a search draws its points
  (marker size grows with n, pruned points hollow).
- ``priors.png``: the analytic contact-geometry prior for the same objects (:func:`fingertips.analysis.analyze`):
  rolling mobility along X_c and along Y_c (the paper's mobility table) and the fingertip arc length s_f per
  object turn (mm), over the sweep's bounds.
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
MOBILITY = ("conformal", "low", "zero", "moderate", "nonzero", "high")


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


def _presets(ax, xlim, ylim) -> None:
    """The four cast presets: a hollow ring at their (kx, ky) (cell text stays readable) and their name."""
    for name, s in PRESET_MARKS.items():
        if xlim[0] <= s.kx <= xlim[1] and ylim[0] <= s.ky <= ylim[1]:
            ax.plot(s.kx, s.ky, marker="o", ms=24, mfc="none", mec="white", mew=1.6, zorder=5)
            ax.plot(s.kx, s.ky, marker="o", ms=24, mfc="none", mec="black", mew=0.6, zorder=5)
            ax.annotate(
                name,
                (s.kx, s.ky),
                xytext=(9, 9),
                textcoords="offset points",
                fontsize=7,
                zorder=6,
                bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.75),
            )


def _sweep_points(ax, spec) -> None:
    """The sweep's grid points as small dots (prior maps)."""
    if spec.search is None:
        pts = spec.points()
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=6, c="black", zorder=4)


def heatmaps(spec: SweepSpec, rows: list[dict], dest: Path, best: str | None = None) -> Path:
    """Write ``heatmaps.png`` (see the module docstring)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(12.5, 7.4))
    grid_mode = spec.search is None
    xs, ys = spec.kx.values(), spec.ky.values()
    xe, ye = (
        (_edges(xs), _edges(ys))
        if grid_mode
        else (np.array([spec.kx.lo, spec.kx.hi]), np.array([spec.ky.lo, spec.ky.hi]))
    )
    pad_x, pad_y = 0.04 * (xe[-1] - xe[0]) + 1e-9, 0.04 * (ye[-1] - ye[0]) + 1e-9
    xlim, ylim = (
        (xe[0] - (0 if grid_mode else pad_x), xe[-1] + (0 if grid_mode else pad_x)),
        (ye[0] - (0 if grid_mode else pad_y), ye[-1] + (0 if grid_mode else pad_y)),
    )
    annotate = grid_mode and len(xs) * len(ys) <= 64
    for ax, (key, label, unit) in zip(axes.ravel(), SHOWN):
        vals = [r.get(key) for r in rows if r.get("n")]
        vals = [v for v in vals if v is not None and math.isfinite(v)]
        vmin, vmax = (min(vals), max(vals)) if vals else (0.0, 1.0)
        if key == "sr":
            vmin, vmax = 0.0, 1.0
        if vmax - vmin < 1e-12:
            vmin, vmax = vmin - 0.5, vmax + 0.5
        cmap = plt.get_cmap("viridis_r" if key in ("drift",) else "viridis").with_extremes(bad="#dddddd")
        if grid_mode:
            z = np.full((len(ys), len(xs)), np.nan)
            for r in rows:
                if r.get("n") and r.get(key) is not None:
                    z[ys.index(r["ky"]), xs.index(r["kx"])] = r[key]
            im = ax.pcolormesh(xe, ye, np.ma.masked_invalid(z), cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
            for r in rows:
                cx, cy = r["kx"], r["ky"]
                if not r["feasible"]:
                    ix, iy = xs.index(cx), ys.index(cy)
                    ax.fill_between(
                        [xe[ix], xe[ix + 1]], ye[iy], ye[iy + 1], color="#bbbbbb", hatch="xx", edgecolor="#888888", lw=0
                    )
                    if annotate:
                        ax.text(cx, cy, "infeasible", ha="center", va="center", fontsize=6, color="#444444")
                elif annotate and r.get("n"):
                    v, ci = r.get(key), r.get(f"{key}_ci") or [math.nan, math.nan]
                    half = (ci[1] - ci[0]) / 2 if all(math.isfinite(c) for c in ci) else math.nan
                    txt = "-" if v is None or not math.isfinite(v) else f"{v:.2g}\n±{half:.1g} n{r['n']}"
                    frac = (v - vmin) / (vmax - vmin) if v is not None and math.isfinite(v) else 1.0
                    dark = frac > 0.45 if key == "drift" else frac < 0.55  # viridis(_r) is dark there
                    ax.text(cx, cy, txt, ha="center", va="center", fontsize=6, color="white" if dark else "black")
        else:
            im = None
            feas = [r for r in rows if r.get("n") and r.get(key) is not None and math.isfinite(r[key])]
            if feas:
                n_max = max(r["n"] for r in feas)
                full = [r for r in feas if r["n"] == n_max]
                part = [r for r in feas if r["n"] < n_max]
                im = ax.scatter(
                    [r["kx"] for r in full],
                    [r["ky"] for r in full],
                    c=[r[key] for r in full],
                    s=70,
                    cmap=cmap,
                    vmin=vmin,
                    vmax=vmax,
                    edgecolors="black",
                    linewidths=0.5,
                    zorder=3,
                )
                if part:
                    ax.scatter(
                        [r["kx"] for r in part],
                        [r["ky"] for r in part],
                        c=[r[key] for r in part],
                        s=[20 + 50 * r["n"] / n_max for r in part],
                        cmap=cmap,
                        vmin=vmin,
                        vmax=vmax,
                        marker="o",
                        edgecolors="grey",
                        linewidths=0.5,
                        alpha=0.8,
                        zorder=2,
                    )
            if len(feas) <= 40:
                for r in feas:
                    ci = r.get(f"{key}_ci") or [math.nan, math.nan]
                    half = (ci[1] - ci[0]) / 2 if all(math.isfinite(c) for c in ci) else math.nan
                    ax.annotate(
                        f"{r[key]:.2g}±{half:.1g} n{r['n']}",
                        (r["kx"], r["ky"]),
                        xytext=(0, -11),
                        textcoords="offset points",
                        ha="center",
                        fontsize=5.5,
                        zorder=4,
                    )
            bad = [r for r in rows if not r["feasible"]]
            if bad:
                ax.scatter([r["kx"] for r in bad], [r["ky"] for r in bad], marker="x", c="#777777", s=30, zorder=2)
            if im is None:
                im = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(vmin, vmax))
        if best is not None:
            b = next((r for r in rows if r["name"] == best), None)
            if b is not None:
                ax.plot(
                    b["kx"], b["ky"], marker="s", ms=14 if grid_mode else 12, mfc="none", mec="red", mew=1.6, zorder=6
                )
        _presets(ax, xlim, ylim)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_title(f"{label}{f' ({unit})' if unit else ''}", fontsize=10)
        ax.set_xlabel("kx (1/m, along X_c)", fontsize=8)
        ax.set_ylabel("ky (1/m, along Y_c)", fontsize=8)
        ax.tick_params(labelsize=7)
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03).ax.tick_params(labelsize=7)
    objs = ", ".join(o.name for o in spec.grid.objects)
    tilts = ", ".join(f"{t:g}" for t in spec.grid.tilts)
    fig.suptitle(
        f"(kx, ky) sweep: {objs} at tilts {tilts} deg, {spec.grid.episodes} episodes per cell, "
        f"cap {spec.grid.episode.cap_s:g} s; cell: value, ±95 % CI half-width, n; red square = best; "
        "rings = presets",
        fontsize=9,
    )
    fig.subplots_adjust(left=0.05, right=0.97, bottom=0.07, top=0.91, wspace=0.32, hspace=0.38)
    return _save(fig, dest / "heatmaps.png")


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


def priors(spec: SweepSpec, dest: Path, n: int = 61) -> Path | None:
    """Write ``priors.png`` (see the module docstring); None when no object has an analytic surface."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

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
    gx, gy = np.linspace(lo_x, hi_x, n), np.linspace(lo_y, hi_y, n)
    fig, axes = plt.subplots(len(objs), 3, figsize=(12.5, 3.3 * len(objs)), squeeze=False)
    cmap = ListedColormap(["#6a3d9a", "#cab2d6", "#eeeeee", "#a6cee3", "#b2df8a", "#33a02c"])
    norm = BoundaryNorm(np.arange(len(MOBILITY) + 1) - 0.5, len(MOBILITY))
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
            cb = fig.colorbar(im, ax=ax, ticks=range(len(MOBILITY)), fraction=0.046, pad=0.03)
            cb.ax.set_yticklabels(MOBILITY, fontsize=7)
            ax.set_title(f"{name}: {title}", fontsize=9)
        ax = axes[row, 2]
        cm = plt.get_cmap("magma").with_extremes(bad="#dddddd")
        im = ax.imshow(np.ma.masked_invalid(sf), origin="lower", extent=ext, aspect="auto", cmap=cm)
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03).ax.tick_params(labelsize=7)
        ax.set_title(f"{name}: s_f per object turn (mm; grey = none)", fontsize=9)
        for ax in axes[row]:
            _sweep_points(ax, spec)
            _presets(ax, (lo_x, hi_x), (lo_y, hi_y))
            ax.set_xlabel("kx (1/m)", fontsize=8)
            ax.set_ylabel("ky (1/m)", fontsize=8)
            ax.tick_params(labelsize=7)
    fig.text(0.5, 0.005, "dots: the sweep's points; rings: the presets", ha="center", fontsize=8)
    fig.suptitle("Analytic contact-geometry prior (paper Sec. 2.3) for the sweep's objects", fontsize=10)
    fig.subplots_adjust(
        left=0.05, right=0.95, bottom=0.12 / len(objs) + 0.02, top=1 - 0.1 / len(objs) - 0.02, wspace=0.35, hspace=0.45
    )
    return _save(fig, dest / "priors.png")

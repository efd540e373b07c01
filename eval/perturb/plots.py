"""The perturbation report's plots (PNG bytes, no timestamps: the same journal gives the same bytes).

- ``direction_<object>.png``: per fingertip a polar plot of the ramp threshold (N) against the push direction in
  the contact tangent plane (angle from +X_c toward +Y_c), one line per palm tilt, the 95 % CI as a band;
- ``direction_<object>_<tilt>.png``: the same with the fingertips overlaid, one tilt per figure;
- ``curves_<object>_<tilt>.png``: load-displacement curves along the contact axes (every start grasp thin, the
  median curve bold), per fingertip;
- ``pushes_<object>.png``: rotation kept and dropped rate against the push magnitude (x the object's weight).
"""

from __future__ import annotations

import io
import math

import numpy as np

from .frames import direction
from .summary import Summary

COLOURS = {
    "stock": "#7f7f7f",
    "aligned": "#1f77b4",
    "flat": "#2ca02c",
    "sphere": "#d62728",
    "orth": "#ff7f0e",
}
TILT_STYLES = ("-", "--", ":", "-.")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    _plt().close(fig)
    return buf.getvalue()


def _colour(tip: str, k: int) -> str:
    return COLOURS.get(tip, f"C{(k + 5) % 10}")


def tangent_cells(s: Summary, obj: str, tilt: float) -> list:
    """The ramp cells of (obj, tilt) in the tangent plane, by angle."""
    cells = [c for c in s.cells("ramp", obj, tilt) if s.angle(c) is not None]
    return sorted(cells, key=lambda c: s.angle(c))


def _polar_line(ax, s: Summary, cells, tip: str, colour: str, style: str, label: str) -> float:
    ang, mean, lo, hi = [], [], [], []
    for c in cells:
        n, m, a, b = s.mean(c, tip, "threshold")
        if n == 0:
            continue
        ang.append(math.radians(s.angle(c)))
        mean.append(m)
        lo.append(a if math.isfinite(a) else m)
        hi.append(b if math.isfinite(b) else m)
    if len(ang) < 2:
        return 0.0
    close = lambda v: np.asarray([*v, v[0]])  # noqa: E731
    th = close(ang)
    ax.plot(th, close(mean), style, color=colour, lw=1.8, label=label)
    ax.fill_between(th, close(lo), close(hi), color=colour, alpha=0.15, lw=0)
    return max(hi)


def _polar_axes(ax, top: float) -> None:
    ax.set_theta_zero_location("E")
    ax.set_theta_direction(1)
    ax.set_xticks(np.radians([0, 90, 180, 270]))
    ax.set_xticklabels(["+X_c", "+Y_c", "-X_c", "-Y_c"])
    ax.set_ylim(0, top * 1.08 if top > 0 else 1)
    ax.tick_params(labelsize=7)


def direction_per_tip(s: Summary, obj: str) -> bytes | None:
    plt = _plt()
    tips = [t for t in s.tips if any(tangent_cells(s, obj, tilt) for tilt in s.tilts)]
    if not tips:
        return None
    top = 0.0
    fig, axes = plt.subplots(
        1, len(tips), figsize=(3.1 * len(tips), 3.6), subplot_kw={"projection": "polar"}, squeeze=False
    )
    for k, tip in enumerate(tips):
        ax = axes[0][k]
        for j, tilt in enumerate(s.tilts):
            top = max(
                top,
                _polar_line(
                    ax, s, tangent_cells(s, obj, tilt), tip, _colour(tip, k), TILT_STYLES[j % 4], f"{tilt:g} deg"
                ),
            )
        ax.set_title(tip, fontsize=10)
    for k in range(len(tips)):
        _polar_axes(axes[0][k], top)
    if axes[0][-1].get_legend_handles_labels()[0]:
        axes[0][-1].legend(
            loc="lower left", bbox_to_anchor=(0.85, -0.12), fontsize=7, title="palm tilt", title_fontsize=7
        )
    fig.suptitle(
        f"{obj}: ramp threshold (N) vs push direction in the contact tangent plane (mean, 95 % CI)", fontsize=10
    )
    fig.tight_layout()
    return _png(fig)


def direction_overlaid(s: Summary, obj: str, tilt: float) -> bytes | None:
    plt = _plt()
    cells = tangent_cells(s, obj, tilt)
    if not cells:
        return None
    fig = plt.figure(figsize=(4.8, 4.6))
    ax = fig.add_subplot(projection="polar")
    top = 0.0
    for k, tip in enumerate(s.tips):
        top = max(top, _polar_line(ax, s, cells, tip, _colour(tip, k), "-", tip))
    _polar_axes(ax, top)
    n = max((s.mean(c, t, "threshold")[0] for c in cells for t in s.tips), default=0)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower left", bbox_to_anchor=(0.92, -0.1), fontsize=8)
    ax.set_title(
        f"{obj}, palm tilt {tilt:g} deg: threshold (N) vs direction\n(n <= {n} grasps per tip, 95 % CI)", fontsize=9
    )
    fig.tight_layout()
    return _png(fig)


def curves(s: Summary, obj: str, tilt: float) -> bytes | None:
    plt = _plt()
    names = [c for c in ("+X", "-X", "+Y", "-Y", "+Z", "-Z")]
    cells = [c for c in s.cells("ramp", obj, tilt) if c.direction in names]
    if not cells:
        return None
    fig, axes = plt.subplots(1, len(cells), figsize=(2.9 * len(cells), 3.0), squeeze=False)
    for i, c in enumerate(cells):
        ax = axes[0][i]
        for k, tip in enumerate(s.tips):
            raw = s.raw(c, tip)
            if not raw:
                continue
            col = _colour(tip, k)
            grid = np.linspace(0, max(max(r["curve_load"]) for r in raw.values()), 60)
            ys = []
            for r in raw.values():
                L, x = np.asarray(r["curve_load"]), np.asarray(r["curve_disp"])
                ax.plot(x, L, color=col, lw=0.4, alpha=0.35)
                ys.append(np.interp(grid, L, x, right=np.nan))
            med = np.nanmedian(np.asarray(ys), axis=0) if ys else None
            if med is not None:
                ax.plot(med, grid, color=col, lw=1.8, label=tip)
        ax.set_title(f"{c.direction}", fontsize=9)
        ax.set_xlabel("displacement along the push (mm)", fontsize=7)
        if i == 0:
            ax.set_ylabel("load (N)", fontsize=8)
        ax.tick_params(labelsize=7)
    if axes[0][-1].get_legend_handles_labels()[0]:
        axes[0][-1].legend(fontsize=7)
    fig.suptitle(
        f"{obj}, palm tilt {tilt:g} deg: load-displacement curves (thin: each grasp; bold: median)", fontsize=9
    )
    fig.tight_layout()
    return _png(fig)


def pushes(s: Summary, obj: str) -> bytes | None:
    plt = _plt()
    cells = s.cells("push", obj)
    if not cells:
        return None
    w = s.weights.get(obj) or 1.0
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    for k, tip in enumerate(s.tips):
        for j, tilt in enumerate(s.tilts):
            cs = [c for c in cells if c.tilt == tilt]
            xs, kept, dropped = [], [], []
            for c in cs:
                n, m, _lo, _hi = s.mean(c, tip, "rot_kept")
                nd, dr, _a, _b = s.mean(c, tip, "dropped")
                if nd == 0:
                    continue
                xs.append(c.magnitude / w)
                kept.append(m)
                dropped.append(dr)
            if xs:
                st = TILT_STYLES[j % 4]
                a1.plot(xs, kept, st, marker="o", ms=3, color=_colour(tip, k), label=f"{tip} {tilt:g}")
                a2.plot(xs, dropped, st, marker="o", ms=3, color=_colour(tip, k))
    a1.set_xlabel("push magnitude (x object weight)")
    a1.set_ylabel("rotation kept (turns / unpushed)")
    a2.set_xlabel("push magnitude (x object weight)")
    a2.set_ylabel("dropped (fraction)")
    if a1.get_legend_handles_labels()[0]:
        a1.legend(fontsize=6, ncol=2)
    fig.suptitle(f"{obj}: random pushes while the gait turns it (line style = palm tilt)", fontsize=9)
    fig.tight_layout()
    return _png(fig)


def plots(s: Summary) -> dict[str, bytes]:
    """Every plot of the report: {file name: PNG bytes}."""
    out = {}
    for obj in s.objects:
        png = direction_per_tip(s, obj)
        if png:
            out[f"direction_{obj}.png"] = png
        for tilt in s.tilts:
            png = direction_overlaid(s, obj, tilt)
            if png:
                out[f"direction_{obj}_{tilt:g}.png"] = png
            png = curves(s, obj, tilt)
            if png:
                out[f"curves_{obj}_{tilt:g}.png"] = png
        png = pushes(s, obj)
        if png:
            out[f"pushes_{obj}.png"] = png
    return out


__all__ = ["plots", "direction"]

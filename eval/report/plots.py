"""The report's PNG plots (matplotlib, headless; no timestamps in the files, so reruns are byte-stable).

- ``sr_rot.png``: SR and Rot per fingertip and object (SR: Wilson 95 %, Rot: bootstrap 95 %; n on the bars).
- ``per_tilt.png``: SR and Rot against palm tilt per fingertip, one row per object, n in the titles.
- ``landing.png``: contact density drawn on each fingertip (tip frame, mm): a palmar view (y-z, looking at
  the contact face) and a side view (x-z), with the fingertip's outline and its designed patch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .results import Results


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=120, metadata={"Software": None})
    _plt().close(fig)
    return path


def _err(g: dict, key: str, ci: str, scale: float) -> tuple[float, float, float]:
    """(value, lower error, upper error) of metric ``key`` with its interval ``ci`` (0 errors where none)."""
    v = scale * g[key]
    lo, hi = (scale * x for x in g[ci])
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return v, 0.0, 0.0
    return v, max(v - lo, 0.0), max(hi - v, 0.0)


def sr_rot(res: Results, dest: Path) -> Path:
    """SR (%) and Rot (turns) per fingertip, one row per object (tilts pooled): SR with its Wilson 95 % interval,
    Rot with its bootstrap 95 % CI (none below 5 episodes); n under every bar."""
    plt = _plt()
    tips = res.tips_present()
    objs = [o for o in res.objects if res.select(obj=o)]
    fig, axes = plt.subplots(len(objs), 2, figsize=(8, 2.9 * len(objs)), squeeze=False)
    x = np.arange(len(tips))
    tilts = ", ".join(f"{t:g}" for t in res.tilts)
    for row, obj in zip(axes, objs):
        gs = [res.metrics(tip=tp, obj=obj) for tp in tips]
        for a, key, ci, lab, scale in (
            (row[0], "sr", "sr_ci", "SR (%)", 100),
            (row[1], "rot", "rot_ci", "Rot (turns)", 1),
        ):
            vals = [_err(g, key, ci, scale) if g["n"] else (np.nan, 0.0, 0.0) for g in gs]
            v = np.array([t[0] for t in vals])
            a.bar(x, v, color="#c8733a", yerr=[[t[1] for t in vals], [t[2] for t in vals]], capsize=3)
            a.set_xticks(x, [f"{tp}\nn {g['n']}" for tp, g in zip(tips, gs)], fontsize=8)
            a.axhline(0.0, color="black", lw=0.6)
            if key == "sr":
                a.set_ylim(0, 105)
            a.set_ylabel(lab)
            a.set_title(f"{obj}, palm tilts {tilts} deg pooled", fontsize=9)
            a.grid(axis="y", alpha=0.3)
    fig.suptitle("Fixed policy, swapped fingertips (SR: Wilson 95 %; Rot: bootstrap 95 %, n >= 5)", fontsize=10)
    fig.tight_layout()
    return _save(fig, dest / "sr_rot.png")


def per_tilt(res: Results, dest: Path) -> Path:
    """SR (%) and Rot (turns) against palm tilt (deg), one line per fingertip, one row per object; SR with its
    Wilson 95 % interval, Rot with its bootstrap 95 % CI (none below 5 episodes); n per point in the title."""
    plt = _plt()
    tips = res.tips_present()
    objs = [o for o in res.objects if res.select(obj=o)]
    fig, axes = plt.subplots(len(objs), 2, figsize=(8, 2.9 * len(objs)), squeeze=False)
    for row, obj in zip(axes, objs):
        ns = set()
        for k, tp in enumerate(tips):
            ts, sr, sr_e, rot, rot_e = [], [], [[], []], [], [[], []]
            for t in res.tilts:
                g = res.metrics(tip=tp, obj=obj, tilt=t)
                if not g["n"]:
                    continue
                ns.add(g["n"])
                ts.append(t + (k - (len(tips) - 1) / 2) * 1.5)  # small offsets so error bars do not overlap
                v, lo, hi = _err(g, "sr", "sr_ci", 100)
                sr.append(v)
                sr_e[0].append(lo)
                sr_e[1].append(hi)
                v, lo, hi = _err(g, "rot", "rot_ci", 1)
                rot.append(v)
                rot_e[0].append(lo)
                rot_e[1].append(hi)
            row[0].errorbar(ts, sr, yerr=sr_e, marker="o", capsize=2, label=tp)
            row[1].errorbar(ts, rot, yerr=rot_e, marker="o", capsize=2, label=tp)
        row[0].set_ylim(-3, 105)
        n_txt = f"n {min(ns)}" + (f"-{max(ns)}" if len(ns) > 1 else "") if ns else "n 0"
        for a, lab in ((row[0], "SR (%)"), (row[1], "Rot (turns)")):
            a.set_xlabel("palm tilt (deg)")
            a.set_ylabel(lab)
            a.set_xticks(res.tilts)
            a.set_title(f"{obj}, {n_txt} episodes per point", fontsize=9)
            a.grid(alpha=0.3)
        row[1].legend(fontsize=7)
    fig.suptitle("Per palm tilt (SR: Wilson 95 %; Rot: bootstrap 95 %, n >= 5)", fontsize=10)
    fig.tight_layout()
    return _save(fig, dest / "per_tilt.png")


def landing(res: Results, dest: Path) -> Path:
    """Contact density on each fingertip: every episode's contact samples (tip frame, mm) as a 2-D histogram
    over the fingertip's outline, palmar view (y-z) above the side view (x-z); the designed patch is the
    dashed rectangle. Titles give the patch fraction of the contact time."""
    import fingertips as ft
    from fingertips.patch import designed_patch

    plt = _plt()
    specs = {t["name"]: ft.FingertipSpec.from_dict(t) for t in res.config["fingertips"]}
    tips = [t for t in res.tips_present() if t in specs]
    fig, axes = plt.subplots(2, max(1, len(tips)), figsize=(2.3 * max(1, len(tips)), 5.2), squeeze=False)
    for j, tp in enumerate(tips):
        spec = specs[tp]
        pts = np.array(
            [s[1:] for e in res.select(tip=tp) for s in ((e["summary"].get("landing") or {}).get("samples") or [])],
            float,
        ).reshape(-1, 3)
        outer = ft.build(spec).meshes()["outer"].vertices * 1e3
        patch = designed_patch(spec)
        frac = res.metrics(tip=tp)["landing"]["patch_fraction"]
        for i, (a, b, lab) in enumerate(((1, 2, ("y (mm)", "z (mm)")), (0, 2, ("x (mm)", "z (mm)")))):
            ax = axes[i, j]
            _outline(ax, outer[:, [a, b]])
            if len(pts):
                lo, hi = outer[:, [a, b]].min(axis=0) - 2, outer[:, [a, b]].max(axis=0) + 2
                ax.hist2d(pts[:, a], pts[:, b], bins=24, range=[[lo[0], hi[0]], [lo[1], hi[1]]], cmin=1, cmap="magma_r")
            if i == 0:
                y0, y1 = (v * 1e3 for v in patch.y_range)
                z0, z1 = (v * 1e3 for v in patch.z_range)
                ax.plot([y0, y1, y1, y0, y0], [z0, z0, z1, z1, z0], "--", color="#1f6fb2", lw=1)
                ax.set_title(f"{tp}\npatch {100 * frac:.0f}%" if np.isfinite(frac) else f"{tp}\nno contact", fontsize=9)
            else:
                x = patch.palmar_x * 1e3
                ax.plot([x, x], [patch.z_range[0] * 1e3, patch.z_range[1] * 1e3], "--", color="#1f6fb2", lw=1.5)
            ax.set_aspect("equal")
            ax.set_xlabel(lab[0], fontsize=7)
            ax.set_ylabel(lab[1], fontsize=7)
            ax.tick_params(labelsize=6)
    fig.suptitle("Where the object touched each fingertip (tip frame; dashed: designed patch)", fontsize=9)
    fig.tight_layout()
    return _save(fig, dest / "landing.png")


def _outline(ax, pts2d: np.ndarray) -> None:
    """The convex outline of a projected point set (monotone-chain hull), filled light."""
    loop = convex_outline(pts2d)
    ax.fill(loop[:, 0], loop[:, 1], color="#e8e2d8", zorder=0)
    ax.plot(loop[:, 0], loop[:, 1], color="#8a8070", lw=0.8, zorder=1)


def _cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def convex_outline(pts2d: np.ndarray) -> np.ndarray:
    """Closed convex hull polygon (k + 1, 2) of 2-D points (Andrew's monotone chain)."""
    p = np.unique(np.round(np.asarray(pts2d, float), 6), axis=0)
    if len(p) < 3:
        return np.vstack([p, p[:1]])

    def half(points):
        out: list = []
        for q in points:
            while len(out) >= 2 and _cross2(out[-1] - out[-2], q - out[-2]) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(p[::-1])
    loop = np.array(lower[:-1] + upper[:-1])
    return np.vstack([loop, loop[:1]])


def write_plots(res: Results, dest: Path) -> list[Path]:
    """Every plot of the report into ``dest``."""
    return [sr_rot(res, dest), per_tilt(res, dest), landing(res, dest)]

"""The report's PNG plots (matplotlib, headless; no timestamps in the files, so reruns are byte-stable).

- ``sr_rot.png``: SR (k/n) and Rot per fingertip and object, points with their 95 % intervals (no bar below
  5 episodes for Rot; every episode's Rot in grey); the policy, objects, tilts, n and CI method in the title.
- ``per_tilt.png``: SR and Rot against palm tilt per fingertip, one row per object, n and CI method in the titles.
- ``landing.png``: contact time (s) drawn on each fingertip (tip frame, mm): a palmar view (y-z, looking at
  the contact face) and a side view (x-z), with the fingertip's outline, its own patch region dashed and a
  colour bar in contact seconds.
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
    """(value, lower error, upper error) of metric ``key`` with its interval ``ci`` (NaN errors where none)."""
    v = scale * g[key]
    lo, hi = (scale * x for x in g[ci])
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return v, np.nan, np.nan
    return v, max(v - lo, 0.0), max(hi - v, 0.0)


def _values(res: Results, key: str, **sel) -> np.ndarray:
    """The episodes' values of summary field ``key`` in a selection (finite ones)."""
    v = np.array([e["summary"].get(key, np.nan) for e in res.select(**sel)], float)
    return v[np.isfinite(v)]


def _method(res: Results) -> str:
    """The intervals' method as the metrics state it (``ci_method`` of :func:`group_metrics`)."""
    for tp in res.tips_present():
        g = res.metrics(tip=tp)
        if g.get("ci_method"):
            return str(g["ci_method"])
    return "none"


def _subject(res: Results) -> str:
    """Policy, objects and palm tilts of the run, for figure titles."""
    policy = str(res.config.get("policy", "") or "").split("/")[-1] or "policy"
    tilts = ", ".join(f"{t:g}" for t in res.tilts)
    return f"{policy} policy · {', '.join(res.objects)} · palm tilts {tilts}°"


def _n_text(ns) -> str:
    ns = sorted(set(int(n) for n in ns if n))
    if not ns:
        return "n 0"
    return f"n {ns[0]}" if len(ns) == 1 else f"n {ns[0]}-{ns[-1]}"


def _interval(a, x: float, v: float, lo: float, hi: float, color: str) -> None:
    """A point estimate ``v`` at ``x`` with its interval (lower/upper errors; NaN: no interval, no bar)."""
    a.plot([x], [v], "o", color=color, ms=6, zorder=3)
    if np.isfinite(lo) and np.isfinite(hi):
        a.errorbar([x], [v], yerr=[[lo], [hi]], color=color, capsize=4, lw=1.4, zorder=2)


def sr_rot_figure(res: Results):
    """The figure of :func:`sr_rot` (not saved)."""
    plt = _plt()
    tips = res.tips_present()
    objs = [o for o in res.objects if res.select(obj=o)]
    fig, axes = plt.subplots(len(objs), 2, figsize=(8, 3.1 * len(objs) + 0.7), squeeze=False)
    x = np.arange(len(tips))
    tilts = ", ".join(f"{t:g}" for t in res.tilts)
    ns = []
    for row, obj in zip(axes, objs):
        gs = [res.metrics(tip=tp, obj=obj) for tp in tips]
        ns += [g["n"] for g in gs]
        a = row[0]
        for xi, g in zip(x, gs):
            if not g["n"]:
                continue
            v, lo, hi = _err(g, "sr", "sr_ci", 100)
            _interval(a, xi, v, lo, hi, "#8a4a1c")
            a.annotate(
                f"{g['n_success']}/{g['n']}",
                (xi, v),
                xytext=(8, -3),
                textcoords="offset points",
                fontsize=7,
            )
        a.set_ylim(-5, 108)
        a.set_ylabel("SR (%)")
        a = row[1]
        for xi, tp, g in zip(x, tips, gs):
            if not g["n"]:
                continue
            vals = _values(res, "rot_turns", tip=tp, obj=obj)
            jitter = np.linspace(-0.12, 0.12, len(vals)) if len(vals) > 1 else np.zeros(len(vals))
            a.plot(xi + 0.22 + jitter, vals, ".", color="#9a9a9a", ms=4, zorder=1)
            v, lo, hi = _err(g, "rot", "rot_ci", 1)
            _interval(a, xi, v, lo, hi, "#8a4a1c")
        a.axhline(0.0, color="black", lw=0.6)
        a.set_ylabel("Rot (turns)")
        for a in row:
            a.set_xticks(x, [f"{tp}\nn {g['n']}" for tp, g in zip(tips, gs)], fontsize=8)
            a.set_xlim(-0.6, len(tips) - 0.4)
            a.set_title(f"{obj}, palm tilts {tilts}° pooled", fontsize=9)
            a.grid(axis="y", alpha=0.3)
    fig.suptitle(
        f"Fixed policy, swapped fingertips: {_subject(res)}, {_n_text(ns)} episodes per fingertip\n"
        f"intervals: {_method(res)}\n"
        "dots: SR (k/n) and mean Rot with 95 % bars (none for Rot below n 5); grey: each episode's Rot",
        fontsize=8.5,
    )
    fig.tight_layout()
    return fig


def sr_rot(res: Results, dest: Path) -> Path:
    """SR (%) and Rot (turns) per fingertip, one row per object (tilts pooled): SR as k/n with its interval,
    Rot as the mean with its interval (none below 5 episodes) and every episode's value; the object, the
    tilts, n and the intervals' method in the title."""
    return _save(sr_rot_figure(res), dest / "sr_rot.png")


def per_tilt_figure(res: Results):
    """The figure of :func:`per_tilt` (not saved)."""
    plt = _plt()
    tips = res.tips_present()
    objs = [o for o in res.objects if res.select(obj=o)]
    fig, axes = plt.subplots(len(objs), 2, figsize=(8, 3.1 * len(objs) + 0.7), squeeze=False)
    all_ns = []
    step = max(1.5, 0.025 * (max(res.tilts) - min(res.tilts)))  # deg between the fingertips' points
    for row, obj in zip(axes, objs):
        ns = set()
        for k, tp in enumerate(tips):
            ts, sr, sr_e, rot, rot_e = [], [], [[], []], [], [[], []]
            for t in res.tilts:
                g = res.metrics(tip=tp, obj=obj, tilt=t)
                if not g["n"]:
                    continue
                ns.add(g["n"])
                ts.append(t + (k - (len(tips) - 1) / 2) * step)  # small offsets so error bars do not overlap
                v, lo, hi = _err(g, "sr", "sr_ci", 100)
                sr.append(v)
                sr_e[0].append(lo)
                sr_e[1].append(hi)
                v, lo, hi = _err(g, "rot", "rot_ci", 1)
                rot.append(v)
                rot_e[0].append(lo)
                rot_e[1].append(hi)
            for a, vals, err in ((row[0], sr, sr_e), (row[1], rot, rot_e)):
                (line,) = a.plot(ts, vals, marker="o", label=tp)
                e = np.asarray(err, float)
                ok = np.isfinite(e).all(axis=0)
                if ok.any():
                    a.errorbar(
                        np.asarray(ts)[ok],
                        np.asarray(vals)[ok],
                        yerr=e[:, ok],
                        fmt="none",
                        capsize=2,
                        color=line.get_color(),
                    )
        all_ns += list(ns)
        row[0].set_ylim(-5, 108)
        for a, lab in ((row[0], "SR (%)"), (row[1], "Rot (turns)")):
            a.set_xlabel("palm tilt (deg)")
            a.set_ylabel(lab)
            a.set_xticks(res.tilts)
            a.set_xlim(min(res.tilts) - 4 * step, max(res.tilts) + 4 * step)  # the offset points inside
            a.set_title(f"{obj}, {_n_text(ns)} episodes per point", fontsize=9)
            a.grid(alpha=0.3)
        row[1].legend(fontsize=7)
    fig.suptitle(
        f"Per palm tilt: {_subject(res)}, {_n_text(all_ns)} episodes per point\n"
        f"bars: 95 % intervals, {_method(res)} (no Rot bar below n 5)",
        fontsize=8.5,
    )
    fig.tight_layout()
    return fig


def per_tilt(res: Results, dest: Path) -> Path:
    """SR (%) and Rot (turns) against palm tilt (deg), one line per fingertip, one row per object; SR and Rot
    with their intervals (Rot none below 5 episodes); the tilts, n and the intervals' method in the titles."""
    return _save(per_tilt_figure(res), dest / "per_tilt.png")


#: Bin size (mm) of the landing histograms.
LANDING_BIN_MM = 1.5


def patch_points_mm(spec) -> np.ndarray:
    """Points (n, 3) of ``spec``'s outer surface on its own patch (tip frame, mm;
    :func:`fingertips.patch.patch_region_points`)."""
    import fingertips as ft
    from fingertips.patch import patch_region_points

    return patch_region_points(spec, ft.build(spec).meshes()["outer"]) * 1e3


def _episode_weights(res: Results, tip: str) -> tuple[np.ndarray, np.ndarray]:
    """Contact samples (n, 3, tip frame, mm) of ``tip``'s episodes and the contact time each stands for (s): an
    episode's contact time over all fingers split evenly over its samples (they are evenly strided)."""
    pts, w = [], []
    for e in res.select(tip=tip):
        lan = e["summary"].get("landing") or {}
        samples = lan.get("samples") or []
        if not samples:
            continue
        total = float(np.sum(lan.get("contact_time") or [0.0]))
        pts += [s[1:] for s in samples]
        w += [total / len(samples)] * len(samples)
    return np.asarray(pts, float).reshape(-1, 3), np.asarray(w, float)


def landing_figure(res: Results):
    """The figure of :func:`landing` (not saved)."""
    from matplotlib.colors import Normalize

    import fingertips as ft
    from fingertips.patch import designed_patch

    plt = _plt()
    specs = {t["name"]: ft.FingertipSpec.from_dict(t) for t in res.config["fingertips"]}
    tips = [t for t in res.tips_present() if t in specs]
    ncol = max(1, len(tips))
    data = {tp: _episode_weights(res, tp) for tp in tips}
    edges = {}
    vmax = 0.0
    for tp in tips:
        outer = ft.build(specs[tp]).meshes()["outer"].vertices * 1e3
        edges[tp] = outer
        pts, w = data[tp]
        for a, b in ((1, 2), (0, 2)):
            if len(pts):
                lo, hi = outer[:, [a, b]].min(axis=0) - 2, outer[:, [a, b]].max(axis=0) + 2
                bins = [np.arange(lo[i], hi[i] + LANDING_BIN_MM, LANDING_BIN_MM) for i in range(2)]
                h, _, _ = np.histogram2d(pts[:, a], pts[:, b], bins=bins, weights=w)
                vmax = max(vmax, float(h.max()))
    norm = Normalize(0.0, vmax if vmax > 0 else 1.0)
    fig, axes = plt.subplots(2, ncol, figsize=(2.5 * ncol + 1.2, 6.0), squeeze=False)
    mappable = None
    n_eps = []
    for j, tp in enumerate(tips):
        spec, outer = specs[tp], edges[tp]
        pts, w = data[tp]
        n_eps.append(len(res.select(tip=tp)))
        own = patch_points_mm(spec)
        frac = res.metrics(tip=tp)["landing"]["patch_fraction"]
        stock = designed_patch(spec).stock
        for i, (a, b, lab) in enumerate(((1, 2, ("y (mm)", "z (mm)")), (0, 2, ("x (mm)", "z (mm)")))):
            ax = axes[i, j]
            _outline(ax, outer[:, [a, b]])
            if len(pts):
                lo, hi = outer[:, [a, b]].min(axis=0) - 2, outer[:, [a, b]].max(axis=0) + 2
                bins = [np.arange(lo[k], hi[k] + LANDING_BIN_MM, LANDING_BIN_MM) for k in range(2)]
                *_, mappable = ax.hist2d(
                    pts[:, a], pts[:, b], bins=bins, weights=w, cmin=1e-9, cmap="magma_r", norm=norm, zorder=2
                )
            if len(own) >= 3:
                loop = convex_outline(own[:, [a, b]])
                ax.plot(loop[:, 0], loop[:, 1], "--", color="#0b8f8f", lw=1.2, zorder=3)
            if i == 0:
                what = "cap counted as patch" if stock else "designed patch"
                head = f"patch {100 * frac:.0f}%" if frac is not None and np.isfinite(frac) else "no contact"
                ax.set_title(f"{tp} (n {n_eps[-1]})\n{head} · dashed: {what}", fontsize=8)
            ax.set_aspect("equal")
            ax.set_xlabel(lab[0], fontsize=7)
            ax.set_ylabel(lab[1], fontsize=7)
            ax.tick_params(labelsize=6)
    fig.suptitle(
        f"Where the object touched each fingertip: {_subject(res)}\n"
        f"tip frame (x palmar, z along the finger); top: palmar face (y-z), bottom: side (x-z); "
        f"{LANDING_BIN_MM:g} mm bins",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0, 0.86, 1))
    cax = fig.add_axes((0.89, 0.12, 0.022, 0.72))
    from matplotlib.cm import ScalarMappable

    cb = fig.colorbar(mappable or ScalarMappable(norm=norm, cmap="magma_r"), cax=cax)
    cb.set_label("contact time per bin (s, all episodes;\nfrom each episode's evenly spaced samples)", fontsize=7)
    cb.ax.tick_params(labelsize=6)
    return fig


def landing(res: Results, dest: Path) -> Path:
    """Contact density on each fingertip: every episode's contact samples (tip frame, mm), each weighted by the
    contact time it stands for, as a 2-D histogram in contact seconds (one colour bar for all) over the
    fingertip's outline, palmar view (y-z) above the side view (x-z); dashed: each tip's own patch region
    (the cast tips' designed patch, the stock tip's cap that its patch fraction counts)."""
    return _save(landing_figure(res), dest / "landing.png")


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

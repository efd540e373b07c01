"""The report's tables, computed from a run's journal alone (:class:`eval.report.results.Results`).

- ``swap``: the paper's fixed-policy swap table: Rot, Std (sample, n - 1), Best, TTT, TTFT, SR per fingertip.
- ``swap_<object>_<tilt>``: the same per (object, tilt) cell.
- ``per_tilt``: the paper's per-tilt audit table: rows grouped by tilt; Rot / TTT per object; SR, Timeout, Early.
- ``extra``: n, Rot and SR with bootstrap 95 % CIs, off-axis drift, grasp quality, contact migration, unstable.
- ``landing``: where the object touched each fingertip: fraction of fingertip-object contact time on the
  designed patch, the distal end, the sides and the back, and on the patch per finger.
- ``compare``: every fingertip against the reference (default ``stock``): difference of Rot, SR and TTT with
  bootstrap 95 % CIs and permutation p-values, over all cells and per cell (``compare_<object>_<tilt>``).
- ``differs``: what else differs between fingertips than the surface: tip mass, distinct stable grasps per cell.
"""

from __future__ import annotations

import math

from ..experiment.stats import diff_ci, permutation_p
from .results import Results
from .table import Table

COMPARE_METRICS = (("Rot", "rot_turns"), ("SR", "success"), ("TTT", "duration"))


def swap_table(res: Results, eps_filter=None, name="swap", title=None) -> Table:
    """The paper's fixed-policy swap table over the episodes selected by ``eps_filter`` (a dict of
    Results.select arguments; all when None)."""
    f = eps_filter or {}
    rows = []
    for tp in res.tips:
        g = res.metrics(tip=tp, **f)
        if g["n"]:
            rows.append(([tp], [g["rot"], g["std"], g["best"], g["ttt"], g["ttft"], g["sr"]]))
    return Table(
        name,
        title or "Fingertip-swap comparison under a fixed policy (all objects and tilts)",
        ["Fingertip"],
        ["Rot", "Std", "Best", "TTT", "TTFT", "SR"],
        rows,
        [".2f", ".2f", ".2f", ".1f", ".1f", "pct"],
        [1, 0, 1, 1, -1, 1],
    )


def tilt_table(res: Results) -> Table:
    """The paper's per-tilt audit table: rows grouped by palm tilt (deg), one per fingertip; Rot (turns) /
    TTT (s) per object, then SR, Timeout and Early counts over the tilt group."""
    rows = []
    for t in res.tilts:
        for tp in res.tips:
            if not res.select(tip=tp, tilt=t):
                continue
            vals = []
            for o in res.objects:
                g = res.metrics(tip=tp, obj=o, tilt=t)
                vals += [g.get("rot"), g.get("ttt")]
            g = res.metrics(tip=tp, tilt=t)
            vals += [g["sr"], g["timeout"], g["early"]]
            rows.append(([f"{t:g}°", tp], vals))
    cols = [c for _ in res.objects for c in ("Rot", "TTT")] + ["SR", "Timeout", "Early"]
    fmts = [f for _ in res.objects for f in (".2f", ".1f")] + ["pct", "int", "int"]
    n_ep = len(res.select(tip=res.tips[0], tilt=res.tilts[0])) if res.tips and res.tilts else 0
    groups = [(o.capitalize(), 2) for o in res.objects] + [(f"Overall ({n_ep} runs)", 3)]
    return Table(
        "per_tilt",
        "Per-tilt results: rows grouped by palm tilt, one per fingertip",
        ["Palm tilt", "Fingertip"],
        cols,
        rows,
        fmts,
        [1, 1] * len(res.objects) + [1, 1, -1],
        groups,
        row_groups=True,
    )


def extra_table(res: Results) -> Table:
    """Extra metrics per fingertip: n, Rot and SR with bootstrap 95 % CIs, off-axis drift (deg), mean grasp
    quality q = lambda_min(G G^T) (m^2), contact migration per tip (mm), unstable and no-grasp episodes."""
    rows = []
    for tp in res.tips:
        g = res.metrics(tip=tp)
        if not g["n"]:
            continue
        rows.append(
            (
                [tp],
                [
                    g["n"],
                    g["rot"],
                    g["rot_ci"][0],
                    g["rot_ci"][1],
                    g["sr"],
                    g["sr_ci"][0],
                    g["sr_ci"][1],
                    math.degrees(g["drift"]),
                    g["q_mean"],
                    *[1e3 * x for x in g["migration"]],
                    g["unstable"],
                    g["no_grasp"],
                ],
            )
        )
    return Table(
        "extra",
        "Extra metrics per fingertip: 95% bootstrap CIs, off-axis drift, grasp quality, contact migration",
        ["Fingertip"],
        [
            "n",
            "Rot",
            "Rot lo",
            "Rot hi",
            "SR",
            "SR lo",
            "SR hi",
            "Drift (deg)",
            "q mean",
            "Mig ff (mm)",
            "Mig mf (mm)",
            "Mig rf (mm)",
            "Mig th (mm)",
            "Unstable",
            "No grasp",
        ],
        rows,
        ["int", ".2f", ".2f", ".2f", "pct", "pct", "pct", ".1f", ".2e", ".1f", ".1f", ".1f", ".1f", "int", "int"],
        [0, 1, 0, 0, 1, 0, 0, -1, 1, 0, 0, 0, 0, -1, -1],
    )


def landing_table(res: Results, name="landing", title=None, **sel) -> Table:
    """Contact landing per fingertip (pooled over the selected episodes, weighted by contact time): the
    fraction of fingertip-object contact time on the designed patch, the distal end, the sides and the back;
    the patch fraction of each finger; and the mean contact time per episode (s, all four fingertips)."""
    rows = []
    for tp in res.tips:
        eps = res.select(tip=tp, **sel)
        if not eps:
            continue
        land = res.metrics(tip=tp, **sel)["landing"]
        per = [f[0] if t > 0 else math.nan for f, t in zip(land["fractions"], land["contact_time"])]
        rows.append(([tp], [*land["region_fractions"], *per, sum(land["contact_time"]) / len(eps)]))
    return Table(
        name,
        title or "Contact landing: fraction of fingertip-object contact time per region of the fingertip",
        ["Fingertip"],
        ["Patch", "End", "Sides", "Back", "Patch ff", "Patch mf", "Patch rf", "Patch th", "Contact (s/ep)"],
        rows,
        ["pct"] * 8 + [".1f"],
        [1, -1, -1, -1, 1, 1, 1, 1, 0],
    )


def compare_table(res: Results, reference: str, name="compare", title=None, **sel) -> Table | None:
    """Every fingertip against ``reference`` over the selected episodes: for Rot (turns), SR and TTT (s) the
    difference of means (tip - reference), its unpaired bootstrap 95 % CI and a two-sided permutation
    p-value. None when the reference has no episode in the selection."""
    ref = res.select(tip=reference, **sel)
    if not ref:
        return None
    rows = []
    for tp in res.tips:
        eps = res.select(tip=tp, **sel)
        if tp == reference or not eps:
            continue
        vals = []
        for _, key in COMPARE_METRICS:
            a = [_value(e, key, res.cap) for e in eps]
            b = [_value(e, key, res.cap) for e in ref]
            d, lo, hi = diff_ci(a, b)
            vals += [d, lo, hi, permutation_p(a, b)]
        rows.append(([tp], vals))
    cols = [c for m, _ in COMPARE_METRICS for c in (f"d{m}", "lo", "hi", "p")]
    fmts = [f for m, _ in COMPARE_METRICS for f in ((".0%" if m == "SR" else ".2f"),) * 3 + (".3f",)]
    fmts = ["pctd" if f == ".0%" else f for f in fmts]
    return Table(
        name,
        title
        or f"Each fingertip minus {reference}: differences with bootstrap 95% CIs and "
        "permutation p-values (unpaired: every tip starts from its own grasp cache)",
        ["Fingertip"],
        cols,
        rows,
        fmts,
        [0] * len(cols),
    )


def _value(e: dict, key: str, cap: float) -> float:
    v = e["summary"][key]
    if key == "success":
        return float(bool(v))
    if key == "duration":
        return min(float(v), cap)
    return float(v)


def differs_table(res: Results) -> Table:
    """What else differs between fingertips than the contact surface: mass of one fingertip (g, skin + core
    or the stock tip) and, per (object, tilt) cell, the number of distinct stable grasps its episodes drew."""
    import fingertips as ft
    from hand_models.inertia import tip_inertial

    specs = {t["name"]: ft.FingertipSpec.from_dict(t) for t in res.config["fingertips"]}
    cells = res.cells()
    rows = []
    for tp in res.tips:
        if tp not in specs or not res.select(tip=tp):
            continue
        grasps = []
        for o, t in cells:
            eps = res.select(tip=tp, obj=o, tilt=t)
            ng = {e.get("n_grasps") for e in eps if e.get("n_grasps") is not None}
            grasps.append(min(ng) if ng else math.nan)
        rows.append(([tp], [1e3 * tip_inertial(specs[tp]).mass, *grasps]))
    return Table(
        "differs",
        "What else differs between fingertips: tip mass and the stable grasps of each tip's "
        "own grasp cache per cell (episodes reuse grasps when a cell has fewer than episodes)",
        ["Fingertip"],
        ["Mass (g)", *[f"grasps {o} {t:g}°" for o, t in cells]],
        rows,
        [".2f"] + ["int"] * len(cells),
        [0] * (1 + len(cells)),
    )

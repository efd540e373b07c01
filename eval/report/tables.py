"""The report's tables, computed from a run's journal alone (:class:`eval.report.results.Results`).

- ``swap``: the paper's fixed-policy swap table: Rot, Std (sample, n - 1), Best, TTT, TTFT, SR per fingertip,
  then n (distinct start grasps) and the off-axis drift: mean |axial slide| of the object along the task axis
  (Y_c, mm) and the largest tilt of its axis (deg).
- ``swap_<object>_<tilt>``: the same per (object, tilt) cell.
- ``per_tilt``: the paper's per-tilt audit table: rows grouped by tilt; Rot / TTT per object; SR, Timeout, Early.
- ``extra``: n, Rot with its bootstrap 95 % CI, SR with its Wilson 95 % CI, the between-replicate spread,
  off-axis drift, grasp quality, contact migration, unstable.
- ``landing``: where the object touched each fingertip: fraction of fingertip-object contact time on the
  designed patch, the distal end, the sides and the back, and on the patch per finger.
- ``compare``: every fingertip against the reference (default ``stock``), *paired by start grasp*: the episodes
  of the two tips that start from the same candidate (:mod:`eval.sim.candidates`), their mean difference of
  Rot, SR and TTT with a paired bootstrap 95 % CI and a sign-flip permutation p-value, the paired n and the
  smallest Rot difference the pairs could detect (power 0.8); over all cells (pairs within a cell) and per cell
  (``compare_<object>_<tilt>``). Where no pair exists the unpaired comparison is given and labelled.
- ``differs``: what else differs between fingertips than the surface: tip mass, the fraction of the candidates
  each tip keeps per object, and episodes run against requested.
"""

from __future__ import annotations

import math

from ..experiment.stats import paired_diff, unpaired_diff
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
            vals = [g["rot"], g["std"], g["best"], g["ttt"], g["ttft"], g["sr"], g["n"], g["slide_abs_mm"]]
            rows.append(([tp], [*vals, g["tilt_max_deg"], ended_early(g)]))
    return Table(
        name,
        title or "Fingertip-swap comparison under a fixed policy (all objects and tilts)",
        ["Fingertip"],
        ["Rot", "Std", "Best", "TTT", "TTFT", "SR", "n", "Slide (mm)", "Tilt (deg)", "Ended early"],
        rows,
        [".2f", ".2f", ".2f", ".1f", ".1f", "pct", "int", ".1f", ".1f", "str"],
        [1, 0, 1, 1, -1, 1, 0, -1, -1, 0],
    )


def ended_early(g: dict) -> str:
    """The termination causes of a group's episodes that ended before the cap, e.g. "displaced 8, fell 1"."""
    parts = [f"{k.replace('_', ' ')} {g[k]}" for k in ("displaced", "fell", "unstable", "no_grasp") if g.get(k)]
    return ", ".join(parts) or "none"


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
            vals += [g["sr"], g["timeout"], g["early"], g["n"], g["slide_abs_mm"], g["tilt_max_deg"]]
            rows.append(([f"{t:g}°", tp], vals))
    cols = [c for _ in res.objects for c in ("Rot", "TTT")] + [
        "SR",
        "Timeout",
        "Early",
        "n",
        "Slide (mm)",
        "Tilt (deg)",
    ]
    fmts = [f for _ in res.objects for f in (".2f", ".1f")] + ["pct", "int", "int", "int", ".1f", ".1f"]
    groups = [(o.capitalize(), 2) for o in res.objects] + [("Overall", 6)]
    return Table(
        "per_tilt",
        "Per-tilt results: rows grouped by palm tilt, one per fingertip",
        ["Palm tilt", "Fingertip"],
        cols,
        rows,
        fmts,
        [1, 1] * len(res.objects) + [1, 1, -1, 0, -1, -1],
        groups,
        row_groups=True,
    )


def extra_table(res: Results) -> Table:
    """Extra metrics per fingertip: n (distinct start grasps), Rot with its bootstrap 95 % CI, SR with its Wilson
    95 % CI, the between-replicate sd of Rot (runs with --replicates), off-axis drift (largest axis tilt, deg;
    axial slide, mm), mean grasp quality q = lambda_min(G G^T) (m^2), contact migration per tip (mm), unstable and
    no-grasp episodes."""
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
                    g.get("rot_replicates", {}).get("sd", math.nan),
                    g["sr"],
                    g["sr_ci"][0],
                    g["sr_ci"][1],
                    g["tilt_max_deg"],
                    g["slide_mm"],
                    g["q_mean"],
                    *[1e3 * x for x in g["migration"]],
                    g["unstable"],
                    g["no_grasp"],
                ],
            )
        )
    return Table(
        "extra",
        "Extra metrics per fingertip: Rot with its percentile-bootstrap 95% CI (n >= 5), SR with its Wilson 95% "
        "CI, between-replicate sd of Rot, off-axis drift, grasp quality, contact migration",
        ["Fingertip"],
        [
            "n",
            "Rot",
            "Rot lo",
            "Rot hi",
            "Rot sd (replicates)",
            "SR",
            "SR lo",
            "SR hi",
            "Tilt (deg)",
            "Slide (mm)",
            "q mean",
            "Mig ff (mm)",
            "Mig mf (mm)",
            "Mig rf (mm)",
            "Mig th (mm)",
            "Unstable",
            "No grasp",
        ],
        rows,
        [
            "int",
            ".2f",
            ".2f",
            ".2f",
            ".2f",
            "pct",
            "pct",
            "pct",
            ".1f",
            ".1f",
            ".2e",
            ".1f",
            ".1f",
            ".1f",
            ".1f",
            "int",
            "int",
        ],
        [0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 1, 0, 0, 0, 0, -1, -1],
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
        g = res.metrics(tip=tp, **sel)
        land = g["landing"]
        per = [f[0] if t > 0 else math.nan for f, t in zip(land["fractions"], land["contact_time"])]
        drift = [g["slide_abs_mm"], g["tilt_max_deg"]]
        rows.append(([tp], [*land["region_fractions"], *per, sum(land["contact_time"]) / len(eps), *drift]))
    return Table(
        name,
        title
        or "Contact landing: fraction of fingertip-object contact time per region of the fingertip, and the "
        "object's off-axis drift beside it (mean |axial slide| along the task axis, largest axis tilt)",
        ["Fingertip"],
        [
            "Patch",
            "End",
            "Sides",
            "Back",
            "Patch ff",
            "Patch mf",
            "Patch rf",
            "Patch th",
            "Contact (s/ep)",
            "Slide (mm)",
            "Tilt (deg)",
        ],
        rows,
        ["pct"] * 8 + [".1f", ".1f", ".1f"],
        [1, -1, -1, -1, 1, 1, 1, 1, 0, -1, -1],
    )


def pairs(res: Results, tip: str, reference: str, key: str, **sel) -> tuple[list[float], list[float]]:
    """Values of ``key`` (a summary field) of ``tip`` and ``reference`` on the episodes that start from the same
    candidate grasp in the same cell (aligned lists)."""
    mine = {(e["object"], float(e["tilt"]), e.get("candidate")): e for e in res.select(tip=tip, **sel)}
    a, b = [], []
    for e in res.select(tip=reference, **sel):
        k = (e["object"], float(e["tilt"]), e.get("candidate"))
        if k[2] is not None and k in mine:
            a.append(_value(mine[k], key, res.cap))
            b.append(_value(e, key, res.cap))
    return a, b


def comparison(res: Results, tip: str, reference: str, key: str, **sel):
    """``tip`` minus ``reference`` on ``key``: paired by start grasp where any pair exists
    (:func:`eval.experiment.stats.paired_diff`), else unpaired (:func:`~eval.experiment.stats.unpaired_diff`)."""
    a, b = pairs(res, tip, reference, key, **sel)
    if len(a) >= 2:
        return paired_diff(a, b)
    return unpaired_diff(
        [_value(e, key, res.cap) for e in res.select(tip=tip, **sel)],
        [_value(e, key, res.cap) for e in res.select(tip=reference, **sel)],
    )


def compare_table(res: Results, reference: str, name="compare", title=None, **sel) -> Table | None:
    """Every fingertip against ``reference`` over the selected episodes, paired by start grasp: the paired n,
    and for Rot (turns), SR and TTT (s) the mean difference (tip - reference), its bootstrap 95 % CI and a
    two-sided sign-flip permutation p-value; the smallest Rot difference the pairs detect at power 0.8 (MDE)
    and whether the Rot CI excludes 0. Rows without any pair are unpaired and say so. None when the reference
    has no episode in the selection."""
    if not res.select(tip=reference, **sel):
        return None
    rows = []
    for tp in res.tips:
        if tp == reference or not res.select(tip=tp, **sel):
            continue
        comps = [comparison(res, tp, reference, key, **sel) for _, key in COMPARE_METRICS]
        c0 = comps[0]
        vals: list = [c0.n if c0.paired else math.nan]
        for c in comps:
            vals += [c.diff, c.lo, c.hi, c.p]
        disagree = math.isfinite(c0.p) and c0.separates != (c0.p < 0.05)
        vals += [c0.mde, "yes" if c0.separates else "no", "CI and p disagree (few pairs)" if disagree else ""]
        rows.append(([tp, "paired" if c0.paired else "UNPAIRED"], vals))
    cols = ["pairs"] + [c for m, _ in COMPARE_METRICS for c in (f"d{m}", "lo", "hi", "p")]
    cols += ["MDE Rot", "Rot CI excl. 0", "note"]
    fmts = ["int"] + [f for m, _ in COMPARE_METRICS for f in (("pctd" if m == "SR" else ".2f"),) * 3 + (".3f",)]
    fmts += [".2f", "str", "str"]
    return Table(
        name,
        title
        or f"Each fingertip minus {reference}, paired by start grasp (the same candidate in the same cell): "
        "mean difference, bootstrap 95% CI, sign-flip permutation p, and the smallest Rot difference these pairs "
        "detect at power 0.8",
        ["Fingertip", "Pairing"],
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
    """What else differs between fingertips than the contact surface: mass of one fingertip (g, skin + core or
    the stock tip), per object the fraction of the shared candidates stable on the tip (its kept fraction),
    and over the run the episodes played against those requested (fewer where a cell had fewer stable grasps
    than episodes: no grasp is replayed)."""
    import fingertips as ft
    from hand_models.inertia import tip_inertial

    specs = {t["name"]: ft.FingertipSpec.from_dict(t) for t in res.config["fingertips"]}
    n_cand = res.config.get("cache_candidates")
    rows = []
    for tp in res.tips:
        if tp not in specs or not res.select(tip=tp, include_skipped=True):
            continue
        kept = []
        for o in res.objects:
            ng = {e.get("n_grasps") for e in res.select(tip=tp, obj=o, include_skipped=True)}
            ng.discard(None)
            kept.append(min(ng) / n_cand if ng and n_cand else math.nan)
        requested = len(res.select(tip=tp, include_skipped=True))
        rows.append(([tp], [1e3 * tip_inertial(specs[tp]).mass, *kept, len(res.select(tip=tp)), requested]))
    return Table(
        "differs",
        f"What else differs between fingertips: tip mass, the fraction of the {n_cand} shared candidate grasps "
        "stable on each tip, and episodes played / requested (every episode starts from a distinct grasp)",
        ["Fingertip"],
        ["Mass (g)", *[f"kept {o}" for o in res.objects], "played", "requested"],
        rows,
        [".2f"] + ["pct"] * len(res.objects) + ["int", "int"],
        [0] * (3 + len(res.objects)),
    )

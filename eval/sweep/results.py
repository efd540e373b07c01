"""A sweep's results per point, read back from its point journals, and the choice of the best point.

Per feasible point (all objects and tilts pooled): n episodes, SR, Rot, TTT (s, capped), off-axis drift (rad),
patch fraction (mean over the episodes with contact of the fraction of contact time on the designed patch),
mean grasp quality q (m^2), each with a seeded 95 % percentile-bootstrap CI over episodes (only from 5 values on:
below, no interval, and the values are kept to show; SR and any 0/1 objective: the exact Clopper-Pearson 95 %
interval), the objective's perturbation terms (:mod:`eval.sweep.perturbation`: mean over grasps, CI, n) and the
objective (the mean of its per-episode values; with perturbation terms, of its per-start-grasp values) with its
CI. The best point is the one
with the highest objective among the points that got the most episodes (a search's pruned points do not compete
with full ones); ties go to the higher Rot, then the name. Every point plays the same shared candidate grasps
(:mod:`eval.sim.candidates`), so whether the best beats the runner-up is decided on the episodes both start
from the same candidate in the same cell: the paired bootstrap CI of the difference of their objectives and a
sign-flip permutation test ("beyond its CI" = the CI lies above 0); unpaired, and labelled so, only where they
share no start.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..experiment.aggregate import group_metrics
from ..experiment.stats import MIN_N, binom_ci, mean_ci, paired_diff, unpaired_diff
from .options import SweepSpec
from .run import point_episodes

#: Metrics shown per point (key, label, unit).
SHOWN = (
    ("sr", "SR", ""),
    ("rot", "Rot", "turns"),
    ("ttt", "TTT", "s"),
    ("drift", "drift", "rad"),
    ("patch", "patch fraction", ""),
    ("quality", "grasp quality q", "m^2"),
)


#: Patch fraction below which a point is "off patch": most contact outside the designed patch.
OFF_PATCH = 0.7
#: How the best point is chosen (stated in every summary).
RANKING_RULE = "highest objective among the points with the most episodes; ties go to the higher Rot, then the name."


def _ci(values) -> list[float]:
    lo, hi = mean_ci(values)
    return [lo, hi]


def _rate_ci(values, weight: float = 1.0) -> list[float]:
    """Exact (Clopper-Pearson) 95 % interval of a weighted 0/1 rate (values are ``weight`` x 0/1)."""
    v = [x for x in values if x is not None and math.isfinite(x)]
    if not v:
        return [math.nan, math.nan]
    k = int(round(sum(1 for x in v if abs(x) > abs(weight) / 2)))
    lo, hi = binom_ci(k, len(v), method="exact")
    return sorted([weight * lo, weight * hi])


def point_result(spec: SweepSpec, out: Path, rec: dict) -> dict:
    """The result row of one point record (see the module docstring); infeasible points keep their reason.
    Below :data:`~eval.experiment.stats.MIN_N` values a metric has no bootstrap CI (NaN) and its values are kept in
    ``values`` (the summary shows n and the values)."""
    from .perturbation import term_values, unit_values

    row = {k: rec.get(k) for k in ("name", "kx", "ky", "feasible", "stage", "reason", "hulls", "mold")}
    row["trials"] = rec.get("trials")
    eps = point_episodes(out, rec["name"]) if rec["feasible"] else []
    row["n"] = len(eps)
    row["per_cell"] = (len(eps) // max(1, len(spec.grid.objects) * len(spec.grid.tilts))) if eps else 0
    if not eps:
        return row
    cap = spec.grid.episode.cap_s
    s = [e["summary"] for e in eps]
    g = group_metrics(s, cap_s=cap)
    if not g["n"]:  # every episode skipped (no stable start grasp): nothing to rank
        return row
    eps = [e for e in eps if e["summary"].get("termination") != "skipped"]  # no grasp to start from: no values
    s = [e["summary"] for e in eps]
    patch = [x["landing"]["patch_fraction"] for x in s if (x.get("landing") or {}).get("patch_fraction") is not None]
    drift = [float(x.get("drift") or 0.0) for x in s]
    qual = [float(x.get("q_mean") or 0.0) for x in s]
    obj_terms = spec.objective
    pvals = term_values(spec, out, rec["name"])
    by_start = unit_values(spec, eps, pvals)
    if obj_terms.perturb_terms:
        obj = list(by_start.values())
    else:
        obj = [obj_terms.episode_value(x, cap) for x in s]
    n_obj = len(obj)
    if obj_terms.binary:
        obj_ci = _rate_ci(obj, obj_terms.terms[0][0])
    else:
        obj_ci = _ci(obj)
    row.update(
        {
            "sr": g["sr"],
            "sr_ci": list(binom_ci(g["n_success"], g["n"], method="exact")),
            "rot": g["rot"],
            "rot_ci": list(g["rot_ci"]),
            "ttt": g["ttt"],
            "ttt_ci": list(g["ttt_ci"]),
            "drift": float(sum(drift) / len(drift)) if drift else math.nan,
            "drift_ci": _ci(drift),
            "patch": float(sum(patch) / len(patch)) if patch else math.nan,
            "patch_ci": _ci(patch),
            "quality": float(sum(qual) / len(qual)) if qual else math.nan,
            "quality_ci": _ci(qual),
            "objective": float(sum(obj) / n_obj) if n_obj else math.nan,
            "objective_ci": obj_ci,
            "objective_n": n_obj,
            "objective_values": obj,
            "objective_by_start": by_start,
            "terminations": {k: g[k] for k in ("timeout", "fell", "displaced", "unstable", "no_grasp")},
            "ci_method": "SR and 0/1 objectives: exact (Clopper-Pearson) 95 %; others: percentile bootstrap 95 % "
            f"over episodes (grasps), only from n >= {MIN_N}",
        }
    )
    small = {}
    if len(s) < MIN_N:
        small = {
            "rot": [float(x["rot_turns"]) for x in s],
            "ttt": [float(min(x["duration"], cap)) for x in s],
            "drift": drift,
            "patch": patch,
            "quality": qual,
        }
    for t in obj_terms.perturb_terms:
        v = list(pvals.get(t.name, {}).values())
        row[t.name] = float(sum(v) / len(v)) if v else math.nan
        row[f"{t.name}_ci"] = _rate_ci(v) if t.binary else _ci(v)
        row[f"{t.name}_n"] = len(v)
        if len(v) < MIN_N:
            small[t.name] = v
    if n_obj < MIN_N and not obj_terms.binary:
        small["objective"] = obj
    row["values"] = small
    return row


def collect(spec: SweepSpec, out: Path, records: list[dict]) -> list[dict]:
    """Result rows of every point record, in record order."""
    return [point_result(spec, Path(out), r) for r in records]


def ranking(rows: list[dict]) -> list[dict]:
    """Points that compete for best (feasible, with the most episodes), best first."""
    scored = [r for r in rows if r.get("n") and math.isfinite(r.get("objective", math.nan))]
    if not scored:
        return []
    most = max(r["n"] for r in scored)
    full = [r for r in scored if r["n"] == most]
    return sorted(full, key=lambda r: (-r["objective"], -r["rot"], r["name"]))


def verdict(rows: list[dict]) -> dict:
    """The best point, the runner-up and whether the best beats it beyond the CI (see the module docstring)."""
    ranked = ranking(rows)
    if not ranked:
        return {
            "best": None,
            "runner_up": None,
            "beats": None,
            "text": "No feasible point has episodes yet: no best design.",
        }
    best = ranked[0]
    if len(ranked) == 1:
        return {
            "best": best["name"],
            "runner_up": None,
            "beats": None,
            "text": f"Best: {best['name']} (the only fully evaluated point; nothing to compare it with).",
        }
    ru = ranked[1]
    a, b = best.get("objective_by_start") or {}, ru.get("objective_by_start") or {}
    common = [k for k in a if k in b]
    if len(common) >= 2:
        c = paired_diff([a[k] for k in common], [b[k] for k in common])
        how = f"paired over the {c.n} start grasps both played"
    else:
        c = unpaired_diff(best["objective_values"], ru["objective_values"])
        how = (
            "UNPAIRED (the two points share no start grasp)"
            if not common
            else f"UNPAIRED (the two points share {len(common)} start grasp; pairing needs 2)"
        )
    d, lo, hi, p = c.diff, c.lo, c.hi, c.p
    beats = bool(lo > 0)
    bl, bh = best["objective_ci"]
    rl, rh = ru["objective_ci"]

    def ci(lo_: float, hi_: float, sign: str = "") -> str:
        if not (math.isfinite(lo_) and math.isfinite(hi_)):
            return "(too few episodes for an interval)"
        return f"[95 % CI {lo_:{sign}.3g}, {hi_:{sign}.3g}]"

    if math.isfinite(lo):
        outcome = (
            "beats the runner-up beyond its CI."
            if beats
            else "does NOT beat the runner-up beyond its CI (the difference's CI includes 0): more episodes are "
            "needed to tell them apart."
        )
    else:
        outcome = "cannot be told from the runner-up: too few paired episodes for an interval."
    if best["objective"] == ru["objective"]:
        outcome += (
            f" The two tie on the objective: the tie went to the higher Rot ({best['rot']:.3g} vs {ru['rot']:.3g} "
            "turns)" + (", then the name." if best["rot"] == ru["rot"] else ".")
        )
    text = (
        f"Best: {best['name']} (kx {best['kx']:g}, ky {best['ky']:g} 1/m), objective {best['objective']:.3g} "
        f"{ci(bl, bh)}, n = {best.get('objective_n', best['n'])}; runner-up: {ru['name']} {ru['objective']:.3g} "
        f"{ci(rl, rh)}, n = {ru.get('objective_n', ru['n'])}. Difference "
        + (f"{d:+.3g} {ci(lo, hi, '+')}" if math.isfinite(d) else "not estimable (too few values)")
        + f", {how}"
        + (f", permutation p = {p:.3g}" if math.isfinite(p) else "")
        + f": the best point {outcome}"
    )
    return {
        "best": best["name"],
        "runner_up": ru["name"],
        "beats": beats,
        "difference": d,
        "difference_ci": [lo, hi],
        "p": p,
        "paired": c.paired,
        "pairs": c.n,
        "text": text + f" (Ranking: {RANKING_RULE})",
    }

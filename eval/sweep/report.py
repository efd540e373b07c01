"""``OUT/report/`` of a sweep: every point as CSV and JSON, a Markdown and a LaTeX summary, the heat maps and
the prior maps (:mod:`eval.sweep.plots`). Written whole (atomically, kind "sweep report"), replaced only when
tipcast wrote it; skipped when the report there was made from the same results (``inputs.sha256``)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from fingertips.common import atomic_dir, json_bytes, sha256_json

from .options import SweepSpec
from .results import SHOWN
from .store import REPORT_DIR, REPORT_KIND

COLUMNS = (
    ["name", "kx", "ky", "feasible", "stage", "reason", "n", "per_cell", "objective", "objective_lo", "objective_hi"]
    + [f"{k}{s}" for k, _l, _u in SHOWN for s in ("", "_lo", "_hi")]
    + ["hulls", "parting_x_mm", "min_wall_mm", "trials"]
)


def _num(v, fmt: str = ".6g") -> str:
    return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def points_csv(rows: list[dict], terms: tuple = ()) -> str:
    """Every point as one CSV row (:data:`COLUMNS`, then per perturbation term ``terms`` its mean, CI and n)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS + [f"{t.name}{s}" for t in terms for s in ("", "_lo", "_hi", "_n")])
    for r in rows:
        ci = lambda k, i, r=r: (r.get(f"{k}_ci") or [None, None])[i]  # noqa: E731
        mold = r.get("mold") or {}
        trials = ";".join(f"{t['number']}:{t['state']}" for t in (r.get("trials") or []))
        w.writerow(
            [
                r["name"],
                _num(r["kx"]),
                _num(r["ky"]),
                int(bool(r["feasible"])),
                r.get("stage") or "",
                r.get("reason") or "",
                r.get("n", 0),
                r.get("per_cell", 0),
                _num(r.get("objective")),
                _num(ci("objective", 0)),
                _num(ci("objective", 1)),
            ]
            + [x for k, _l, _u in SHOWN for x in (_num(r.get(k)), _num(ci(k, 0)), _num(ci(k, 1)))]
            + [
                r.get("hulls") or "",
                _num(mold.get("parting_x", None) and mold["parting_x"] * 1e3),
                _num(mold.get("min_wall", None) and mold["min_wall"] * 1e3),
                trials,
            ]
            + [
                x
                for t in terms
                for x in (_num(r.get(t.name)), _num(ci(t.name, 0)), _num(ci(t.name, 1)), r.get(f"{t.name}_n", 0))
            ]
        )
    return buf.getvalue()


def _fmt(r: dict, k: str) -> str:
    """``mean [lo, hi]``; without an interval (n below the bootstrap's minimum) ``mean (n N: the values)``."""
    v, ci = r.get(k), r.get(f"{k}_ci")
    if v is None or not math.isfinite(v):
        return "-"
    if ci and all(c is not None and math.isfinite(c) for c in ci):
        return f"{v:.3g} [{ci[0]:.3g}, {ci[1]:.3g}]"
    small = (r.get("values") or {}).get(k)
    if small:
        return f"{v:.3g} (n {len(small)}: {', '.join(f'{x:.3g}' for x in small)})"
    return f"{v:.3g}"


def summary_md(spec: SweepSpec, rows: list[dict], verdict: dict, top: int = 10) -> str:
    from .results import OFF_PATCH, RANKING_RULE, ranking

    g = spec.grid
    feas = [r for r in rows if r["feasible"]]
    bad = [r for r in rows if not r["feasible"]]
    terms = spec.objective.perturb_terms
    mode = (
        f"grid {spec.kx.n} x {spec.ky.n}"
        if spec.search is None
        else f"search ({spec.search.sampler}, {spec.search.trials} trials, batches of {spec.search.batch}, "
        f"successive halving on episodes per cell: {spec.search.rungs(g.episodes)})"
    )
    lines = [
        "# tipcast sweep",
        "",
        f"{mode} over kx {spec.kx.lo:g}..{spec.kx.hi:g} and ky {spec.ky.lo:g}..{spec.ky.hi:g} 1/m; objects "
        f"{', '.join(o.name for o in g.objects)}; tilts {', '.join(f'{t:g}' for t in g.tilts)} deg; "
        f"{g.episodes} episodes per cell, cap {g.episode.cap_s:g} s; policy `{g.policy}`; seed {g.seed}.",
        "",
        f"Objective (maximised): {spec.objective.describe()}.",
        "",
    ]
    if terms:
        from .perturbation import PerturbSettings

        ps = spec.perturb or PerturbSettings()
        tilts = sorted({t.tilt for t in terms})
        lines += [
            "Perturbation measurement (`tipcast perturb`, per point, only what the objective names): "
            + "; ".join(f"{t.name} = {t.describe()}" for t in terms)
            + f". {ps.grasps} start grasp(s) per (object, tilt) at tilt(s) {', '.join(f'{t:g}' for t in tilts)} "
            "deg, dealt as the points' episodes are (the same candidates on every point: paired); held by "
            f"`builtin-hold` for {ps.hold_s:g} s, then force ramps at {ps.rate:g} N/s up to {ps.max_force:g} N "
            f"(torques {ps.torque_rate:g} N m/s up to {ps.max_torque:g} N m), until the object leaves the 10 mm / "
            "20 deg bound. Journals: points/<name>/perturb/perturb.jsonl. Threshold = slip load, else drop load, "
            "else the maximum (a lower bound); slip = the slip load where it slid (n = the grasps that slid).",
            "",
        ]
    lines += [
        f"{len(rows)} points: {len(feas)} feasible, {len(bad)} infeasible.",
        "",
        f"**{verdict['text']}**",
        "",
        f"Ranking rule: {RANKING_RULE}",
        "",
    ]
    best = next((r for r in rows if r["name"] == verdict.get("best")), None)
    if best is not None and math.isfinite(best.get("patch", math.nan)) and best["patch"] < OFF_PATCH:
        lines += [
            f"**Warning: the best point {best['name']} is off its designed patch** (patch fraction "
            f"{best['patch']:.2f} < {OFF_PATCH:.2f}: most of its contact time is outside the patch whose curvatures "
            "the point names, so its result says little about (kx, ky); see docs/sweep.md).",
            "",
        ]
    head = "| rank | point | kx | ky | n | objective | SR | Rot (turns) | TTT (s) | drift (rad) | patch | q (m^2) |"
    head += "".join(f" {t.name} ({t.unit}) |" for t in terms)
    lines += ["## Ranking", "", head, "|" + "---|" * (12 + len(terms))]
    for i, r in enumerate(ranking(rows)[:top], 1):
        off = " (off patch)" if math.isfinite(r.get("patch", math.nan)) and r["patch"] < OFF_PATCH else ""
        lines.append(
            f"| {i} | {r['name']}{off} | {r['kx']:g} | {r['ky']:g} | {r['n']} | {_fmt(r, 'objective')} | "
            + " | ".join(_fmt(r, k) for k, _l, _u in SHOWN)
            + "".join(f" | {_fmt(r, t.name)}" for t in terms)
            + " |"
        )
    if bad:
        lines += ["", "## Infeasible points", "", "| point | stage | reason |", "|---|---|---|"]
        for r in bad:
            lines.append(f"| {r['name']} | {r['stage']} | {str(r['reason']).replace('|', '/')} |")
    lines += [
        "",
        "Values: mean over all episodes of the point (objects and tilts pooled) with its 95 % interval: SR "
        "and any 0/1 objective the exact (Clopper-Pearson) binomial interval; the others the percentile "
        "bootstrap over episodes (over grasps for perturbation terms), only from n >= 5: below that the "
        "cell shows n and the values instead of an interval. n = episodes"
        + ("; the objective's n = the start grasps that have every term" if terms else "")
        + "; patch = fraction of contact time on the designed patch (mean over episodes with contact; "
        f"'off patch' below {OFF_PATCH:.2f}); q = mean grasp quality lambda_min(G G^T).",
        "",
        "![heat maps](heatmaps.png)",
        "",
        "![analytic prior](priors.png)",
        "",
    ]
    return "\n".join(lines)


def summary_tex(spec: SweepSpec, rows: list[dict], verdict: dict, top: int = 10) -> str:
    from .results import ranking

    esc = lambda s: str(s).replace("_", r"\_").replace("%", r"\%")  # noqa: E731
    lines = [
        r"% tipcast sweep summary (booktabs)",
        r"\begin{tabular}{llrrrllll}",
        r"\toprule",
        r"Point & $\kappa_x, \kappa_y$ (1/m) & $n$ & Objective & SR & Rot & TTT (s) & Drift & Patch \\",
        r"\midrule",
    ]
    for r in ranking(rows)[:top]:
        lines.append(
            f"{esc(r['name'])} & {r['kx']:g}, {r['ky']:g} & {r['n']} & {r['objective']:.3g} & "
            f"{r['sr']:.2f} & {r['rot']:.2f} & {r['ttt']:.1f} & {r['drift']:.3f} & "
            f"{_num(r['patch'], '.2f') or '-'} " + r"\\"
        )
    lines += [
        r"\bottomrule",
        r"\end{tabular}",
        "",
        f"% Objective: {esc(spec.objective.describe())}",
        f"% {esc(verdict['text'])}",
        "",
    ]
    return "\n".join(lines)


def write_report(spec: SweepSpec, out: Path, rows: list[dict], verdict: dict, plots: bool = True) -> tuple[Path, bool]:
    """Write ``out/report/`` (see the module docstring); returns (its path, whether it was (re)written)."""
    from fingertips.common import check_replaceable

    target = Path(out) / REPORT_DIR
    public = [{k: v for k, v in r.items() if k != "objective_values"} for r in rows]
    digest = sha256_json(
        {"config": spec.config(), "objective": spec.objective.text, "rows": public, "verdict": verdict, "plots": plots}
    )
    marker = target / "inputs.sha256"
    try:
        if marker.is_file() and marker.read_text().strip() == digest:
            check_replaceable(target, REPORT_KIND, "⟦out⟧")
            return target, False
    except OSError:
        pass
    with atomic_dir(target, kind=REPORT_KIND, what="⟦out⟧") as tmp:
        (tmp / "points.csv").write_text(points_csv(public, spec.objective.perturb_terms))
        (tmp / "points.json").write_bytes(
            json_bytes(
                {"config": spec.config(), "objective": spec.objective.describe(), "verdict": verdict, "points": public}
            )
        )
        (tmp / "summary.md").write_text(summary_md(spec, rows, verdict))
        (tmp / "summary.tex").write_text(summary_tex(spec, rows, verdict))
        if plots:
            from .plots import heatmaps, priors

            heatmaps(spec, rows, tmp, best=verdict.get("best"))
            priors(spec, tmp, rows)
        (tmp / "inputs.sha256").write_text(digest + "\n")
    return target, True

"""``tipcast sweep``: close the co-design loop over the fingertip curvatures (kx, ky) in 1/m.

Every point passes through the whole pipeline: fingertip (stage 1) -> mold feasibility (stage 2: castable,
demoldable, walls, bed, air) -> hand variant with its CoACD decomposition (stage 3) -> grasp cache ->
fixed-policy episodes (stage 4), on the evaluation's own grid, journals and executors. A grid sweep
(``--kx MIN:MAX:N --ky MIN:MAX:N``) evaluates every point; ``--search`` runs an Optuna study (TPE or CMA-ES,
ask-and-tell, JournalStorage, successive halving on episodes). Infeasible points are kept with their reason.
Outputs: ``OUT/report/`` (heat maps with CIs, analytic prior maps, points.csv/json, summary.md/.tex) and
``OUT/best/`` (the chosen design's fingertip, mold set and hand variant).

Modules: :mod:`.options` (what a sweep is; parsing), :mod:`.points` (stages 1-3 per point), :mod:`.store`
(the OUT folder), :mod:`.search` (the Optuna study), :mod:`.run` (the driver), :mod:`.results` (metrics,
best vs runner-up), :mod:`.plots`, :mod:`.report`, :mod:`.best`. See docs/sweep.md.
"""

from __future__ import annotations

import math
from pathlib import Path

from .options import Objective, Range, SearchSpec, SweepSpec, make_sweep, parse_objective, parse_range
from .perturbation import PerturbSettings, PerturbTerm
from .run import Hooks, SweepRun, check_sweep, run_sweep

__all__ = [
    "Hooks",
    "Objective",
    "PerturbSettings",
    "PerturbTerm",
    "Range",
    "SearchSpec",
    "SweepRun",
    "SweepSpec",
    "check_sweep",
    "make_sweep",
    "parse_objective",
    "parse_range",
    "run_sweep",
    "sweep",
    "finish",
]


def finish(spec: SweepSpec, run: SweepRun, plots: bool = True) -> tuple[list[str], dict]:
    """Results, report and best design of a finished (or partly finished) sweep run. Returns (summary
    lines, verdict)."""
    from .best import write_best
    from .report import write_report
    from .results import collect, ranking
    from .results import verdict as verdict_of

    rows = collect(spec, run.out, run.records)
    verdict = verdict_of(rows)
    report, _ = write_report(spec, run.out, rows, verdict, plots=plots)
    w = run.walls
    lines = [
        f"sweep: {len(rows)} points ({sum(r['feasible'] for r in rows)} feasible), {run.n_run} episodes run, "
        f"{run.n_skipped} already in the journals -> {Path(run.out) / 'points'}",
        f"time: fingertip + molds + CoACD {w['prepare']:.1f} s, grasp caches {w['caches']:.1f} s, episodes "
        f"{w['episodes']:.1f} s" + (f", perturbation {w['perturb']:.1f} s" if "perturb" in w else ""),
    ]
    if spec.objective.perturb_terms:
        lines.insert(
            1,
            f"perturbation: {run.n_tests} test records run, {run.n_tests_skipped} already in the journals "
            f"(points/<name>/perturb/perturb.jsonl)",
        )
    bad = [r for r in rows if not r["feasible"]]
    for r in bad[:10]:
        lines.append(f"infeasible: {r['name']} ({r['stage']}): {r['reason']}")
    if len(bad) > 10:
        lines.append(f"infeasible: {len(bad) - 10} more (report/points.csv)")
    for i, r in enumerate(ranking(rows)[:5], 1):
        lines.append(
            f"{i}. {r['name']:>16}  objective {r['objective']:.3g} "
            + (
                f"[{r['objective_ci'][0]:.3g}, {r['objective_ci'][1]:.3g}]"
                if all(math.isfinite(c) for c in r["objective_ci"])
                else f"(n {r['objective_n']}, no interval below 5)"
            )
            + f"  SR {r['sr']:.2f}  Rot {r['rot']:.2f}  n {r['n']}"
        )
    lines.append(verdict["text"])
    if verdict["best"] is not None:
        row = next(r for r in rows if r["name"] == verdict["best"])
        best, _ = write_best(spec, run.out, row, verdict)
        lines.append(f"best: {best} (fingertip/, molds/ with fabrication.md, hand/)")
    lines.append(f"report: {report} (heatmaps.png, priors.png, points.csv, points.json, summary.md, summary.tex)")
    return lines, verdict


def sweep(
    spec: SweepSpec,
    out,
    resume: bool = False,
    workers: int = 2,
    executor: str = "process",
    address: str | None = None,
    hooks: Hooks | None = None,
    plots: bool = True,
) -> tuple[list[str], SweepRun]:
    """Run the sweep (:func:`run_sweep`), then write its report and best design (:func:`finish`)."""
    run = run_sweep(spec, out, resume=resume, workers=workers, executor=executor, address=address, hooks=hooks)
    lines, _ = finish(spec, run, plots=plots)
    return lines, run

"""Run a sweep: every point through fingertip -> mold feasibility -> hand variant -> grasp cache -> episodes.

Stages 1-3 run per point as pool jobs (:func:`eval.sweep.points.prepare`, cached on disk); the feasible points then
run as one evaluation grid each (:func:`eval.experiment.driver.run_grids`: the grid's own workers, journals and
executors, one :class:`eval.exec.Executor` for the whole sweep), their journals in ``OUT/points/<name>/``. A grid
sweep evaluates every point with all episodes; a search asks points from its study in batches and runs them rung by
rung (successive halving on episodes). ``--resume`` skips every journaled episode and every cached stage.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import EvalError
from ..exec import Executor
from ..experiment.checks import check_run
from ..experiment.driver import run_grids
from ..experiment.journal import read_journal
from . import store
from .options import SweepSpec
from .points import cached_record, prepare_job


@dataclass
class Hooks:
    """Progress callbacks (all optional): ``points(total)`` once the number of points is known (grid) or per
    batch (search, the batch size), ``point(record)`` per finished stage-1-3 point, ``start(n_caches,
    n_episodes)`` before each batch of grasp caches and episodes, ``cache(line)``, ``episode(record)``,
    ``trial(info)`` per finished search trial."""

    points: Callable[[int], None] | None = None
    point: Callable[[dict], None] | None = None
    start: Callable[[int, int], None] | None = None
    cache: Callable[[str], None] | None = None
    episode: Callable[[dict], None] | None = None
    trial: Callable[[dict], None] | None = None

    def call(self, name: str, *args) -> None:
        fn = getattr(self, name)
        if fn is not None:
            fn(*args)


@dataclass
class SweepRun:
    """Outcome of :func:`run_sweep`: the point records (stage results; for a search with their trials), the
    episodes run and skipped, wall time per phase (s: prepare = stages 1-3, caches, episodes) and the summed
    in-worker time per stage (s: geometry, molds, coacd)."""

    out: Path
    records: list[dict]
    n_run: int = 0
    n_skipped: int = 0
    walls: dict = field(default_factory=lambda: {"prepare": 0.0, "caches": 0.0, "episodes": 0.0})
    stage_times: dict = field(default_factory=lambda: {"geometry": 0.0, "molds": 0.0, "coacd": 0.0})
    cache_lines: list[str] = field(default_factory=list)
    #: perturbation test records run now / already journaled (objectives with perturbation terms)
    n_tests: int = 0
    n_tests_skipped: int = 0


def check_sweep(
    spec: SweepSpec, out, resume: bool = False, workers: int = 2, executor: str = "process", address: str | None = None
) -> Path:
    """Every check :func:`run_sweep` needs, before anything is written (EvalError / PathError)."""
    if executor not in ("process", "ray"):
        raise EvalError(f"⟦executor⟧ = {executor!r}; valid: process, ray")
    if not isinstance(workers, int) or not (1 <= workers <= 256):
        raise EvalError(f"⟦workers⟧ = {workers}; valid: 1..256")
    from ..exec import check_address

    check_address(address, executor)  # the options first; a Ray address must answer (a few s)
    out = store.check_out(spec, out, resume)
    check_run(spec.grid, out, workers, executor)
    if resume and spec.search is None:
        from .perturbation import check_journals

        check_journals(spec, out, spec.points())
    if spec.search is not None:
        from .search import require_optuna
        from .study_file import check_study_file

        require_optuna(spec.search.sampler)
        if resume:
            check_study_file(out / store.STUDY_FILE)
    return out


def run_sweep(
    spec: SweepSpec,
    out,
    resume: bool = False,
    workers: int = 2,
    executor: str = "process",
    address: str | None = None,
    hooks: Hooks | None = None,
) -> SweepRun:
    """Run (or continue, with ``resume``) the sweep into ``out``; returns its :class:`SweepRun`. Checked first
    (:func:`check_sweep`), so a refused sweep writes nothing."""
    hooks = hooks or Hooks()
    out = check_sweep(spec, out, resume, workers, executor, address)
    run = SweepRun(out, [])
    with Executor(executor, workers, address) as pool:
        pool.connect()  # a Ray cluster that refuses the connection does so before sweep.json is written
        store.write_header(spec, out)
        if spec.search is None:
            _grid(spec, out, pool, run, hooks, workers, executor)
        else:
            _search(spec, out, pool, run, hooks, workers, executor)
    return run


# ---------------------------------------------------------------- shared steps
def _prepare(
    spec: SweepSpec, points: list[tuple[float, float]], pool: Executor, run: SweepRun, hooks: Hooks
) -> dict[tuple[float, float], dict]:
    """Stage-1-3 records of ``points`` (cache hits in this process, the rest as pool jobs)."""
    t0 = time.perf_counter()
    out: dict[tuple[float, float], dict] = {}
    jobs = []
    for p in dict.fromkeys(points):
        rec = cached_record(p[0], p[1], spec.molds)
        if rec is not None:
            out[p] = {**rec, "cached": True, "times": {s: 0.0 for s in run.stage_times}}
            hooks.call("point", out[p])
        else:
            jobs.append((p[0], p[1], spec.molds))

    def handle(rec):
        out[(rec["kx"], rec["ky"])] = rec
        for s, v in rec["times"].items():
            run.stage_times[s] += v
        hooks.call("point", rec)

    if jobs:
        pool.run(prepare_job, jobs, handle)
    run.walls["prepare"] += time.perf_counter() - t0
    return out


def _evaluate(
    spec: SweepSpec,
    out: Path,
    recs: list[dict],
    pool: Executor,
    run: SweepRun,
    hooks: Hooks,
    workers: int,
    executor: str,
    upto: int | None = None,
) -> None:
    """Episodes of the feasible points among ``recs`` (each its own grid and journal), up to ``upto`` per cell."""
    from ..sim.hands import pair_spec

    todo = [r for r in recs if r["feasible"]]
    if not todo:
        return
    runs = [(spec.point_grid(pair_spec(r["kx"], r["ky"])), store.point_dir(out, r["name"])) for r in todo]

    def phase(name, seconds):
        run.walls[name] += seconds

    def cache(line):
        hooks.call("cache", line)

    res = run_grids(
        runs,
        resume=True,
        workers=workers,
        executor=executor,
        on_episode=hooks.episode,
        on_cache=cache,
        on_start=hooks.start,
        upto=upto,
        pool=pool,
        on_phase=phase,
    )
    run.cache_lines += [line for r in res for line in r.cache_lines]
    run.n_run += sum(r.n_run for r in res)
    if upto is None:
        run.n_skipped += sum(r.n_skipped for r in res)


def _perturb(spec: SweepSpec, out: Path, recs: list[dict], pool: Executor, run: SweepRun, hooks: Hooks) -> None:
    """The perturbation measurement of the feasible points among ``recs`` that the objective's perturbation
    terms need (:mod:`eval.sweep.perturbation`), each journaled in ``OUT/points/<name>/perturb/`` and resumed."""
    from ..perturb.driver import run_perturb
    from ..sim.hands import pair_spec
    from .perturbation import perturb_dir, point_grid

    if not spec.objective.perturb_terms:
        return
    for r in recs:
        if not r["feasible"]:
            continue
        pgrid = point_grid(spec, pair_spec(r["kx"], r["ky"]))
        per_start = len(pgrid.record_keys(pgrid.starts()[0]))
        t0 = time.perf_counter()
        res = run_perturb(
            pgrid,
            perturb_dir(out, r["name"]),
            resume=True,
            on_record=hooks.episode,
            on_cache=lambda line: hooks.call("cache", line),
            on_start=lambda n_caches, n_starts, k=per_start: hooks.call("start", n_caches, n_starts * k),
            pool=pool,
        )
        run.walls["perturb"] = run.walls.get("perturb", 0.0) + time.perf_counter() - t0
        run.cache_lines += res.cache_lines
        run.n_tests += res.n_run
        run.n_tests_skipped += res.n_skipped


def point_episodes(out: Path, name: str, upto: int | None = None) -> list[dict]:
    """The journaled episodes of point ``name`` (index < ``upto`` when given)."""
    d = store.point_dir(out, name)
    if not (d / "journal.jsonl").is_file():
        return []
    _h, eps = read_journal(d)
    return [e for e in eps if upto is None or e["index"] < upto]


def objective_value(spec: SweepSpec, out: Path, name: str, upto: int | None = None) -> float | None:
    """The objective of point ``name`` from its journals (episodes with index < ``upto``): the mean over its
    episodes, or with perturbation terms over its complete start grasps (:func:`.perturbation.unit_values`);
    None without any."""
    from .perturbation import term_values, unit_values

    eps = point_episodes(out, name, upto)
    if not spec.objective.perturb_terms:
        if not eps:
            return None
        cap = spec.grid.episode.cap_s
        return sum(spec.objective.episode_value(e["summary"], cap) for e in eps) / len(eps)
    units = unit_values(spec, eps, term_values(spec, out, name))
    return sum(units.values()) / len(units) if units else None


# ---------------------------------------------------------------- grid sweep
def _grid(spec: SweepSpec, out: Path, pool: Executor, run: SweepRun, hooks: Hooks, workers: int, executor: str) -> None:
    points = spec.points()
    hooks.call("points", len(points))
    recs = _prepare(spec, points, pool, run, hooks)
    run.records = [recs[p] for p in points]
    _evaluate(spec, out, run.records, pool, run, hooks, workers, executor)
    _perturb(spec, out, run.records, pool, run, hooks)


# ---------------------------------------------------------------- search
def _search(
    spec: SweepSpec, out: Path, pool: Executor, run: SweepRun, hooks: Hooks, workers: int, executor: str
) -> None:
    from optuna.trial import TrialState

    from . import search

    study = search.open_study(spec, out)
    search.recover(study)
    rungs = spec.search.rungs(spec.grid.episodes)
    dists = search.distributions(spec)
    while True:
        done, running = search.counts(study)
        n_new = min(spec.search.batch, spec.search.trials - done - running)
        if n_new <= 0:
            break
        trials = [study.ask(dists) for _ in range(n_new)]
        hooks.call("points", n_new)
        pts = [search.point_of(t.params, spec) for t in trials]
        for t, p in zip(trials, pts):
            t.set_user_attr("owner", search.owner())
            t.set_user_attr("kx_point", p[0])
            t.set_user_attr("ky_point", p[1])
        recs = _prepare(spec, pts, pool, run, hooks)
        alive = []
        for t, p in zip(trials, pts):
            rec = recs[p]
            t.set_user_attr("name", rec["name"])
            if not rec["feasible"]:
                t.set_user_attr("infeasible", True)
                t.set_user_attr("reason", f"{rec['stage']}: {rec['reason']}")
                study.tell(t, state=TrialState.FAIL)
                hooks.call("trial", {"number": t.number, "name": rec["name"], "state": "infeasible"})
            else:
                alive.append((t, rec))
        for k, e in enumerate(rungs):
            if not alive:
                break
            unique = list({r["name"]: r for _t, r in alive}.values())
            _evaluate(spec, out, unique, pool, run, hooks, workers, executor, upto=e)
            if k == 0:  # the perturbation terms are measured in full once (their grasps do not halve)
                _perturb(spec, out, unique, pool, run, hooks)
            keep = []
            for t, rec in alive:
                v = objective_value(spec, out, rec["name"], e)
                v = 0.0 if v is None else v
                t.report(v, e)
                t.set_user_attr("episodes", e)
                if k < len(rungs) - 1 and t.should_prune():
                    study.tell(t, state=TrialState.PRUNED)
                    hooks.call(
                        "trial", {"number": t.number, "name": rec["name"], "state": "pruned", "episodes": e, "value": v}
                    )
                else:
                    keep.append((t, rec, v))
            alive = [(t, r) for t, r, _v in keep]
            if k == len(rungs) - 1:
                for t, rec, v in keep:
                    study.tell(t, v)
                    hooks.call(
                        "trial",
                        {"number": t.number, "name": rec["name"], "state": "complete", "episodes": e, "value": v},
                    )
    run.records = trial_records(spec, study)


def trial_records(spec: SweepSpec, study) -> list[dict]:
    """One record per distinct point the study asked (first trial order), with its trials (number, state,
    episodes per cell reached, value). Interrupted trials are left out (their points were asked again)."""
    from optuna.trial import TrialState

    by_point: dict[str, dict] = {}
    for t in study.get_trials(deepcopy=False):
        name = t.user_attrs.get("name")
        if name is None or (t.state == TrialState.FAIL and not t.user_attrs.get("infeasible")):
            continue
        kx, ky = t.user_attrs["kx_point"], t.user_attrs["ky_point"]
        rec = by_point.get(name)
        if rec is None:
            rec = cached_record(kx, ky, spec.molds) or _reprepare(kx, ky, spec)
            rec = {**rec, "trials": []}
            by_point[name] = rec
        state = {
            TrialState.COMPLETE: "complete",
            TrialState.PRUNED: "pruned",
            TrialState.FAIL: "infeasible",
            TrialState.RUNNING: "running",
            TrialState.WAITING: "waiting",
        }.get(t.state, str(t.state))
        rec["trials"].append(
            {
                "number": t.number,
                "state": state,
                "episodes": t.user_attrs.get("episodes"),
                "value": t.value
                if t.state == TrialState.COMPLETE
                else (max(t.intermediate_values.items())[1] if t.intermediate_values else None),
            }
        )
    return list(by_point.values())


def _reprepare(kx, ky, spec):
    from .points import prepare

    return prepare(kx, ky, spec.molds)

"""Run grids: every pending episode of each grid, seeded (:mod:`.seeding`), on one executor (:mod:`eval.exec`),
each finished episode appended to its grid's ``OUT/journal.jsonl`` at once (``resume=True`` skips the keys
already there).

Executors: ``"process"`` (this process, or a spawn pool) and ``"ray"`` (``pip install tipcast[ray]``). Jobs
run in two phases: grasp caches first (:func:`.jobs.warm_job`, a preset's ``KX:KY`` twin after its first),
then the episodes (:func:`.jobs.episode_job`).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import EvalError
from ..exec import Executor
from ..sim.grasp_cache import cell_lines, chunk_line, chunks
from .checks import check_run
from .jobs import episode_job, twins_last, warm_job
from .journal import Journal, resumable
from .spec import GridSpec
from .worker import job_config


@dataclass
class GridRun:
    """Outcome of :func:`run_grid`."""

    out_dir: Path
    n_total: int
    n_run: int
    n_skipped: int
    cache_lines: list[str] = field(default_factory=list)


def run_grid(
    grid: GridSpec,
    out_dir,
    resume: bool = False,
    workers: int = 1,
    executor: str = "process",
    on_episode: Callable[[dict], None] | None = None,
    on_cache: Callable[[str], None] | None = None,
    save_trajectories: bool = False,
    limit: int | None = None,
    on_start: Callable[[int, int], None] | None = None,
    pool: Executor | None = None,
    on_phase: Callable[[str, float], None] | None = None,
    address: str | None = None,
) -> GridRun:
    """Run every pending episode of ``grid`` and journal it in ``out_dir``.

    ``workers``: processes (1 = in this process). ``on_episode(record)`` after each journaled episode
    (progress bars); ``on_cache(line)`` after each grasp-cache build; ``on_start(n_caches, n_episodes)`` once the
    pending work is known. ``limit``: run at most this many pending episodes (then stop; resume later).
    ``pool``: an open :class:`eval.exec.Executor` to run on (else one is opened for this call);
    ``on_phase(name, seconds)``: wall time of the grasp-cache and episode phases. ``address``: the Ray cluster
    (``--executor ray``; checked to answer first). Every input and path is checked (:func:`.checks.check_run`)
    before the journal is touched."""
    return run_grids(
        [(grid, out_dir)],
        resume=resume,
        workers=workers,
        executor=executor,
        on_episode=on_episode,
        on_cache=on_cache,
        save_trajectories=save_trajectories,
        limit=limit,
        on_start=on_start,
        pool=pool,
        on_phase=on_phase,
        address=address,
    )[0]


def run_grids(
    runs,
    resume: bool = False,
    workers: int = 1,
    executor: str = "process",
    on_episode: Callable[[dict], None] | None = None,
    on_cache: Callable[[str], None] | None = None,
    save_trajectories: bool = False,
    limit: int | None = None,
    on_start: Callable[[int, int], None] | None = None,
    upto: int | None = None,
    pool: Executor | None = None,
    on_phase: Callable[[str, float], None] | None = None,
    address: str | None = None,
) -> list[GridRun]:
    """:func:`run_grid` for several grids at once, each ``(grid, out_dir)`` with its own journal, through one
    executor (a sweep runs one grid per fingertip). Fingertip names must differ between the grids (each
    finished episode goes to the journal of its fingertip). ``upto``: run only the episodes with index
    < ``upto`` of every cell (successive halving: the next call runs more). ``limit`` counts over all grids.
    Grasp caches are built first (all grids), then the episodes; ``on_phase(name, seconds)`` gets the wall time
    of each phase ("caches", "episodes")."""
    probe = address if pool is None else None  # an open pool is connected already
    runs = [(g, check_run(g, o, workers, executor, save_trajectories, probe)) for g, o in runs]
    owner: dict[str, int] = {}
    for k, (g, _o) in enumerate(runs):
        for s in g.fingertips:
            if owner.setdefault(s.name, k) != k:
                raise EvalError(f"fingertip {s.name!r} is in two of the grids run together; valid: distinct names")
    from ..policies import load_policy

    for g, _o in runs:
        load_policy(g.policy, direction=g.episode.direction)  # refuse a mismatched policy before any episode
    for g, out_dir in runs:  # every journal checked before any is touched
        resumable(out_dir, g.config_hash(), resume)
    results, journals, jobs_warm, jobs_eps = [], [], [], []
    with contextlib.ExitStack() as stack:
        for g, out_dir in runs:
            cfg = job_config(g)
            tasks = g.tasks()
            journal = stack.enter_context(Journal(out_dir, cfg["config"], cfg["hash"], resume))
            journals.append(journal)
            pending = [t for t in tasks if t.key not in journal.done and (upto is None or t.index < upto)]
            run = GridRun(out_dir, len(tasks), 0, len(tasks) - len([t for t in tasks if t.key not in journal.done]))
            results.append(run)
            if limit is not None:
                pending = pending[: max(0, limit - len(jobs_eps))]
            traj_dir = str(out_dir / "trajectories") if save_trajectories else None
            cells = []
            for t in pending:
                if (t.tip, t.obj) not in cells:
                    cells.append((t.tip, t.obj))
            if g.grasp_cache:
                n_chunks = len(chunks(g.cache_candidates))
                jobs_warm += [(cfg, tip, obj, c) for tip, obj in cells for c in range(n_chunks)]
            jobs_eps += [(cfg, t, traj_dir) for t in pending]
        warm_batches = twins_last([g for g, _o in runs], jobs_warm)
        if on_start:
            on_start(len(jobs_warm), len(jobs_eps))

        chunk_recs: list[list[dict]] = [[] for _ in runs]

        def cache_done(rec: dict) -> None:
            tip = rec["label"].split("/", 1)[0]
            chunk_recs[owner.get(tip, 0)].append(rec)
            if on_cache:
                on_cache(chunk_line(rec))

        def episode_done(record: dict) -> None:
            k = owner[record["tip"]]
            journals[k].append(record)
            results[k].n_run += 1
            if on_episode:
                on_episode(record)

        with contextlib.ExitStack() as own:
            runner = pool if pool is not None else own.enter_context(Executor(executor, workers, address))
            phases = (
                ("caches", warm_job, warm_batches, cache_done),
                ("episodes", episode_job, [jobs_eps], episode_done),
            )
            for phase, job_fn, batches, handle in phases:
                t0 = time.perf_counter()
                for jobs in batches:
                    if jobs:
                        runner.run(job_fn, jobs, handle)
                if on_phase:
                    on_phase(phase, time.perf_counter() - t0)
                if phase == "caches":
                    for run, recs in zip(results, chunk_recs):
                        run.cache_lines += cell_lines(recs)
    return results

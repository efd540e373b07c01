"""Run a perturbation grid: grasp caches first (the evaluation's jobs, :mod:`eval.experiment.jobs`), then one job
per pending start (:func:`.worker.perturb_job`) on one executor (:mod:`eval.exec`), each finished start's records
appended to ``OUT/perturb.jsonl`` at once (``resume=True`` skips the records already there; a start with any
missing record is run again and only its missing records are appended: runs are deterministic, so they are the
same records).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..exec import Executor
from ..experiment.checks import check_run
from ..experiment.jobs import twins_last, warm_job
from ..experiment.journal import Journal, check_journal_path, resumable
from ..experiment.worker import job_config
from ..sim.grasp_cache import cell_lines, chunk_line, chunks
from .journal import JOURNAL_NAME, PERTURB
from .spec import PerturbGrid
from .worker import perturb_job, perturb_job_config


@dataclass
class PerturbRun:
    """Outcome of :func:`run_perturb`: records in the grid, run now, already journaled; cache lines; phase times
    (s)."""

    out_dir: Path
    n_total: int
    n_run: int
    n_skipped: int
    cache_lines: list[str] = field(default_factory=list)
    phases: dict = field(default_factory=dict)


def check_perturb(
    pgrid: PerturbGrid,
    out_dir,
    workers: int = 1,
    executor: str = "process",
    resume: bool = False,
    address: str | None = None,
):
    """Everything :func:`run_perturb` checks before it writes anything (EvalError / PathError, one line): the
    grid's run checks (executor, workers, ``--out``, grasp-cache folder), the perturbation journal's path, both
    policies (loaded and shape-checked) and, if the journal exists, that ``--resume`` may continue it. Returns
    ``out_dir`` as a Path."""
    from ..policies import load_policy

    out_dir = check_run(pgrid.grid, out_dir, workers, executor, address=address)
    check_journal_path(out_dir / JOURNAL_NAME, PERTURB)
    direction = pgrid.grid.episode.direction
    load_policy(pgrid.grid.policy, direction=direction)
    push = load_policy(pgrid.push_policy, direction=direction, what="push_policy")
    if "push" in pgrid.tests.tests:
        period = 1.0 / push.spec.control_hz
        every = pgrid.tests.push.interval / period
        if int(round(every)) < 1 or abs(every - round(every)) > 1e-6:
            from ..errors import EvalError

            raise EvalError(
                f"⟦push_interval_s⟧ = {pgrid.tests.push.interval:g} s is not a multiple of the push policy's "
                f"control period ({period:g} s); valid: a multiple of it"
            )
    resumable(out_dir, pgrid.config_hash(), resume, PERTURB)
    return out_dir


def run_perturb(
    pgrid: PerturbGrid,
    out_dir,
    resume: bool = False,
    workers: int = 1,
    executor: str = "process",
    on_record: Callable[[dict], None] | None = None,
    on_cache: Callable[[str], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    pool: Executor | None = None,
    limit: int | None = None,
    address: str | None = None,
) -> PerturbRun:
    """Run every pending start of ``pgrid`` and journal its records in ``out_dir``. ``on_record(record)`` after
    each journaled record, ``on_cache(line)`` after each grasp-cache chunk, ``on_start(n_cache_jobs, n_starts)``
    once the pending work is known; ``pool``: an open executor to run on; ``limit``: at most this many starts."""
    out_dir = check_perturb(pgrid, out_dir, workers, executor, resume, address if pool is None else None)
    grid = pgrid.grid
    cfg = perturb_job_config(pgrid)
    starts = pgrid.starts()
    result = PerturbRun(out_dir, 0, 0, 0)
    with contextlib.ExitStack() as stack:
        journal = stack.enter_context(Journal(out_dir, cfg["config"], cfg["hash"], resume, PERTURB))
        pending, total = [], 0
        for s in starts:
            keys = pgrid.record_keys(s)
            total += len(keys)
            if any(k not in journal.done for k in keys):
                pending.append(s)
        result.n_total = total
        result.n_skipped = sum(1 for s in starts for k in pgrid.record_keys(s) if k in journal.done)
        if limit is not None:
            pending = pending[: max(0, limit)]
        cells = []
        for s in pending:
            if (s.tip, s.obj) not in cells:
                cells.append((s.tip, s.obj))
        gcfg = job_config(grid)
        warm = [(gcfg, tip, obj, c) for tip, obj in cells for c in range(len(chunks(grid.cache_candidates)))]
        warm = warm if grid.grasp_cache else []
        if on_start:
            on_start(len(warm), len(pending))
        recs: list[dict] = []

        def cache_done(rec: dict) -> None:
            recs.append(rec)
            if on_cache:
                on_cache(chunk_line(rec))

        def start_done(records: list[dict]) -> None:
            for r in records:
                if r["key"] not in journal.done:
                    journal.append(r)
                    result.n_run += 1
                    if on_record:
                        on_record(r)

        with contextlib.ExitStack() as own:
            runner = pool if pool is not None else own.enter_context(Executor(executor, workers, address))
            t0 = time.perf_counter()
            for batch in twins_last([grid], warm):
                if batch:
                    runner.run(warm_job, batch, cache_done)
            result.phases["caches"] = time.perf_counter() - t0
            result.cache_lines = cell_lines(recs)
            t0 = time.perf_counter()
            runner.run(perturb_job, [(cfg, s) for s in pending], start_done)
            result.phases["tests"] = time.perf_counter() - t0
    return result

"""One executor for every batch of jobs (grid episodes and grasp caches, tuner candidates, sweep points).

A job is one call ``job_fn(job)``: ``job_fn`` a module-level function (picklable by reference), ``job`` a
picklable value that carries everything the job needs, seeds included, so a result never depends on where or
in which order the job ran. Where: this process (``workers`` = 1), a pool of ``workers`` processes started
with ``spawn`` on first use (fresh interpreters: nothing inherited from the driver), or Ray
(:mod:`.ray_exec`). Results come back in completion order (:meth:`Executor.run`) or in job order
(:meth:`Executor.map`).
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Iterable
from typing import Any

from ..errors import EvalError

#: The executors a run may name (``--executor``).
EXECUTORS = ("process", "ray")


class Executor:
    """Where jobs run, kept open across calls (a sweep runs many batches through one): this process
    (``workers`` = 1, or a single job before any pool was started), a pool of ``workers`` spawned processes
    (started on first use, kept until :meth:`close`), or Ray (``executor`` = "ray": a local runtime with
    ``workers`` CPUs, or the cluster at ``address`` / ``RAY_ADDRESS``). Use as a context manager (closing
    stops the processes)."""

    def __init__(self, executor: str = "process", workers: int = 1, address: str | None = None):
        if executor not in EXECUTORS:
            raise EvalError(f"executor = {executor!r}; valid: process, ray")
        self.executor, self.workers, self.address = executor, workers, address
        self._pool = None
        self._ray = None

    def connect(self) -> Executor:
        """Connect to Ray now (``executor`` = "ray"; else nothing), so that a cluster that refuses the connection
        does so before the caller writes anything. EvalError (one line) when it cannot connect."""
        if self.executor == "ray" and self._ray is None:
            from .ray_exec import RaySession

            self._ray = RaySession(self.workers, self.address).open()
        return self

    def run(self, job_fn: Callable[[Any], Any], jobs: Iterable, on_result: Callable[[Any], None] | None = None) -> None:
        """Run every job; ``on_result(result)`` per finished job, in completion order."""
        jobs = list(jobs)
        handle = on_result if on_result is not None else _ignore
        if self.executor == "ray":
            self.connect()
            self._ray.run(job_fn, jobs, handle)
        elif self.workers == 1 or (len(jobs) <= 1 and self._pool is None):
            for job in jobs:
                handle(job_fn(job))
        else:
            for result in self._open_pool().imap_unordered(job_fn, jobs, chunksize=1):
                handle(result)

    def map(self, job_fn: Callable[[Any], Any], jobs: Iterable, on_result: Callable[[Any], None] | None = None) -> list:
        """Run every job; returns the results in job order (``on_result(result)`` per finished job, in
        completion order, e.g. a progress bar)."""
        jobs = list(jobs)
        results: list = [None] * len(jobs)

        def put(indexed) -> None:
            i, result = indexed
            results[i] = result
            if on_result is not None:
                on_result(result)

        self.run(_indexed, [(job_fn, i, job) for i, job in enumerate(jobs)], put)
        return results

    def _open_pool(self):
        if self._pool is None:
            import multiprocessing as mp

            ctx = mp.get_context("spawn")
            try:  # workers start with SIGINT ignored (kept across exec), so Ctrl-C during their imports prints nothing
                previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            except ValueError:  # not the main thread: leave signals alone
                previous = None
            try:
                self._pool = ctx.Pool(processes=self.workers, initializer=_init_worker)
            finally:
                if previous is not None:
                    signal.signal(signal.SIGINT, previous)
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None
        if self._ray is not None:
            self._ray.close()
            self._ray = None

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_jobs(
    jobs: Iterable,
    job_fn: Callable[[Any], Any],
    workers: int = 1,
    executor: str = "process",
    address: str | None = None,
    on_result: Callable[[Any], None] | None = None,
) -> None:
    """One batch on a fresh :class:`Executor` (closed afterwards); ``on_result(result)`` in completion order."""
    with Executor(executor, workers, address) as ex:
        ex.run(job_fn, jobs, on_result)


def _indexed(job: tuple) -> tuple[int, Any]:
    """``(job_fn, i, value)`` -> ``(i, job_fn(value))`` (how :meth:`Executor.map` keeps the job order)."""
    job_fn, i, value = job
    return i, job_fn(value)


def _ignore(_result) -> None:
    pass


def _init_worker() -> None:
    """Worker set-up: one BLAS thread; SIGINT ignored (Ctrl-C reaches the whole process group: the driver
    stops the pool and prints one line instead of a traceback per worker)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    signal.signal(signal.SIGINT, signal.SIG_IGN)

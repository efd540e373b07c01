"""Ray executor for grids larger than one machine (``pip install tipcast[ray]``).

Each job (a grasp-cache build or one episode) becomes a Ray task running the same worker code as the local
process pool (the grid passes its job function in: this module imports nothing of the grid); results come
back in completion order and the driver journals each episode at once, so ``--resume`` works the same way.
Connects to ``address`` (``--address``) or ``RAY_ADDRESS`` if set, else starts a local Ray runtime with
``workers`` CPUs. At most ``2 * workers`` tasks are in flight. A :class:`RaySession` stays connected across
calls (a sweep runs many batches); :func:`run_ray` is one call.
"""
from __future__ import annotations

import os

from ..errors import EvalError


def require_ray():
    """The ``ray`` module, or EvalError (one line) when it cannot be imported; the grid calls this before
    it writes anything, so ``--executor ray`` without Ray leaves no journal behind."""
    try:
        import ray
    except Exception as exc:  # noqa: BLE001 - ImportError, or a broken installation
        raise EvalError(f"--executor = 'ray' needs Ray ({type(exc).__name__}: {str(exc)[:80]}); valid: process, "
                        "or ray after pip install 'tipcast[ray]'".replace("\n", " ")) from None
    return ray


class RaySession:
    """A Ray connection for ``workers`` tasks in flight: started by :meth:`open` (a local runtime, or the
    cluster at ``address`` / ``RAY_ADDRESS``; an already initialised Ray is used as it is) and shut down by
    :meth:`close` only if this session started it."""

    def __init__(self, workers: int, run_job, address: str | None = None):
        self.workers, self.address, self.run_job = workers, address, run_job
        self._started = False
        self._remote = None

    def open(self) -> "RaySession":
        ray = require_ray()
        if not ray.is_initialized():
            address = self.address or os.environ.get("RAY_ADDRESS")
            kw = {"address": address} if address else {"num_cpus": self.workers}
            try:
                ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False, **kw)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise EvalError(f"--address = {address!r}: cannot connect to Ray ({' '.join(str(exc).split())[:120]}); "
                                "valid: the address of a running Ray cluster (ray start --head), or none for a "
                                "local runtime") from None
            self._started = True
        self._remote = ray.remote(num_cpus=1)(self.run_job)
        return self

    def run(self, jobs: list, handle) -> None:
        """Run ``jobs``, each one ``run_job(job)`` call in a Ray task (``run_job`` must be importable by the
        workers, e.g. a module-level function): grasp caches first, then episodes; ``handle(*result)`` per
        finished job, in completion order."""
        import ray

        warm = [j for j in jobs if j[0] == "warm"]
        eps = [j for j in jobs if j[0] != "warm"]
        for batch in (warm, eps):
            pending, queue = [], list(batch)
            try:
                while queue or pending:
                    while queue and len(pending) < 2 * self.workers:
                        pending.append(self._remote.remote(queue.pop(0)))
                    done, pending = ray.wait(pending, num_returns=1)
                    for ref in done:
                        handle(*ray.get(ref))
            except BaseException:
                for ref in pending:
                    try:
                        ray.cancel(ref, force=True)
                    except Exception:  # noqa: BLE001 - already finished or gone
                        pass
                raise

    def close(self) -> None:
        if self._started:
            import ray
            ray.shutdown()
            self._started = False


def run_ray(jobs: list, workers: int, handle, run_job, address: str | None = None) -> None:
    """Run ``jobs`` on Ray: each job is one ``run_job(job)`` call in a Ray task; ``handle(*result)`` per
    finished job, in completion order."""
    session = RaySession(workers, run_job, address).open()
    try:
        session.run(jobs, handle)
    finally:
        session.close()

"""Ray backend of :class:`eval.exec.pool.Executor`, for runs larger than one machine (``pip install tipcast[ray]``).

Each job becomes one Ray task running the same job function as the local process pool; results come back in
completion order, so the driver handles each at once (a grid journals each episode as it finishes, and
``--resume`` works the same way). Connects to ``address`` (``--address``) or ``RAY_ADDRESS`` if set, else starts
a local Ray runtime with ``workers`` CPUs. At most ``2 * workers`` tasks are in flight. A :class:`RaySession`
stays connected across calls (a sweep runs many batches).
"""

from __future__ import annotations

import os
from collections.abc import Callable

from ..errors import EvalError


def require_ray():
    """The ``ray`` module, or EvalError (one line) when it cannot be imported; the grid calls this before
    it writes anything, so ``--executor ray`` without Ray leaves no journal behind."""
    try:
        import ray
    except Exception as exc:  # noqa: BLE001 - ImportError, or a broken installation
        raise EvalError(
            f"⟦executor⟧ = 'ray' needs Ray ({type(exc).__name__}: {str(exc)[:80]}); valid: process, "
            "or ray after pip install 'tipcast[ray]'".replace("\n", " ")
        ) from None
    return ray


#: Seconds a probe of ``--address`` waits for the cluster's port before the run is refused.
PROBE_S = 3.0


def check_address(address: str | None, executor: str = "ray", timeout_s: float = PROBE_S) -> None:
    """Refuse (EvalError, one line, within ``timeout_s``) an ``--address`` that cannot be a running Ray cluster:
    given without ``--executor ray``, empty, not ``HOST:PORT`` (or ``ray://HOST:PORT``, or ``auto``), or a port
    where nothing accepts a TCP connection (a dead address would otherwise make ``ray.init`` hang for minutes).
    ``address`` None: ``RAY_ADDRESS`` when set (with ``--executor ray``), else nothing to check."""
    import socket

    if address is not None and executor != "ray":
        raise EvalError(f"--address = {address!r} needs --executor ray; valid: --executor ray --address HOST:PORT")
    if executor != "ray":
        return
    what = "--address"
    if address is None:
        address, what = os.environ.get("RAY_ADDRESS"), "RAY_ADDRESS"
        if not address:
            return
    text = str(address).strip()
    if not text:
        raise EvalError(f"{what} = '' is empty; valid: the address of a running Ray cluster (HOST:PORT or auto)")
    if text == "auto" or text == "local":
        return
    hostport = text.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise EvalError(f"{what} = {text!r}; valid: HOST:PORT of a running Ray cluster (port 1..65535), or auto")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        reason = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or type(exc).__name__)
        raise EvalError(
            f"{what} = {text!r}: no Ray cluster answers there ({reason} within {timeout_s:g} s); valid: the address "
            "of a running Ray cluster (ray start --head), or leave it out for a local runtime"
        ) from None


class RaySession:
    """A Ray connection for ``workers`` tasks in flight: started by :meth:`open` (a local runtime, or the
    cluster at ``address`` / ``RAY_ADDRESS``; an already initialised Ray is used as it is) and shut down by
    :meth:`close` only if this session started it."""

    def __init__(self, workers: int, address: str | None = None):
        self.workers, self.address = workers, address
        self._started = False
        self._remotes: dict = {}

    def open(self) -> RaySession:
        ray = require_ray()
        if not ray.is_initialized():
            address = self.address or os.environ.get("RAY_ADDRESS")
            kw = {"address": address} if address else {"num_cpus": self.workers}
            try:
                ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False, **kw)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise EvalError(
                    f"⟦address⟧ = {address!r}: cannot connect to Ray ({' '.join(str(exc).split())[:120]}); "
                    "valid: the address of a running Ray cluster (ray start --head), or none for a "
                    "local runtime"
                ) from None
            self._started = True
        return self

    def run(self, job_fn: Callable, jobs: list, on_result: Callable) -> None:
        """Run each job as one ``job_fn(job)`` Ray task (``job_fn`` importable by the workers: a module-level
        function); ``on_result(result)`` per finished job, in completion order. On an error (or Ctrl-C) the
        tasks still pending are cancelled."""
        import ray

        remote = self._remotes.get(job_fn)
        if remote is None:
            remote = self._remotes[job_fn] = ray.remote(num_cpus=1)(job_fn)
        pending, queue = [], list(jobs)
        try:
            while queue or pending:
                while queue and len(pending) < 2 * self.workers:
                    pending.append(remote.remote(queue.pop(0)))
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    on_result(ray.get(ref))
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
        self._remotes = {}

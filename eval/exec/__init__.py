"""Where jobs run: one generic executor for the grid, the tuner and the sweep (and whatever runs many
independent jobs next). Imports nothing of the eval package but :mod:`eval.errors`.

Modules: :mod:`.pool` (:class:`Executor`: this process, a spawn pool, or Ray; :func:`run_jobs`),
:mod:`.ray_exec` (the Ray backend), :mod:`.state` (:func:`process_state`: a worker's per-process state).
"""

from .pool import EXECUTORS, Executor, run_jobs
from .ray_exec import check_address, require_ray
from .state import process_state

__all__ = ["EXECUTORS", "Executor", "check_address", "process_state", "require_ray", "run_jobs"]

"""Everything a grid run needs checked before it writes anything (EvalError / PathError, one line)."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import EvalError, opt
from ..exec import EXECUTORS
from .journal import JOURNAL_NAME, check_journal_path
from .spec import GridSpec, _is_int


def check_run(
    grid: GridSpec,
    out_dir,
    workers: int = 1,
    executor: str = "process",
    save_trajectories: bool = False,
    address: str | None = None,
) -> Path:
    """Check everything :func:`eval.experiment.driver.run_grid` needs before it writes anything (raises
    EvalError / PathError): the executor (Ray importable for ``"ray"``), the worker count, ``out_dir`` (a folder
    or creatable, its journal a regular file if present, ``trajectories/`` a folder if present) and the
    grasp-cache folder; with Ray, that ``address`` (or ``RAY_ADDRESS``) answers
    (:func:`eval.exec.check_address`, a few seconds at most). Returns ``out_dir`` as a Path."""
    from fingertips.common import check_out_dir

    if executor not in EXECUTORS:
        raise EvalError(f"{opt('executor')} = {executor!r}; valid: process, ray")
    if not _is_int(workers) or not (1 <= workers <= 256):
        raise EvalError(f"{opt('workers')} = {workers}; valid: 1..256")
    out_dir = check_out_dir(out_dir, "⟦out⟧")
    check_journal_path(out_dir / JOURNAL_NAME)
    traj = out_dir / "trajectories"
    if save_trajectories and os.path.lexists(traj) and (os.path.islink(traj) or not os.path.isdir(traj)):
        raise EvalError(f"⟦out⟧: {traj} is not a folder; valid: a folder for the trajectories (move it away)")
    if grid.grasp_cache:
        from ..sim.grasp_cache import default_cache_dir

        check_out_dir(
            grid.cache_dir if grid.cache_dir else default_cache_dir(),
            opt("cache_dir") if grid.cache_dir else "grasp cache folder ($TIPCAST_CACHE/grasps)",
        )
    from ..exec import check_address

    if executor == "ray":
        from ..exec import require_ray

        require_ray()
    check_address(address, executor)
    return out_dir

"""The adaptive study of ``tipcast sweep --search``: Optuna, ask-and-tell, in a file-based JournalStorage.

The study lives in ``OUT/study.journal`` (Optuna's JournalFileBackend: appends under a file lock, so several
sweep processes may share it and an interrupted one resumes from it). Each trial asks (kx, ky) in the sweep's
bounds (1/m), rounded to :data:`~eval.sweep.options.SEARCH_STEP`; the sampler is TPE (constant liar for
batches) or CMA-ES, seeded by the sweep's seed. Successive halving on episodes: a trial reports its objective
after each rung (episodes per cell, :meth:`~eval.sweep.options.SearchSpec.rungs`) and Optuna's
SuccessiveHalvingPruner stops the weaker ones. An infeasible point (fingertip, mold or hand stage refused it)
is told as failed, with its reason in the trial's user attributes. Every trial records its owner (host,
process id); on resume, trials left running by a process on this host that is gone are closed as
"interrupted" and their points asked again first (their finished episodes are in the point journals, so
nothing is lost).
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

from ..errors import EvalError
from .options import SEARCH_STEP
from .store import STUDY_FILE


def require_optuna(sampler: str):
    """The ``optuna`` module (and ``cmaes`` for the CMA-ES sampler), or EvalError naming the flag."""
    try:
        import optuna
    except Exception as exc:  # noqa: BLE001
        raise EvalError(f"⟦search⟧ needs Optuna ({type(exc).__name__}); valid: pip install optuna") from None
    if sampler == "cmaes":
        try:
            import cmaes  # noqa: F401
        except Exception as exc:  # noqa: BLE001
            raise EvalError(
                f"⟦sampler⟧ = 'cmaes' needs the cmaes package ({type(exc).__name__}); valid: tpe, or "
                "cmaes after pip install cmaes"
            ) from None
    return optuna


def open_study(spec, out: Path):
    """Create or load the sweep's study in ``out/study.journal``."""
    optuna = require_optuna(spec.search.sampler)
    import warnings

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    s = spec.search
    seed = spec.grid.seed
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if s.sampler == "tpe":
            sampler = optuna.samplers.TPESampler(
                seed=seed, n_startup_trials=max(2, min(10, s.trials // 4)), constant_liar=True, multivariate=True
            )
        else:
            sampler = optuna.samplers.CmaEsSampler(
                seed=seed, n_startup_trials=1, consider_pruned_trials=True, popsize=max(4, s.batch)
            )
        pruner = optuna.pruners.SuccessiveHalvingPruner(
            min_resource=s.min_episodes, reduction_factor=s.eta, min_early_stopping_rate=0
        )
        path = Path(out) / STUDY_FILE
        _cut_partial(path)
        storage = JournalStorage(JournalFileBackend(str(path)))
        return optuna.create_study(
            study_name=f"tipcast-sweep-{spec.config_hash()[:16]}",
            storage=storage,
            sampler=sampler,
            pruner=pruner,
            direction="maximize",
            load_if_exists=True,
        )


def _cut_partial(path: Path) -> None:
    """Cut a partial last line left by a killed process (under Optuna's own file lock, so a line another live
    process is appending is never cut) before this process appends to the journal."""
    import os

    from optuna.storages.journal import JournalFileSymlinkLock

    from .study_file import truncate_partial

    if not (os.path.lexists(path) and os.path.getsize(path) > 0):
        return
    lock = JournalFileSymlinkLock(str(path))
    lock.acquire()
    try:
        truncate_partial(path)
    finally:
        lock.release()


def distributions(spec) -> dict:
    import optuna

    return {
        "kx": optuna.distributions.FloatDistribution(spec.kx.lo, spec.kx.hi),
        "ky": optuna.distributions.FloatDistribution(spec.ky.lo, spec.ky.hi),
    }


def point_of(params: dict, spec) -> tuple[float, float]:
    """The (kx, ky) point (1/m) a trial's parameters stand for: rounded to SEARCH_STEP, kept in bounds."""

    def r(v, rng):
        q = round(round(float(v) / SEARCH_STEP) * SEARCH_STEP, 6)
        return min(max(q, rng.lo), rng.hi)

    return r(params["kx"], spec.kx), r(params["ky"], spec.ky)


def owner() -> dict:
    return {"host": socket.gethostname(), "pid": os.getpid()}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def recover(study) -> int:
    """Close trials left running by a gone process on this host as failed ("interrupted") and ask their
    points again first. Returns how many were recovered."""
    from optuna.trial import TrialState

    host = socket.gethostname()
    n = 0
    waiting = {
        (t.params.get("kx"), t.params.get("ky")) for t in study.get_trials(deepcopy=False, states=(TrialState.WAITING,))
    }
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        own = t.user_attrs.get("owner") or {}
        if (
            own.get("host") == host
            and isinstance(own.get("pid"), int)
            and not _alive(own["pid"])
            and own["pid"] != os.getpid()
        ):
            study.tell(t.number, state=TrialState.FAIL)  # failed without "infeasible": interrupted
            key = (t.params.get("kx"), t.params.get("ky"))
            if None not in key and key not in waiting:
                study.enqueue_trial({"kx": key[0], "ky": key[1]}, skip_if_exists=False)
                waiting.add(key)
            n += 1
    return n


def counts(study) -> tuple[int, int]:
    """(finished trials: complete, pruned or infeasible; trials running elsewhere)."""
    from optuna.trial import TrialState

    done = running = 0
    for t in study.get_trials(deepcopy=False):
        if t.state in (TrialState.COMPLETE, TrialState.PRUNED):
            done += 1
        elif t.state == TrialState.FAIL and t.user_attrs.get("infeasible"):
            done += 1
        elif t.state == TrialState.RUNNING:
            running += 1
    return done, running

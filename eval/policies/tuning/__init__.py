"""Tune tipcast's built-in gait policy with CMA-ES (stock fingertip only), then freeze it to a JSON file.

``tipcast policy tune --seed 0 --out FILE.json`` runs :func:`tune` and reproduces the shipped
``eval/policies/builtin_gait.json`` (package data, never written by the tuner: compare or copy it by hand) in
``FILE.json``: the CMA-ES seed, the per-generation episode seeds and the evaluation
budget (counted in candidate evaluations, not wall time) are all fixed, and MuJoCo is deterministic, so the
same seed gives the same file on the same build. Modules: :mod:`eval.policies.tuning.coding` (the search space),
:mod:`eval.policies.tuning.search` (CMA-ES through :func:`eval.sim.runner.run_episode`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ...errors import EvalError, check_seed
from ...exec import Executor
from ...sim.episode import TASK_AXIS_H  # the axis (hand frame) the built-in gait turns the object about
from .coding import N_CODE, decode  # noqa: F401
from .search import CACHE_SEED, TILTS_DEG, TuneConfig, tune_direction

#: tipcast's packages: ``--out`` may not point into any of them.
PACKAGES = ("fingertips", "molds", "hand_models", "eval")


def check_request(
    seed: int, evals: int | None, workers: int, out: Path | None, base: TuneConfig = TuneConfig()
) -> TuneConfig:
    """Validate a tuning request before any work (raises EvalError / PathError); returns its configuration
    (``base`` with the seed, budget and workers of the request). ``out`` is required: a new or tipcast-free
    ``.json`` path outside the installed packages (the shipped policy file is never overwritten)."""
    from dataclasses import replace

    check_seed(seed)
    cfg = replace(base, seed=seed, workers=int(workers), evals=base.evals if evals is None else int(evals))
    if cfg.evals < cfg.popsize:
        raise EvalError(f"⟦evals⟧ = {cfg.evals}; valid: >= {cfg.popsize} (one generation)")
    if not 1 <= cfg.workers <= 64:
        raise EvalError(f"⟦workers⟧ = {workers}; valid: 1 to 64")
    check_out_path(out)
    return cfg


def check_out_path(out: Path | None) -> None:
    """Refuse (EvalError / PathError) a missing ``--out``, one that is not a writable ``.json`` file path, and
    one inside tipcast's installed packages (where the shipped ``builtin_gait.json`` lives)."""
    import os
    from importlib.util import find_spec

    from fingertips.common import check_out_file

    if out is None:
        raise EvalError(
            "⟦out⟧ is missing; valid: a .json path for the tuned policy (the shipped "
            "eval/policies/builtin_gait.json is package data and is never overwritten)"
        )
    check_out_file(out, "⟦out⟧", (".json",))
    target = os.path.realpath(out)
    for pkg in PACKAGES:
        for root in find_spec(pkg).submodule_search_locations:
            root = os.path.realpath(root)
            if os.path.commonpath([target, root]) == root:
                raise EvalError(
                    f"⟦out⟧ = {str(out)!r} is inside the installed {pkg} package; valid: a .json path "
                    "outside tipcast's packages (the shipped policy file is never overwritten)"
                )


def tune(
    seed: int = 0,
    out: Path | None = None,
    evals: int | None = None,
    workers: int = 2,
    cache_dir: str | None = None,
    log: Callable[[str], None] = print,
    tick: Callable[[], None] = lambda: None,
    base: TuneConfig = TuneConfig(),
) -> dict:
    """Tune the built-in policy on the stock fingertip and write the policy JSON to ``out`` (required, checked
    by :func:`check_out_path`: never the shipped file). One gait per direction (``evals`` candidate evaluations
    each); ``base`` holds the rest of the protocol (the shipped one by default). Returns the written dict."""
    from fingertips.common import atomic_write_bytes, json_bytes, version_of

    from ..pad_gait import policy_dict

    cfg = check_request(seed, evals, workers, out, base)
    gaits, records = {}, []
    with Executor("process", cfg.workers) as pool:  # one pool for both directions
        for direction in cfg.directions:
            gait, rec = tune_direction(cfg, direction, TASK_AXIS_H, cache_dir, log, tick, pool=pool)
            gaits[direction] = gait
            records.append(rec)
    provenance = {
        "tool": "tipcast policy tune",
        "seed": seed,
        "fingertip": "stock",
        "hand": "eval.hands.hand_spec(stock) = hand_models.variant_spec(stock, base=builtin)",
        "mujoco": version_of("mujoco"),
        "optimizer": "CMA-ES (cma)",
        "search_space": "pad ellipses (sweep along n x a, press along n) mapped through the pad Jacobians at the "
        "episode's grasp (eval/policies/pad_gait.py, eval/tuning/coding.py)",
        "config": cfg.to_dict(),
        "evals_per_direction": cfg.evals,
        "episode_loop": "eval.runner.run_episode (the evaluation's own loop and thresholds)",
        "start_states": f"stock-tip grasp caches built with seed {CACHE_SEED} (the evaluation uses seed 0), "
        f"checked at tilts {'/'.join(f'{t:g}' for t in TILTS_DEG)} plus 0/90/180/270",
        "randomisation": "object mass x U(0.8, 1.2), friction x U(0.85, 1.15)",
        "fitness": "mean over episodes of turns in the commanded direction (0.5 s mean rate clipped to 0.8 rad/s) "
        "+ 0.5 * held fraction - 1 * dropped + 0.5 * stock patch-equivalent landing fraction",
        "reproducible": True,
        "directions": records,
    }
    d = policy_dict(gaits, provenance, task_axis_h=TASK_AXIS_H, control_hz=20.0)
    atomic_write_bytes(Path(out), json_bytes(d))
    return d


__all__ = ["TuneConfig", "check_out_path", "check_request", "tune"]

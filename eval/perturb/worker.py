"""The worker side of a perturbation run: one start (fingertip, object, tilt, grasp index) and all its tests, in
any process.

A job carries the run's configuration (:func:`job_config`), so it pickles small. The start's grasp is dealt
exactly as ``tipcast eval`` deals episode ``index`` of the cell (:func:`eval.experiment.seeding.dealt`: the
i-th of the cell's candidate order that is stable on the tip) and seeded by the cell and that candidate
(:func:`eval.experiment.seeding.episode_seed`), so two tips that keep a candidate meet it with the same seed and
the same random pushes (paired by candidate). Scenes and grasp sets are the evaluation grid's per-process state
(:func:`eval.experiment.worker.grid_state`). Every ramp and impulse starts from a copy of one held state.
"""

from __future__ import annotations

import math

import numpy as np

from ..experiment.seeding import candidate_order, dealt, episode_seed
from ..experiment.worker import cell_grasps, grid_state, job_config
from ..sim.runner import muted_warnings
from .impulse import impulse
from .keys import record_key
from .push import push_episode
from .ramp import ramp
from .spec import PerturbGrid, StartTask, perturb_grid_from_config
from .start import hold_start

_GRIDS: dict[str, PerturbGrid] = {}
_POLICIES: dict[tuple, object] = {}


def perturb_job_config(pgrid: PerturbGrid) -> dict:
    """What a job carries: the perturbation configuration and hash, and the evaluation grid's job config."""
    return {
        "config": pgrid.config(),
        "hash": pgrid.config_hash(),
        "cache_dir": pgrid.grid.cache_dir,
        "grid": job_config(pgrid.grid),
    }


def _pgrid(cfg: dict) -> PerturbGrid:
    if cfg["hash"] not in _GRIDS:
        _GRIDS.clear()
        _GRIDS[cfg["hash"]] = perturb_grid_from_config(cfg["config"], cfg.get("cache_dir"))
    return _GRIDS[cfg["hash"]]


def _policy(ref: str, direction: int):
    from ..policies import load_policy

    key = (ref, direction)
    if key not in _POLICIES:
        _POLICIES[key] = load_policy(ref, direction=direction)
    return _POLICIES[key]


def perturb_job(job: tuple) -> list[dict]:
    """Run every test of one start: ``job`` = (cfg, start); returns its journal records in key order."""
    cfg, start = job
    return run_start(cfg, start)


def _test_s(pg: PerturbGrid, dt: float) -> float:
    t = pg.tests
    out = 0.0
    if "ramp" in t.tests:
        out = max(out, t.ramp.longest_s() + 2 * dt)
    if "impulse" in t.tests:
        out = max(out, t.impulse.observe_s + 2 * dt)
    return out


def run_start(cfg: dict, start: StartTask) -> list[dict]:
    """The records of every test of ``start`` (a ``no_grasp`` / ``skipped`` record per test where the cell has
    no stable grasp / fewer than ``index + 1``)."""
    pg = _pgrid(cfg)
    grid, tests = pg.grid, pg.tests
    state = grid_state(cfg["grid"])
    grasps, _source = cell_grasps(state, start.tip, start.obj, start.tilt)
    mine = dealt(candidate_order(grid.seed, start.obj, start.tilt, grid.cache_candidates), grasps)
    base = {"tip": start.tip, "object": start.obj, "tilt": float(start.tilt), "index": start.index}
    out: list[dict] = []

    def add(test: str, direction: str, magnitude, summary: dict, cand, seed: int) -> None:
        out.append(
            {
                "key": record_key(start, test, direction, magnitude),
                **base,
                "candidate": cand,
                "seed": seed,
                "test": test,
                "direction": direction,
                "magnitude": magnitude,
                "summary": summary,
            }
        )

    def each(fn) -> None:
        if "ramp" in tests.tests:
            for d in tests.ramp.dirs():
                fn("ramp", d, None)
        if "impulse" in tests.tests:
            for d in tests.impulse.dirs():
                for j in tests.impulse.impulses:
                    fn("impulse", d, float(j))
        if "push" in tests.tests:
            for m in tests.push.magnitudes:
                fn("push", None, float(m))

    if not mine or start.index >= len(mine):
        outcome = "no_grasp" if not mine else "skipped"
        seed = episode_seed(grid.seed, start.obj, start.tilt, start.index)
        each(lambda test, d, mag: add(test, d.name if d else "random", mag, {"outcome": outcome}, None, seed))
        return out
    cand = mine[start.index]
    seed = episode_seed(grid.seed, start.obj, start.tilt, cand)
    ep_seed = int(np.random.default_rng(seed).integers(0, 2**63 - 1))
    scene = state.cells.scene(start.tip, start.obj, start.tilt)
    grasp = grasps[cand]
    episode = grid.episode
    held = None
    base_rot = None
    with muted_warnings():
        if "ramp" in tests.tests or "impulse" in tests.tests:
            hold = _policy(grid.policy, episode.direction)
            dt = 1.0 / hold.spec.control_hz
            held = hold_start(scene, hold, grasp, ep_seed, episode, tests.hold_s, _test_s(pg, dt))

        def run(test: str, d, mag) -> None:
            nonlocal base_rot
            if test == "ramp":
                add(test, d.name, None, ramp(held.fork(), d, tests.ramp, episode), cand, seed)
            elif test == "impulse":
                s = impulse(held.fork(), d, mag, tests.impulse, tests.ramp, episode)
                add(test, d.name, mag, s, cand, seed)
            else:
                policy = _policy(pg.push_policy, episode.direction)
                s = push_episode(scene, policy, grasp, ep_seed, seed, mag, tests.push, episode)
                if mag == 0.0:
                    base_rot = s["rot_turns"]
                s["rot_kept"] = _kept(s["rot_turns"], base_rot)
                add(test, "random", mag, s, cand, seed)

        each(run)
    return out


def _kept(rot: float, base: float | None) -> float | None:
    """Rotation kept under pushes: turns / the unpushed turns of the same grasp (None where that is not positive)."""
    if base is None or not (base > 0.0) or not math.isfinite(rot):
        return None
    return float(f"{rot / base:.6g}")

"""The worker side of a grid: a process's state per grid configuration, and one episode or grasp cache run in it.

A job names its grid by configuration (:func:`job_config`: the journal header's config, its hash and the
grasp-cache folder), so it pickles small and any process can run it. Each process builds the grid, its policy
and its :class:`eval.sim.cells.Cells` (scenes, grasp sets) once per configuration hash
(:func:`eval.exec.process_state`). A cell whose grasp cache holds no grasp stable at every checked tilt gets a
record with termination ``no_grasp`` (nothing simulated; it counts as a failed episode).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..exec import process_state
from ..sim.cells import Cells
from .keys import key_stem
from .seeding import candidate_order, dealt, episode_seed
from .spec import EpisodeTask, GridSpec, grid_from_config


@dataclass
class GridState:
    """One grid configuration in this process: the grid, its policy and its cells."""

    grid: GridSpec
    policy: object
    cells: Cells


def job_config(grid: GridSpec) -> dict:
    """What a job carries of its grid: ``{"config", "hash", "cache_dir"}`` (inverse: :func:`grid_state`)."""
    return {"config": grid.config(), "hash": grid.config_hash(), "cache_dir": grid.cache_dir}


def grid_state(cfg: dict) -> GridState:
    """This process's :class:`GridState` of the grid configuration ``cfg`` (:func:`job_config`)."""
    return process_state(cfg["hash"], lambda: _build_state(cfg))


def _build_state(cfg: dict) -> GridState:
    from ..policies import load_policy

    grid = grid_from_config(cfg["config"], cfg.get("cache_dir"))
    policy = load_policy(grid.policy, direction=grid.episode.direction)
    cells = Cells(
        {s.name: s for s in grid.fingertips},
        {o.name: o for o in grid.objects},
        grid.physics,
        grid.tilts,
        grid.episode.task_axis_h,
        grid.cache_candidates,
        grid.cache_seed,
        grid.cache_dir,
        {h.tip: h for h in grid.hands},
    )
    return GridState(grid, policy, cells)


def cell_grasps(state: GridState, tip: str, obj: str, tilt: float) -> tuple[dict, str]:
    """(candidate index -> grasp, source) of a cell: the cache's grasps stable at every checked tilt (possibly
    none), or {0: the canonical grasp of the scene at ``tilt`` (deg)} when the grid runs without a cache."""
    from ..sim.canonical import canonical_grasp

    if not state.grid.grasp_cache:
        return {0: canonical_grasp(state.cells.scene(tip, obj, tilt), state.grid.episode.task_axis_h)}, "canonical"
    return state.cells.grasp_set(tip, obj).by_candidate(), "cache"


def run_episode_task(cfg: dict, task: EpisodeTask, renderer=None) -> tuple[dict, object]:
    """Run one episode in this process: (its journal record, its :class:`eval.sim.runner.EpisodeResult`, None
    for a ``no_grasp`` or ``skipped`` record). ``renderer``: see :func:`eval.sim.runner.run_episode`.

    With the grasp cache, episode i of the cell starts from the i-th of its stable candidates in the cell's
    order (:func:`.seeding.dealt`) and is seeded by that candidate; a cell with no stable candidate gives a
    ``no_grasp`` record (a failed episode), an index past the stable ones a ``skipped`` record (not run, not
    counted). Without the cache: the canonical grasp plus seeded joint noise, seeded by the episode index."""
    from ..sim.runner import run_episode

    state = grid_state(cfg)
    grid = state.grid
    scene = state.cells.scene(task.tip, task.obj, task.tilt)
    grasps, source = cell_grasps(state, task.tip, task.obj, task.tilt)
    base = {
        "key": task.key,
        "tip": task.tip,
        "object": task.obj,
        "tilt": task.tilt,
        "index": task.index,
        "replicate": task.index // grid.episodes,
        "grasp_source": source,
        "n_grasps": len(grasps),
        "policy": state.policy.spec.name,
    }
    episode = grid.episode
    if grid.grasp_cache:
        mine = dealt(candidate_order(grid.seed, task.obj, task.tilt, grid.cache_candidates), grasps)
        if not mine or task.index >= len(mine):
            summary = no_grasp_summary() if not mine else skipped_summary()
            return {**base, "seed": task.seed, "candidate": None, "summary": summary}, None
        cand = mine[task.index]
        seed = episode_seed(grid.seed, task.obj, task.tilt, cand)
    else:
        cand, seed = 0, task.seed
        if episode.grasp_noise == 0.0:
            episode = replace(episode, grasp_noise=0.02)  # canonical grasp + seeded noise when the cache is off
    rng = np.random.default_rng(seed)
    res = run_episode(scene, state.policy, grasps[cand], int(rng.integers(0, 2**63 - 1)), episode, renderer=renderer)
    return {**base, "seed": seed, "candidate": cand, "summary": res.summary}, res


def run_task(cfg: dict, task: EpisodeTask, traj_dir: str | None = None) -> dict:
    """Run one episode in this process; returns its journal record. ``traj_dir``: also write its trajectory
    (:func:`trajectory_arrays`) to ``traj_dir/<stem>.npz``."""
    record, res = run_episode_task(cfg, task)
    if traj_dir and res is not None:
        save_trajectory(Path(traj_dir) / (key_stem(task.key) + ".npz"), res.arrays())
    return record


def no_grasp_summary(termination: str = "no_grasp") -> dict:
    """The summary of an episode that could not start: no grasp of its cell is stable at every checked tilt
    (``no_grasp``: counts as a failed episode)."""
    return {
        "rot_turns": 0.0,
        "duration": 0.0,
        "termination": termination,
        "success": False,
        "ttft": None,
        "drift": 0.0,
        "off_axis": 0.0,
        "q_mean": 0.0,
        "migration": [0.0] * 4,
        "contact_fraction": [0.0] * 4,
        "landing": None,
        "bad_actions": 0,
        "randomization": None,
    }


def skipped_summary() -> dict:
    """The summary of an episode index past a cell's stable grasps (``skipped``: not run, left out of every
    metric, counted in the report as requested but not run)."""
    return no_grasp_summary("skipped")


def warm_task(cfg: dict, tip: str, obj: str, chunk: int = 0) -> dict:
    """Build (or load) chunk ``chunk`` of one grasp cache in this process; returns its summary
    (:func:`eval.sim.grasp_cache.grasp_chunk`)."""
    return grid_state(cfg).cells.grasp_chunk(tip, obj, chunk)


def trajectory_arrays(arrays: dict) -> dict:
    """An episode's recorded arrays as ``trajectories/*.npz`` holds them (floating point as float32)."""
    return {k: np.asarray(v, np.float32 if v.dtype.kind == "f" else v.dtype) for k, v in arrays.items()}


def save_trajectory(path: Path, arrays: dict) -> None:
    """Write :func:`trajectory_arrays` of ``arrays`` to ``path`` (compressed npz, through a temporary name)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **trajectory_arrays(arrays))
    os.replace(tmp, path)

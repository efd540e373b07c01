"""Evaluation grid: fingertips x objects x tilts x episodes, seeded, in parallel processes, journaled.

Every episode's seed is derived from (base seed, object, tilt, episode index) only: never from worker order,
so one process and many processes give identical numbers per episode, and never from the fingertip, so every
fingertip meets the same randomisation and the same grasp-dealing order in a cell (common random numbers: a
swap changes the tip and nothing else, and a preset and its ``KX:KY`` twin give identical episodes). Each finished episode is
appended to ``OUT/journal.jsonl`` at once; ``resume=True`` skips the keys already there.
Executors: ``"process"`` (multiprocessing, spawn) and ``"ray"`` (:mod:`eval.ray_exec`, ``pip install tipcast[ray]``).
"""
from __future__ import annotations

import numbers
import os
import signal
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

import fingertips as ft
from fingertips.common import sha256_json

from ..errors import EvalError
from .journal import JOURNAL_NAME, Journal, check_journal_path
from ..sim.objects import PRESET_OBJECTS, ObjectSpec
from ..sim.episode import EpisodeSpec
from ..sim.scene import PhysicsSpec


#: Seeds are 32-bit: 0 .. SEED_MAX.
SEED_MAX = 2**32 - 1


def _is_int(v) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


@dataclass(frozen=True)
class GridSpec:
    """A full evaluation: which fingertips, objects, tilts (deg), how many episodes each, and how."""

    fingertips: tuple[ft.FingertipSpec, ...]
    objects: tuple[ObjectSpec, ...] = tuple(PRESET_OBJECTS.values())
    tilts: tuple[float, ...] = (0.0, 45.0, 90.0, 180.0)
    episodes: int = 10
    seed: int = 0
    policy: str = "builtin"
    episode: EpisodeSpec = EpisodeSpec()
    physics: PhysicsSpec = PhysicsSpec()
    grasp_cache: bool = True
    cache_candidates: int = 24
    cache_dir: str | None = None
    cache_seed: int = 0
    #: fingertip entries evaluated on a hand variant folder as written (:class:`eval.variants.HandRef`; the
    #: others on the embedded hand)
    hands: tuple = ()

    def __post_init__(self):
        if not self.fingertips or not self.objects or not self.tilts:
            raise EvalError("the grid needs at least one fingertip, one object and one tilt")
        if not _is_int(self.episodes) or not (1 <= self.episodes <= 100000):
            raise EvalError(f"episodes = {self.episodes}; valid: 1..100000")
        if not _is_int(self.seed) or not (0 <= self.seed <= SEED_MAX):
            raise EvalError(f"seed = {self.seed}; valid: 0..{SEED_MAX} (a 32-bit seed)")
        for t in self.tilts:
            if not (-360.0 <= t <= 360.0):
                raise EvalError(f"tilt = {t} deg; valid: [-360, 360]")
        for group, names in (("fingertip", [s.name for s in self.fingertips]), ("object", [o.name for o in self.objects]),
                             ("tilt", [f"{t:g}" for t in self.tilts])):
            if len(set(names)) != len(names):
                raise EvalError(f"duplicate {group} in the grid: {', '.join(names)}")
        tips = {s.name for s in self.fingertips}
        for h in self.hands:
            if h.tip not in tips:
                raise EvalError(f"hand {h.folder!r} serves fingertip {h.tip!r}, which is not in the grid")
        if len({h.tip for h in self.hands}) != len(self.hands):
            raise EvalError(f"duplicate --hand in the grid: {', '.join(h.tip for h in self.hands)}")

    def hand(self, tip: str):
        """The :class:`eval.variants.HandRef` fingertip ``tip`` is evaluated on (None: the embedded hand)."""
        return next((h for h in self.hands if h.tip == tip), None)

    def config(self) -> dict:
        """JSON-able description (the journal header; its hash guards --resume). ``policy_sha256``: the
        policy file's digest (a re-tuned builtin or another ONNX file is another run)."""
        from ..policies import policy_digest

        return {"fingertips": [s.to_dict() for s in self.fingertips], "objects": [o.to_dict() for o in self.objects],
                "tilts": list(self.tilts), "episodes": self.episodes, "seed": self.seed, "policy": self.policy,
                "policy_sha256": policy_digest(self.policy),
                "episode": self.episode.to_dict(), "physics": self.physics.to_dict(),
                "grasp_cache": self.grasp_cache, "cache_candidates": self.cache_candidates,
                "cache_seed": self.cache_seed, "seeding": SEEDING, **({"hands": [h.to_dict() for h in self.hands]} if self.hands else {})}

    def config_hash(self) -> str:
        return sha256_json(self.config())

    def tasks(self) -> list["EpisodeTask"]:
        """All episodes, in table order (fingertip, object, tilt, index)."""
        return [EpisodeTask(s.name, o.name, float(t), i, episode_seed(self.seed, o.name, t, i))
                for s in self.fingertips for o in self.objects for t in self.tilts for i in range(self.episodes)]


@dataclass(frozen=True)
class EpisodeTask:
    tip: str
    obj: str
    tilt: float
    index: int
    seed: int

    @property
    def key(self) -> str:
        return episode_key(self.tip, self.obj, self.tilt, self.index)


def episode_key(tip: str, obj: str, tilt: float, index: int) -> str:
    """Journal key of one episode, e.g. ``aligned|cylinder|90|3``."""
    return f"{tip}|{obj}|{float(tilt):g}|{index}"


#: How episode seeds are derived (in the journal configuration, so --resume never mixes schemes).
SEEDING = "object|tilt|index (common to every fingertip)"


def episode_seed(base: int, obj: str, tilt: float, index: int) -> int:
    """Seed of one episode from (base seed, object, tilt, index) only: stable across processes and the same for
    every fingertip (common random numbers across the tips of a swap)."""
    cell = zlib.crc32(f"{obj}|{float(tilt):g}".encode())
    return int(np.random.SeedSequence([int(base) & 0xFFFFFFFF, cell, int(index)]).generate_state(1)[0])


def grasp_order(base: int, obj: str, tilt: float, n_grasps: int) -> np.ndarray:
    """The order in which a cell deals its ``n_grasps`` stable grasps to episodes 0, 1, ... (a permutation
    seeded by the cell only, the same for every fingertip and worker)."""
    return np.random.default_rng(episode_seed(base, obj, tilt, 2**31)).permutation(n_grasps)


# ---------------------------------------------------------------- worker side (one process)
_WORKER: dict = {}
#: States of other grid configurations this process served recently (a sweep runs one grid per point through
#: one pool), by config hash, most recent last; at most :data:`KEEP_STATES`.
_STATES: dict = {}
KEEP_STATES = 8


def _worker_state(cfg: dict) -> dict:
    """Per-process caches (policy, scenes, grasp sets) for one grid configuration (the current one in
    ``_WORKER``; a few earlier ones kept aside)."""
    h = cfg["hash"]
    if _WORKER.get("hash") != h:
        if "hash" in _WORKER:
            _STATES.pop(_WORKER["hash"], None)
            _STATES[_WORKER["hash"]] = dict(_WORKER)
            while len(_STATES) > KEEP_STATES:
                _STATES.pop(next(iter(_STATES)))
        _WORKER.clear()
        if h in _STATES:
            _WORKER.update(_STATES.pop(h))
            return _WORKER
        _WORKER["hash"] = h
        _WORKER["grid"] = grid_from_config(cfg["config"], cfg.get("cache_dir"))
        from ..policies import load_policy
        _WORKER["policy"] = load_policy(_WORKER["grid"].policy, direction=_WORKER["grid"].episode.direction)
        _WORKER["scenes"] = {}
        _WORKER["grasps"] = {}
    return _WORKER


def grid_from_config(cfg: dict, cache_dir: str | None = None) -> GridSpec:
    """Inverse of :meth:`GridSpec.config`."""
    from ..sim.variants import HandRef

    ep = EpisodeSpec.from_dict(cfg["episode"])
    ph = {k: (tuple(v) if isinstance(v, list) else v) for k, v in cfg["physics"].items() if k != "mujoco"}
    return GridSpec(
        fingertips=tuple(ft.FingertipSpec.from_dict(d) for d in cfg["fingertips"]),
        objects=tuple(ObjectSpec(**{**o, "size": tuple(o["size"])}) for o in cfg["objects"]),
        tilts=tuple(cfg["tilts"]), episodes=cfg["episodes"], seed=cfg["seed"], policy=cfg["policy"],
        episode=ep, physics=PhysicsSpec(**ph), grasp_cache=cfg["grasp_cache"],
        cache_candidates=cfg["cache_candidates"], cache_dir=cache_dir, cache_seed=cfg.get("cache_seed", 0),
        hands=tuple(HandRef.from_dict(h) for h in cfg.get("hands", [])))


def _scene(state: dict, tip: str, obj: str, tilt: float):
    key = (tip, obj, tilt)
    if key not in state["scenes"]:
        from ..sim.scene import Scene
        grid: GridSpec = state["grid"]
        tspec = next(s for s in grid.fingertips if s.name == tip)
        ospec = next(o for o in grid.objects if o.name == obj)
        state["scenes"][key] = Scene.create(tspec, ospec, tilt, grid.physics, hand=grid.hand(tip))
    return state["scenes"][key]


def _grasps(state: dict, tip: str, obj: str, scene):
    """(grasps, source) for a cell: the cache's grasps stable at every checked tilt (possibly none), or the
    canonical grasp when the grid runs without a cache."""
    from ..sim.canonical import canonical_grasp
    from ..sim.grasp_cache import grasp_set
    grid: GridSpec = state["grid"]
    if not grid.grasp_cache:
        return [canonical_grasp(scene, grid.episode.task_axis_h)], "canonical"
    key = (tip, obj)
    if key not in state["grasps"]:
        tspec = next(s for s in grid.fingertips if s.name == tip)
        ospec = next(o for o in grid.objects if o.name == obj)
        state["grasps"][key] = grasp_set(tspec, ospec, grid.tilts, grid.physics, grid.episode.task_axis_h,
                                         n_candidates=grid.cache_candidates, seed=grid.cache_seed,
                                         cache_dir=grid.cache_dir, hand=grid.hand(tip))
    return state["grasps"][key].stable_grasps(), "cache"


def run_task(cfg: dict, task: EpisodeTask, traj_dir: str | None = None, renderer=None) -> dict:
    """Run one episode in this process; returns its journal record (``renderer``: see run_episode). A cell
    whose grasp cache holds no grasp stable at every checked tilt gets a record with termination
    ``no_grasp`` (nothing simulated; it counts as a failed episode)."""
    from ..sim.runner import run_episode

    state = _worker_state(cfg)
    grid: GridSpec = state["grid"]
    scene = _scene(state, task.tip, task.obj, task.tilt)
    grasps, source = _grasps(state, task.tip, task.obj, scene)
    base = {"key": task.key, "tip": task.tip, "object": task.obj, "tilt": task.tilt, "index": task.index,
            "seed": task.seed, "grasp_source": source, "n_grasps": len(grasps), "policy": state["policy"].spec.name}
    if not grasps:
        return {**base, "grasp_index": None, "summary": no_grasp_summary()}
    # grasps are dealt without replacement within a cell (a permutation seeded by the cell, not the worker)
    gi = int(grasp_order(grid.seed, task.obj, task.tilt, len(grasps))[task.index % len(grasps)])
    rng = np.random.default_rng(task.seed)
    episode = grid.episode
    if not grid.grasp_cache and episode.grasp_noise == 0.0:
        episode = replace(episode, grasp_noise=0.02)  # canonical grasp + seeded noise when the cache is off
    res = run_episode(scene, state["policy"], grasps[gi], int(rng.integers(0, 2**63 - 1)), episode,
                      renderer=renderer)
    if renderer is not None:
        state["frames"] = res.frames
    if traj_dir:
        _save_traj(Path(traj_dir) / (task.key.replace("|", "__") + ".npz"), res.arrays())
    return {**base, "grasp_index": gi, "summary": res.summary}


def no_grasp_summary() -> dict:
    """The summary of an episode that could not start: no grasp of its cell is stable at every checked tilt."""
    return {"rot_turns": 0.0, "duration": 0.0, "termination": "no_grasp", "success": False, "ttft": None,
            "drift": 0.0, "off_axis": 0.0, "q_mean": 0.0, "migration": [0.0] * 4, "contact_fraction": [0.0] * 4,
            "landing": None, "bad_actions": 0, "randomization": None}


def warm_task(cfg: dict, tip: str, obj: str) -> str:
    """Build (or load) one grasp cache in this process; returns a one-line summary."""
    state = _worker_state(cfg)
    grid: GridSpec = state["grid"]
    if not grid.grasp_cache:
        return f"{tip}/{obj}: grasp cache off"
    scene = _scene(state, tip, obj, float(grid.tilts[0]))
    _grasps(state, tip, obj, scene)
    return state["grasps"][(tip, obj)].summary_line()


def _save_traj(path: Path, arrays: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **{k: np.asarray(v, np.float32 if v.dtype.kind == "f" else v.dtype)
                                for k, v in arrays.items()})
    os.replace(tmp, path)


def _pool_run(args):
    """One job in a worker: ``("warm", cfg, (tip, obj), None)`` builds a grasp cache, ``("episode", cfg, task,
    traj_dir)`` runs an episode, ``("call", None, (module, function, args), None)`` calls a module-level
    function (a sweep's per-point stages); returns (kind, result)."""
    kind, cfg, payload, traj_dir = args
    if kind == "warm":
        return kind, warm_task(cfg, *payload)
    if kind == "call":
        import importlib

        module, name, call_args = payload
        return kind, getattr(importlib.import_module(module), name)(*call_args)
    return kind, run_task(cfg, payload, traj_dir)


# ---------------------------------------------------------------- driver
@dataclass
class GridRun:
    """Outcome of :func:`run_grid`."""

    out_dir: Path
    n_total: int
    n_run: int
    n_skipped: int
    cache_lines: list[str] = field(default_factory=list)


def run_grid(grid: GridSpec, out_dir, resume: bool = False, workers: int = 1, executor: str = "process",
             on_episode: Callable[[dict], None] | None = None, on_cache: Callable[[str], None] | None = None,
             save_trajectories: bool = False, limit: int | None = None,
             on_start: Callable[[int, int], None] | None = None, pool: "Workers | None" = None,
             on_phase: Callable[[str, float], None] | None = None) -> GridRun:
    """Run every pending episode of ``grid`` and journal it in ``out_dir``.

    ``workers``: processes (1 = in this process). ``on_episode(record)`` after each journaled episode
    (progress bars); ``on_cache(line)`` after each grasp-cache build; ``on_start(n_caches, n_episodes)`` once the
    pending work is known. ``limit``: run at most this many pending episodes (then stop; resume later).
    ``pool``: an open :class:`Workers` to run on (else one is opened for this call); ``on_phase(name, seconds)``:
    wall time of the grasp-cache and episode phases.
    Every input and path is checked (:func:`check_run`) before the journal is touched."""
    return run_grids([(grid, out_dir)], resume=resume, workers=workers, executor=executor, on_episode=on_episode,
                     on_cache=on_cache, save_trajectories=save_trajectories, limit=limit, on_start=on_start,
                     pool=pool, on_phase=on_phase)[0]


def run_grids(runs, resume: bool = False, workers: int = 1, executor: str = "process",
              on_episode: Callable[[dict], None] | None = None, on_cache: Callable[[str], None] | None = None,
              save_trajectories: bool = False, limit: int | None = None,
              on_start: Callable[[int, int], None] | None = None, upto: int | None = None,
              pool: "Workers | None" = None, on_phase: Callable[[str, float], None] | None = None) -> list[GridRun]:
    """:func:`run_grid` for several grids at once, each ``(grid, out_dir)`` with its own journal, through one
    executor (a sweep runs one grid per fingertip). Fingertip names must differ between the grids (each
    finished episode goes to the journal of its fingertip). ``upto``: run only the episodes with index
    < ``upto`` of every cell (successive halving: the next call runs more). ``limit`` counts over all grids.
    Grasp caches are built first (all grids), then the episodes; ``on_phase(name, seconds)`` gets the wall time
    of each phase ("caches", "episodes")."""
    runs = [(g, check_run(g, o, workers, executor, save_trajectories)) for g, o in runs]
    owner: dict[str, int] = {}
    for k, (g, _o) in enumerate(runs):
        for s in g.fingertips:
            if owner.setdefault(s.name, k) != k:
                raise EvalError(f"fingertip {s.name!r} is in two of the grids run together; valid: distinct names")
    from ..policies import load_policy
    for g, _o in runs:
        load_policy(g.policy, direction=g.episode.direction)  # refuse a mismatched policy before any episode
    from .journal import resumable
    for g, out_dir in runs:  # every journal checked before any is touched
        resumable(out_dir, g.config_hash(), resume)
    results, journals, jobs_warm, jobs_eps = [], [], [], []
    import contextlib
    with contextlib.ExitStack() as stack:
        for g, out_dir in runs:
            cfg = {"config": g.config(), "hash": g.config_hash(), "cache_dir": g.cache_dir}
            tasks = g.tasks()
            journal = stack.enter_context(Journal(out_dir, cfg["config"], cfg["hash"], resume))
            journals.append(journal)
            pending = [t for t in tasks if t.key not in journal.done and (upto is None or t.index < upto)]
            run = GridRun(out_dir, len(tasks), 0, len(tasks) - len([t for t in tasks if t.key not in journal.done]))
            results.append(run)
            if limit is not None:
                pending = pending[:max(0, limit - len(jobs_eps))]
            traj_dir = str(out_dir / "trajectories") if save_trajectories else None
            cells = []
            for t in pending:
                if (t.tip, t.obj) not in cells:
                    cells.append((t.tip, t.obj))
            if g.grasp_cache:
                jobs_warm += [("warm", cfg, c, None) for c in cells]
            jobs_eps += [("episode", cfg, t, traj_dir) for t in pending]
        warm_batches = _twins_last(runs, jobs_warm)
        if on_start:
            on_start(len(jobs_warm), len(jobs_eps))

        def handle(kind, value):
            if kind == "warm":
                k = owner[value.split("/", 1)[0]] if value.split("/", 1)[0] in owner else 0
                results[k].cache_lines.append(value)
                if on_cache:
                    on_cache(value)
            else:
                k = owner[value["tip"]]
                journals[k].append(value)
                results[k].n_run += 1
                if on_episode:
                    on_episode(value)

        import time

        with contextlib.ExitStack() as own:
            runner = pool if pool is not None else own.enter_context(Workers(executor, workers))
            for phase, batches in (("caches", warm_batches), ("episodes", [jobs_eps])):
                t0 = time.perf_counter()
                for jobs in batches:
                    if jobs:
                        runner.run(jobs, handle)
                if on_phase:
                    on_phase(phase, time.perf_counter() - t0)
    return results


def _twins_last(runs, jobs_warm: list) -> list[list]:
    """Grasp-cache jobs in two batches: the first cell of each fingertip geometry and object, then the cells
    that share one with an earlier job (a preset and its ``KX:KY`` twin: one cache entry), so that a twin
    loads the cache its first built instead of building it again in a parallel worker. Ordering only."""
    import json

    from ..sim.hands import geometry_spec

    specs = {s.name: s for g, _o in runs for s in g.fingertips}
    hands = {h.tip: h.folder for g, _o in runs for h in g.hands}
    seen, first, twins = set(), [], []
    for job in jobs_warm:
        tip, obj = job[2]
        ident = (json.dumps(geometry_spec(specs[tip]).to_dict(), sort_keys=True), obj, hands.get(tip),
                 job[1]["cache_dir"], sha256_json({k: v for k, v in job[1]["config"].items()
                                                  if k not in ("fingertips", "hands")}))
        (twins if ident in seen else first).append(job)
        seen.add(ident)
    return [first, twins]


def check_run(grid: GridSpec, out_dir, workers: int = 1, executor: str = "process",
              save_trajectories: bool = False) -> Path:
    """Check everything :func:`run_grid` needs before it writes anything (raises EvalError / PathError):
    the executor (Ray importable for ``"ray"``), the worker count, ``out_dir`` (a folder or creatable, its
    journal a regular file if present, ``trajectories/`` a folder if present) and the grasp-cache folder.
    Returns ``out_dir`` as a Path."""
    from fingertips.common import check_out_dir

    if executor not in ("process", "ray"):
        raise EvalError(f"executor = {executor!r}; valid: process, ray")
    if not _is_int(workers) or not (1 <= workers <= 256):
        raise EvalError(f"workers = {workers}; valid: 1..256")
    out_dir = check_out_dir(out_dir, "--out")
    check_journal_path(out_dir / JOURNAL_NAME)
    traj = out_dir / "trajectories"
    if save_trajectories and os.path.lexists(traj) and (os.path.islink(traj) or not os.path.isdir(traj)):
        raise EvalError(f"--out: {traj} is not a folder; valid: a folder for the trajectories (move it away)")
    if grid.grasp_cache:
        from ..sim.grasp_cache import default_cache_dir
        check_out_dir(grid.cache_dir if grid.cache_dir else default_cache_dir(),
                      "--cache-dir" if grid.cache_dir else "grasp cache folder ($TIPCAST_CACHE/grasps)")
    if executor == "ray":
        from ..exec.ray_exec import require_ray
        require_ray()
    return out_dir


class Workers:
    """Where grid jobs run, kept open across :func:`run_grids` calls (a sweep makes many): this process
    (``workers`` = 1), a pool of ``workers`` spawned processes (started on first use), or Ray (``executor`` =
    "ray": a local runtime with ``workers`` CPUs, or the cluster at ``address`` / ``RAY_ADDRESS``). Jobs run
    in two batches, grasp caches first, then episodes; ``handle(kind, value)`` gets each result in
    completion order. Use as a context manager (closing stops the processes)."""

    def __init__(self, executor: str = "process", workers: int = 1, address: str | None = None):
        if executor not in ("process", "ray"):
            raise EvalError(f"executor = {executor!r}; valid: process, ray")
        self.executor, self.workers, self.address = executor, workers, address
        self._pool = None
        self._ray = None

    def run(self, jobs: list, handle) -> None:
        if self.executor == "ray":
            from ..exec.ray_exec import RaySession
            if self._ray is None:
                self._ray = RaySession(self.workers, _pool_run, self.address).open()
            self._ray.run(jobs, handle)
        elif self.workers == 1 or (len(jobs) <= 1 and self._pool is None):
            for job in jobs:
                handle(*_pool_run(job))
        else:
            pool = self._open_pool()
            for batch in ([j for j in jobs if j[0] == "warm"], [j for j in jobs if j[0] != "warm"]):
                if batch:
                    for kind, value in pool.imap_unordered(_pool_run, batch, chunksize=1):
                        handle(kind, value)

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

    def __enter__(self) -> "Workers":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _init_worker() -> None:
    """Worker set-up: one BLAS thread; SIGINT ignored (Ctrl-C reaches the whole process group: the driver
    stops the pool and prints one line instead of a traceback per worker)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    signal.signal(signal.SIGINT, signal.SIG_IGN)


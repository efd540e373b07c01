"""CMA-ES search for one rotation direction of the built-in gait, through the evaluation's own episode loop.

Every candidate is scored with :func:`eval.sim.runner.run_episode` (one episode loop, one set of termination
thresholds) on the stock fingertip, starting from grasp caches built with a seed different from the
evaluation's (:data:`CACHE_SEED`), so the tuned gait never sees the evaluation's start states. Candidates are
scored in worker processes; the result does not depend on their number (every episode starts from
``mj_resetData`` and a seed of its own).

Fitness of a candidate (per direction d = +1 / -1): mean over its episodes of
``d * turns_clipped + 0.5 * held_fraction - 1.0 * dropped + LANDING_WEIGHT * patch_fraction``: the 0.5 s mean
rotation rate is clipped to ``OMEGA_CLIP`` (against flick-spinning), ``dropped`` is any termination but the
cap, and ``patch_fraction`` is the stock tip's contact landing on its patch-equivalent cap
(:mod:`fingertips.patch`): the directions in which a cast fingertip touches its designed surface. It makes the
gait touch the object with the pads, where a cast fingertip carries its designed curvature; it is measured on
the stock tip only (no cast fingertip takes part in tuning). CMA-ES snapshots are
re-scored on full 35 s episodes with held-out seeds and the best snapshot is kept (later generations are not
always better).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...exec import Executor
from ...sim.episode import EpisodeSpec, Randomization
from ..pad_gait import PadGait, PadGaitPolicy
from .coding import N_CODE, decode

CONTROL_HZ = 20.0
OMEGA_CLIP = 0.8  # rad/s, cap of the rewarded rotation rate (mean over CLIP_WINDOW control steps)
CLIP_WINDOW = 10  # control steps (0.5 s): jiggling cancels inside a window
LANDING_WEIGHT = 0.5  # fitness per unit of patch fraction (contact on the pads)
#: Grasp-cache seed of the tuning start states (the evaluation grid uses seed 0).
CACHE_SEED = 1
#: Palm tilts (deg) the tuning grasp caches are checked at (the paper's grid).
TILTS_DEG = (0.0, 45.0, 90.0, 180.0)
TRAIN_CELLS = (
    ("cylinder", 0.0),
    ("cylinder", 90.0),
    ("cylinder", 180.0),
    ("ball", 0.0),
    ("ball", 180.0),
    ("cuboid", 0.0),
)
SELECT_CELLS = (
    ("cylinder", 0.0),
    ("cylinder", 0.0),
    ("cylinder", 45.0),
    ("cylinder", 90.0),
    ("cylinder", 180.0),
    ("ball", 0.0),
    ("ball", 90.0),
    ("ball", 180.0),
    ("cuboid", 0.0),
)


@dataclass(frozen=True)
class TuneConfig:
    """Tuning budget and protocol: ``evals`` = CMA-ES candidate evaluations per direction (each = one episode per
    TRAIN_CELLS entry of ``horizon_s`` s); snapshots every ``snapshot_every`` generations are re-scored on
    SELECT_CELLS episodes of ``select_horizon_s`` s with held-out seeds; ``workers`` processes score candidates."""

    seed: int = 0
    evals: int = 120
    popsize: int = 12
    sigma0: float = 0.6
    horizon_s: float = 10.0
    select_horizon_s: float = 35.0
    snapshot_every: int = 4
    directions: tuple[int, ...] = (1, -1)
    workers: int = 2
    train_cells: tuple[tuple[str, float], ...] = TRAIN_CELLS
    select_cells: tuple[tuple[str, float], ...] = SELECT_CELLS
    cache_candidates: int = 24

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "workers"}
        d["directions"] = list(self.directions)
        d["train_cells"] = [list(c) for c in self.train_cells]
        d["select_cells"] = [list(c) for c in self.select_cells]
        return d


def randomization(obj) -> Randomization:
    """Mild seeded randomisation of the tuning episodes: object mass x U(0.8, 1.2), friction x U(0.85, 1.15)."""
    return Randomization(
        mass=(0.8 * obj.mass, 1.2 * obj.mass),
        friction=(0.85 * obj.friction, 1.15 * obj.friction),
        com_offset=None,
        kp=None,
        kd=None,
    )


def clipped_turns(cum_turns: np.ndarray, dt: float) -> float:
    """Cumulative turns with the mean rate over each CLIP_WINDOW-step window clipped to OMEGA_CLIP."""
    cum = np.asarray(cum_turns, dtype=float)
    edges = np.append(np.arange(0, len(cum) - 1, CLIP_WINDOW), len(cum) - 1)
    steps = np.diff(cum[edges])
    cap = OMEGA_CLIP * dt * np.diff(edges) / (2.0 * math.pi)
    return float(np.sum(np.clip(steps, -cap, cap)))


def episode_fitness(result, horizon_s: float) -> float:
    """``turns_clipped + 0.5 * held_fraction - dropped + LANDING_WEIGHT * patch_fraction`` of one EpisodeResult.
    The runner measures rotation about the signed task axis (direction * a), so turns are already positive in
    the commanded direction."""
    s = result.summary
    dt = 1.0 / CONTROL_HZ
    landing = (s.get("landing") or {}).get("patch_fraction") or 0.0
    return (
        clipped_turns(result.cum_turns, dt)
        + 0.5 * s["duration"] / horizon_s
        - 1.0 * (s["termination"] != "timeout")
        + LANDING_WEIGHT * landing
    )


# ---------------------------------------------------------------- worker side
def _stock_cells(setup: tuple):
    """This process's :class:`eval.sim.cells.Cells` of the stock fingertip for ``setup`` = (task axis in F_h,
    grasp-cache folder, candidates): scenes at any tilt, grasp sets seeded :data:`CACHE_SEED` and checked at
    :data:`TILTS_DEG`, each built once per process."""
    from ...exec import process_state
    from ...sim.cells import Cells
    from ...sim.objects import PRESET_OBJECTS
    from ...sim.scene import PhysicsSpec

    axis, cache_dir, n_candidates = setup
    return process_state(
        ("tune", *setup),
        lambda: Cells(
            {"stock": "stock"}, PRESET_OBJECTS, PhysicsSpec(), TILTS_DEG, axis, n_candidates, CACHE_SEED, cache_dir
        ),
    )


def score(job) -> tuple[float, list[float]]:
    """(fitness, per-episode turns) of one candidate: job = (z, direction, cells [(obj, tilt, seed)], horizon,
    setup (task axis, grasp-cache folder, candidates))."""
    from ...sim.runner import run_episode

    z, direction, cells, horizon_s, setup = job
    axis = setup[0]
    stock = _stock_cells(setup)
    policy = PadGaitPolicy({direction: decode(z)}, axis, control_hz=CONTROL_HZ, direction=direction)
    fits, turns = [], []
    for obj, tilt, seed in cells:
        scene, grasps = stock.scene("stock", obj, float(tilt)), stock.grasp_set("stock", obj).stable_grasps()
        if not grasps:
            fits.append(-1.0)
            turns.append(0.0)
            continue
        rng = np.random.default_rng(seed)
        grasp = grasps[int(rng.integers(0, len(grasps)))]
        spec = EpisodeSpec(
            cap_s=horizon_s, task_axis_h=axis, direction=direction, randomization=randomization(scene.obj)
        )
        res = run_episode(scene, policy, grasp, int(rng.integers(0, 2**31 - 1)), spec)
        fits.append(episode_fitness(res, horizon_s))
        turns.append(float(res.summary["rot_turns"]))
    return float(np.mean(fits)), turns


def _cells(rng: np.random.Generator, cells) -> list[tuple[str, float, int]]:
    seeds = rng.integers(0, 2**31 - 1, len(cells))
    return [(o, t, int(s)) for (o, t), s in zip(cells, seeds)]


class Snapshots:
    """CMA-ES snapshots for the final selection: the start (zeros), then the mean and the best-so-far candidate
    every ``every`` generations and at the end; tags say which generation they are from."""

    def __init__(self, n: int, every: int):
        self.items: list[tuple[str, np.ndarray]] = [("start", np.zeros(n))]
        self.best = (-np.inf, np.zeros(n), 0)
        self.every = every

    def update(self, gen: int, xs, fs, mean) -> int:
        """Record generation ``gen`` (candidates ``xs``, fitnesses ``fs``, CMA mean); returns its best index."""
        i = int(np.argmax(fs))
        if fs[i] > self.best[0]:
            self.best = (fs[i], np.array(xs[i]), gen)
        if gen % self.every == 0:
            self._take(gen, mean)
        return i

    def _take(self, gen: int, mean) -> None:
        self.items.append((f"mean@{gen}", np.array(mean)))
        self.items.append((f"best@{self.best[2]}", self.best[1].copy()))

    def final(self, gen: int, mean) -> dict[str, np.ndarray]:
        """All snapshots after the last generation ``gen``, first occurrence of each tag kept."""
        self._take(gen, mean)
        uniq: dict[str, np.ndarray] = {}
        for tag, x in self.items:
            uniq.setdefault(tag, x)
        return uniq


def tune_direction(
    cfg: TuneConfig,
    direction: int,
    task_axis_h: tuple,
    cache_dir: str | None = None,
    log: Callable[[str], None] = print,
    tick: Callable[[], None] = lambda: None,
    pool: Executor | None = None,
) -> tuple[PadGait, dict]:
    """CMA-ES for one direction; returns the selected pad gait and its provenance record. Candidates are
    scored on ``pool`` (an open :class:`eval.exec.Executor`; else ``cfg.workers`` processes for this call)."""
    import cma

    es = cma.CMAEvolutionStrategy(
        np.zeros(N_CODE),
        cfg.sigma0,
        {"seed": 1 + cfg.seed * 2 + (direction < 0), "popsize": cfg.popsize, "verbose": -9, "maxfevals": cfg.evals},
    )
    rng = np.random.default_rng([cfg.seed, 1 if direction > 0 else 2])
    snaps = Snapshots(N_CODE, cfg.snapshot_every)
    gen, t0 = 0, time.time()
    setup = (tuple(task_axis_h), cache_dir, cfg.cache_candidates)
    with contextlib.ExitStack() as own:
        pool = pool if pool is not None else own.enter_context(Executor("process", max(1, cfg.workers)))
        while gen * cfg.popsize < cfg.evals:
            cells = _cells(rng, cfg.train_cells)
            xs = es.ask()
            scored = pool.map(
                score, [(x, direction, cells, cfg.horizon_s, setup) for x in xs], on_result=lambda _r: tick()
            )
            fs = [f for f, _ in scored]
            es.tell(xs, [-f for f in fs])
            gen += 1
            i = snaps.update(gen, xs, fs, es.mean)
            log(
                f"dir {direction:+d} gen {gen:3d}: best {fs[i]:+.3f} mean {np.mean(fs):+.3f} "
                f"f {decode(es.mean).frequency_hz:.2f} Hz  [{time.time() - t0:.0f} s]"
            )
        uniq = snaps.final(gen, es.mean)
        # selection on full-length episodes with held-out seeds (the same for every snapshot)
        sel = _cells(np.random.default_rng([cfg.seed, 3 if direction > 0 else 4]), cfg.select_cells)
        scored = pool.map(score, [(x, direction, sel, cfg.select_horizon_s, setup) for x in uniq.values()])
    for (tag, _), (f, turns) in zip(uniq.items(), scored):
        log(f"dir {direction:+d} select {tag:9s}: {f:+.3f}  turns {' '.join(f'{t:+.2f}' for t in turns)}")
    k = int(np.argmax([f for f, _ in scored]))
    tag, x = list(uniq.items())[k]
    record = {
        "direction": direction,
        "generations": gen,
        "evaluations": gen * cfg.popsize,
        "episodes_per_eval": len(cfg.train_cells),
        "selected": tag,
        "selection_fitness": round(scored[k][0], 6),
        "selection_turns": [round(t, 4) for t in scored[k][1]],
        "code": [round(float(v), 9) for v in x],
    }
    return decode(x), record


__all__ = [
    "CACHE_SEED",
    "SELECT_CELLS",
    "TRAIN_CELLS",
    "TuneConfig",
    "clipped_turns",
    "episode_fitness",
    "score",
    "tune_direction",
]

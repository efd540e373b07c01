"""Tune tipcast's built-in gait policy with CMA-ES (stock fingertip only), then freeze it to a JSON file.

``tipcast policy tune --seed 0`` runs :func:`tune` and reproduces the shipped ``eval/policies/builtin_gait.json``:
the CMA-ES seed, the per-generation episode seeds and the evaluation budget (counted in episodes, not wall time)
are all fixed, and MuJoCo is deterministic, so the same seed gives the same file on the same build.

The tuning loop runs in one process on the evaluation scene itself (``eval.scene.Scene.create("stock", ...)``:
the embedded stock-fingertip Allegro ``hand_models.variant_spec(stock)`` with the names.md physics), starting
each episode, as the eval grid does, from the grid's grasp cache (held 0.3 s). Its own episode loop is a lean
copy of the runner's (no per-step recording): rotation is integrated about the task axis (palm normal) one
control step at a time, and only while the object is held.

Fitness of a candidate (per direction d = +1 / -1): mean over its episodes of
``d * turns_clipped + 0.5 * held_fraction - 1.0 * dropped`` where the 0.5 s mean rotation rate is clipped to
``OMEGA_CLIP`` (against flick-spinning) and rotation stops counting at a drop / instability (against spinning
after a drop). CMA-ES snapshots are re-scored on full 35 s episodes with held-out seeds and the best snapshot is
kept (later generations are not always better).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import mujoco
import numpy as np

from eval import EvalError
from eval.policies import builtin
from eval.objects import PRESET_OBJECTS
from eval.policies.builtin import Q0, Gait, GaitPolicy
from eval.scene import Scene, canonical_object_pose

CONTROL_HZ = 20.0
OMEGA_CLIP = 0.8  # rad/s, cap of the rewarded rotation rate (mean over CLIP_WINDOW control steps)
CLIP_WINDOW = 10  # control steps (0.5 s): jiggling cancels inside a window
DROP_DIST = 0.04  # m, object centre displacement from its start (hand frame) that counts as a drop
SETTLE_S = 0.3  # s of holding the initial grasp before the policy clock starts (as the eval runner)
MAX_DEPTH = 0.006  # m, deeper hand-object penetration = unstable
TILTS_DEG = (0.0, 45.0, 90.0, 180.0)


@dataclass(frozen=True)
class Episode:
    """One episode's outcome. turns: signed rotation about the task axis while held (turns, right-handed about
    the palm normal); turns_clipped: same with the rate clipped to OMEGA_CLIP; held_s: time held (s)."""

    turns: float
    turns_clipped: float
    held_s: float
    horizon_s: float
    dropped: bool
    unstable: bool


def grasp_states(scene: Scene, tilts: Sequence[float] = TILTS_DEG) -> list:
    """The eval grid's cached grasps for the stock tip and ``scene``'s object that are stable at ``scene``'s
    tilt (``eval.grasp_cache.grasp_set`` with the grid defaults; built once, then read from the disk cache)."""
    from eval.grasp_cache import canonical_grasp, grasp_set

    gs = grasp_set(scene.tip_name or "stock", scene.obj, tilts, scene.physics).for_tilt(scene.tilt_deg)
    return gs if gs else [canonical_grasp(scene)]


def randomise(scene: Scene, rng: np.random.Generator) -> None:
    """Mild seeded randomisation on the scene's model: object mass x U(0.8, 1.2), friction x U(0.85, 1.15)."""
    scene.reset_model()
    scene.set_object_params(mass=scene.nominal["mass"] * rng.uniform(0.8, 1.2),
                            friction=float(scene.nominal["friction"][0]) * rng.uniform(0.85, 1.15))


def run_episode(scene: Scene, data: mujoco.MjData, grasps: Sequence, policy: GaitPolicy, seed: int,
                horizon_s: float) -> Episode:
    """Run ``policy`` for ``horizon_s`` s of control from a seeded start (one of ``grasps``, the eval runner's
    grasp-cache states, held SETTLE_S s first, as the runner does); stop at a drop / instability."""
    m, d = scene.model, data
    rng = np.random.default_rng(seed)
    g = grasps[int(rng.integers(0, len(grasps)))]
    randomise(scene, rng)
    c0 = np.clip(np.asarray(g.ctrl if g.ctrl is not None else g.q, float), scene.q_low, scene.q_high)
    scene.set_state(d, np.asarray(g.q, float), np.asarray(g.obj_pos), np.asarray(g.obj_quat))
    d.ctrl[scene.act_ids] = c0
    mujoco.mj_step(m, d, int(round(SETTLE_S / m.opt.timestep)))
    sub = scene.physics.substeps
    policy.reset(seed, c0)
    a, act = scene.obj_qadr, scene.act_ids
    axis = scene.R_wh[:, 0]
    start_h = scene.R_wh.T @ d.qpos[a:a + 3]
    prev_q = d.qpos[a + 3:a + 7].copy()
    n_ctrl = int(round(horizon_s * CONTROL_HZ))
    dt = 1.0 / CONTROL_HZ
    turns = clipped = window = 0.0
    held, dropped, unstable = n_ctrl, False, False
    dq, rv, neg = np.zeros(4), np.zeros(3), np.zeros(4)
    warn0 = scene.warnings(d)
    obs = np.zeros(17)
    for k in range(n_ctrl):
        obs[:16], obs[16] = d.qpos[scene.qadr], k  # the policy's proprioception: joint positions, step
        d.ctrl[act] = policy.act(obs)
        mujoco.mj_step(m, d, sub)
        qo = d.qpos[a + 3:a + 7]
        mujoco.mju_negQuat(neg, prev_q)
        mujoco.mju_mulQuat(dq, qo, neg)  # world-frame rotation from the previous control step
        mujoco.mju_quat2Vel(rv, dq, 1.0)
        step = float(rv @ axis)
        prev_q = qo.copy()
        bad = (scene.warnings(d) != warn0 or not np.all(np.isfinite(d.qpos)) or abs(step) > 1.5
               or (d.ncon > 0 and float(d.contact.dist[:d.ncon].min()) < -MAX_DEPTH))
        if bad or np.linalg.norm(scene.R_wh.T @ d.qpos[a:a + 3] - start_h) > DROP_DIST:
            unstable, dropped, held = bool(bad), True, k
            break
        turns += step
        window += step
        if (k + 1) % CLIP_WINDOW == 0:
            clipped += float(np.clip(window, -OMEGA_CLIP * dt * CLIP_WINDOW, OMEGA_CLIP * dt * CLIP_WINDOW))
            window = 0.0
    clipped += float(np.clip(window, -OMEGA_CLIP * dt * CLIP_WINDOW, OMEGA_CLIP * dt * CLIP_WINDOW))
    two_pi = 2.0 * math.pi
    return Episode(turns / two_pi, clipped / two_pi, held * dt, horizon_s, dropped, unstable)


# ---------------------------------------------------------------- parameter coding
# The gait is searched in fingertip (Cartesian) space and mapped to joint space through the tip Jacobians at q0:
# each tip traces an ellipse in its tangent/radial plane around the object axis (pressing in while it moves in the
# rotation direction, releasing on the way back), plus a palm-normal component and a static offset. Linearised,
# every joint then follows offset + A sin(2 pi f t + finger phase + joint phase): exactly the policy's Gait form.
N_CART = 25
BASE_PHASE = (0.0, math.pi, 1.5 * math.pi, 0.5 * math.pi)  # ff, mf, rf, th: gaiting order ff -> th -> mf -> rf
FINGERS = ("ff", "mf", "rf", "th")


@dataclass(frozen=True)
class TipBasis:
    """Per finger at q0, in F_h: pinv of the tip-site Jacobian (4x3, rad/m), radial and tangential unit vectors
    (3,) about the canonical object axis (tangential = +x cross radial, the +1 rotation direction)."""

    pinv: Tuple[np.ndarray, ...]
    radial: Tuple[np.ndarray, ...]
    tangential: Tuple[np.ndarray, ...]
    jac: Tuple[np.ndarray, ...] = ()  # per finger: the tip-site Jacobian (3x4, m/rad) in F_h


def tip_basis(scene: Scene) -> TipBasis:
    """The fingertip frames and Jacobians of ``scene``'s hand at q0 (object ignored)."""
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[scene.qadr] = Q0
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    R = scene.R_wh
    centre = canonical_object_pose(scene)[0]
    pinv, radial, tang, jacs = [], [], [], []
    for k, f in enumerate(FINGERS):
        sid = m.site(f"{f}_tip_site").id
        p = R.T @ d.site_xpos[sid]
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac, None, sid)
        J = R.T @ jac[:, scene.dofadr[4 * k:4 * k + 4]]
        r = np.array([0.0, p[1] - centre[1], p[2] - centre[2]])
        r /= np.linalg.norm(r)
        pinv.append(J.T @ np.linalg.inv(J @ J.T + 1e-6 * np.eye(3)))
        radial.append(r)
        tang.append(np.cross([1.0, 0.0, 0.0], r))
        jacs.append(J)
    return TipBasis(tuple(pinv), tuple(radial), tuple(tang), tuple(jacs))


@dataclass(frozen=True)
class CartesianGait:
    """Fingertip-space gait (SI): frequency (Hz); per finger (ff, mf, rf, th): phase (rad), tangential amplitude
    a_t, radial squeeze amplitude a_r, palm-normal amplitude a_n, static inward offset d_r, static palm-normal
    offset d_n (all m)."""

    frequency_hz: float
    phase: Tuple[float, ...]
    a_t: Tuple[float, ...]
    a_r: Tuple[float, ...]
    a_n: Tuple[float, ...]
    d_r: Tuple[float, ...]
    d_n: Tuple[float, ...]
    a_r2: Tuple[float, ...] = ()  # per finger, m: radial second harmonic (-a_r2 r cos 2 phi); empty = none
    stiffness: Tuple[float, ...] = ()  # per finger, (0, 1]: PD stiffness scale; empty = 1

    def to_dict(self) -> dict:
        d = {"frequency_hz": self.frequency_hz, "phase_rad": list(self.phase), "a_t_m": list(self.a_t),
             "a_r_m": list(self.a_r), "a_n_m": list(self.a_n), "d_r_m": list(self.d_r), "d_n_m": list(self.d_n)}
        if self.a_r2:
            d["a_r2_m"] = list(self.a_r2)
        if self.stiffness:
            d["stiffness_scale"] = list(self.stiffness)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "CartesianGait":
        t = lambda k: tuple(float(v) for v in d.get(k, ()))  # noqa: E731
        return cls(float(d["frequency_hz"]), t("phase_rad"), t("a_t_m"), t("a_r_m"), t("a_n_m"), t("d_r_m"),
                   t("d_n_m"), t("a_r2_m"), t("stiffness_scale"))

    def joint_gait(self, basis: TipBasis, direction: int = 1) -> Gait:
        """The joint-space Gait (linearised at q0); ``direction`` -1 mirrors the tangential motion."""
        n = np.array([1.0, 0.0, 0.0])
        off, amp, jph, amp2, ph2 = [], [], [], [], []
        for k in range(4):
            P, r, t = basis.pinv[k], basis.radial[k], basis.tangential[k]
            u = P @ (direction * self.a_t[k] * t)
            v = P @ (-self.a_r[k] * r + self.a_n[k] * n)
            off += list(P @ (-self.d_r[k] * r + self.d_n[k] * n))
            amp += list(np.hypot(u, v))
            jph += list(np.arctan2(v, u))
            if self.a_r2:  # -a_r2 r cos(2 phi) = |w| sin(2 phi + sign(w) pi / 2), w = P (-a_r2 r)
                w = P @ (-self.a_r2[k] * r)
                amp2 += list(np.abs(w))
                ph2 += list(np.arctan2(w, np.zeros(4)))
        stiff = tuple(float(v) for v in np.repeat(self.stiffness, 4)) if self.stiffness else ()
        return Gait(self.frequency_hz, tuple(self.phase), tuple(off), tuple(amp), tuple(jph), tuple(amp2),
                    tuple(ph2), stiff)


def decode(z: Sequence[float]) -> CartesianGait:
    """CartesianGait from a CMA-ES vector of N_CART O(1) values (zeros = the hand-designed starting gait:
    1 Hz, order ff -> th -> mf -> rf, 15 mm tangential and 7 mm radial strokes, 1 mm squeeze)."""
    z = np.asarray(z, dtype=float)
    c = lambda v, lo, hi: tuple(float(x) for x in np.clip(v, lo, hi))  # noqa: E731
    return CartesianGait(
        frequency_hz=float(np.clip(1.0 + 0.3 * z[0], 0.3, 1.6)),
        phase=tuple(float(b + x * math.pi / 4) for b, x in zip(BASE_PHASE, z[1:5])),
        a_t=c(0.015 + 0.005 * z[5:9], 0.0, 0.03),
        a_r=c(0.007 + 0.004 * z[9:13], -0.005, 0.02),
        a_n=c(0.004 * z[13:17], -0.015, 0.015),
        d_r=c(0.001 + 0.003 * z[17:21], -0.008, 0.01),
        d_n=c(0.004 * z[21:25], -0.015, 0.015),
    )


def fitness(eps: Sequence[Episode], direction: int) -> float:
    """Mean of direction * clipped turns + 0.5 * held fraction - dropped."""
    return float(np.mean([direction * e.turns_clipped + 0.5 * e.held_s / e.horizon_s - 1.0 * e.dropped
                          for e in eps]))


class Scenes:
    """Lazily compiled stock-fingertip scenes keyed by (object, tilt): (Scene, MjData, grasps)."""

    def __init__(self, tip: str = "stock"):
        self.tip = tip
        self._cache: Dict[Tuple[str, float], tuple] = {}

    def get(self, obj: str, tilt: float) -> tuple:
        key = (obj, float(tilt))
        if key not in self._cache:
            sc = Scene.create(self.tip, PRESET_OBJECTS[obj], float(tilt))
            self._cache[key] = (sc, mujoco.MjData(sc.model), grasp_states(sc))
        return self._cache[key]


def evaluate(scenes: Scenes, policy: GaitPolicy, cells: Sequence[Tuple[str, float, int]],
             horizon_s: float) -> List[Episode]:
    """Episodes of ``policy`` on (object, tilt, seed) cells."""
    return [run_episode(*scenes.get(o, t), policy, s, horizon_s) for o, t, s in cells]


def as_policy(gait: Gait, direction: int = 1) -> GaitPolicy:
    """A GaitPolicy running ``gait`` for ``direction``."""
    return GaitPolicy({direction: gait}, control_hz=CONTROL_HZ, direction=direction)


# ---------------------------------------------------------------- CMA-ES
TRAIN_CELLS = (("cylinder", 0.0), ("cylinder", 0.0), ("cylinder", 45.0), ("cylinder", 90.0),
               ("cuboid", 0.0), ("cuboid", 0.0), ("cuboid", 0.0), ("ball", 0.0))
SELECT_CELLS = (("cylinder", 0.0), ("cylinder", 0.0), ("cylinder", 0.0), ("cylinder", 0.0), ("cylinder", 45.0),
                ("cylinder", 90.0), ("cuboid", 0.0), ("cuboid", 0.0), ("ball", 0.0))


@dataclass(frozen=True)
class TuneConfig:
    """Tuning budget and protocol: evals = CMA-ES candidate evaluations per direction (each = one episode per
    TRAIN_CELLS entry of horizon_s seconds); snapshots every snapshot_every generations are re-scored on
    SELECT_CELLS episodes of select_horizon_s seconds with held-out seeds."""

    seed: int = 0
    evals: int = 240
    popsize: int = 12
    sigma0: float = 0.6
    horizon_s: float = 12.0
    select_horizon_s: float = 35.0
    snapshot_every: int = 4
    directions: Tuple[int, ...] = (1, -1)


def _cells(rng: np.random.Generator, cells) -> List[Tuple[str, float, int]]:
    seeds = rng.integers(0, 2**31 - 1, len(cells))
    return [(o, t, int(s)) for (o, t), s in zip(cells, seeds)]


def _fmt(eps: Sequence[Episode], direction: int) -> str:
    return " ".join(f"{direction * e.turns:+.2f}{'x' if e.dropped else ''}" for e in eps)


class _Snapshots:
    """CMA-ES snapshots for the final selection: the start (zeros), then the mean and the best-so-far candidate
    every ``every`` generations and at the end; tags say which generation they are from."""

    def __init__(self, n: int, every: int):
        self.items: List[Tuple[str, np.ndarray]] = [("start", np.zeros(n))]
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

    def final(self, gen: int, mean) -> Dict[str, np.ndarray]:
        """All snapshots after the last generation ``gen``, first occurrence of each tag kept."""
        self._take(gen, mean)
        uniq: Dict[str, np.ndarray] = {}
        for tag, x in self.items:
            uniq.setdefault(tag, x)
        return uniq


def tune_direction(cfg: TuneConfig, direction: int, scenes: Scenes, basis: TipBasis,
                   log: Callable[[str], None] = print, minutes: Optional[float] = None,
                   tick: Callable[[], None] = lambda: None) -> Tuple[Gait, dict]:
    """CMA-ES for one direction; returns the selected joint-space gait and its provenance record."""
    import cma

    def policy(z) -> GaitPolicy:
        return as_policy(decode(z).joint_gait(basis, direction), direction)

    es = cma.CMAEvolutionStrategy(np.zeros(N_CART), cfg.sigma0,
                                  {"seed": 1 + cfg.seed * 2 + (direction < 0), "popsize": cfg.popsize,
                                   "verbose": -9, "maxfevals": cfg.evals})
    rng = np.random.default_rng([cfg.seed, 1 if direction > 0 else 2])
    snaps = _Snapshots(N_CART, cfg.snapshot_every)
    gen, t0 = 0, time.time()
    while gen * cfg.popsize < cfg.evals:
        if minutes is not None and time.time() - t0 > minutes * 60:
            log(f"dir {direction:+d}: wall-clock cap reached at generation {gen} (result not reproducible)")
            break
        cells = _cells(rng, TRAIN_CELLS)
        xs = es.ask()
        fs = []
        for x in xs:
            fs.append(fitness(evaluate(scenes, policy(x), cells, cfg.horizon_s), direction))
            tick()
        es.tell(xs, [-f for f in fs])
        gen += 1
        i = snaps.update(gen, xs, fs, es.mean)
        log(f"dir {direction:+d} gen {gen:3d}: best {fs[i]:+.3f} mean {np.mean(fs):+.3f} "
            f"f {decode(es.mean).frequency_hz:.2f} Hz  [{time.time() - t0:.0f} s]")
    uniq = snaps.final(gen, es.mean)
    # selection on full-length episodes with held-out seeds (the same for every snapshot)
    cells = _cells(np.random.default_rng([cfg.seed, 3 if direction > 0 else 4]), SELECT_CELLS)
    scored = []
    for tag, x in uniq.items():
        eps = evaluate(scenes, policy(x), cells, cfg.select_horizon_s)
        score = fitness(eps, direction)
        scored.append((score, tag, x, eps))
        log(f"dir {direction:+d} select {tag:9s}: {score:+.3f}  turns {_fmt(eps, direction)}")
    score, tag, x, eps = max(scored, key=lambda r: r[0])
    cart = decode(x)
    record = {"direction": direction, "generations": gen, "evaluations": gen * cfg.popsize,
              "episodes_per_eval": len(TRAIN_CELLS), "selected": tag, "selection_fitness": round(score, 6),
              "selection_turns": [round(e.turns, 4) for e in eps],
              "selection_dropped": [bool(e.dropped) for e in eps], "cartesian_gait": cart.to_dict()}
    return cart.joint_gait(basis, direction), record


# ---------------------------------------------------------------- the cuboid's corner reflex
REFLEX_GAIN = 2.0  # m of extra tangential push per m of radial tracking error
REFLEX_THRESHOLD = 0.002  # m


def with_reflex(gait: Gait, basis: TipBasis, gain: float = REFLEX_GAIN, threshold: float = REFLEX_THRESHOLD,
                direction: int = 1) -> Gait:
    """``gait`` plus the corner reflex (``builtin.reflex_push``): the radial rows r . J and the tangential
    joint vectors pinv(J) (direction * t) of each finger at q0, rounded to 1e-9."""
    from dataclasses import replace

    rad = np.concatenate([basis.radial[k] @ basis.jac[k] for k in range(4)])
    tan = np.concatenate([basis.pinv[k] @ (direction * basis.tangential[k]) for k in range(4)])
    r = lambda v: tuple(round(float(x), 9) for x in v)  # noqa: E731
    return replace(gait, reflex_gain=float(gain), reflex_threshold=float(threshold), reflex_radial=r(rad),
                   reflex_tangential=r(tan))


# ---------------------------------------------------------------- stage 2: object gaits + classifier
# The stage-1 gait turns the can and the ball but stalls the 60 mm cuboid at ~45 deg, where all corners meet the
# fingers. Stage 2 tunes a gait of its own for the cuboid (slower, longer strokes, plus a radial second harmonic
# and a per-finger PD stiffness scale), and a proprioceptive classifier picks it at the first control step.
CLASS_OBJECTS = ("cylinder", "cuboid", "ball")
N_EXT = N_CART + 8


@dataclass(frozen=True)
class ObjectTuneConfig:
    """Stage-2 budget for ``obj``'s own gait (direction +1): CMA-ES over N_EXT values around the stage-1 gait
    with its frequency x ``slow`` and tangential strokes x ``stroke``; each candidate = ``episodes`` episodes of
    horizon_s s on ``obj`` palm up; snapshots every snapshot_every generations re-scored on ``select_episodes``
    held-out episodes of select_horizon_s s. ``workers``: processes evaluating candidates (results do not
    depend on it: every episode starts from mj_resetData)."""

    obj: str = "cuboid"
    evals: int = 400
    popsize: int = 10
    sigma0: float = 0.4
    horizon_s: float = 25.0
    episodes: int = 8
    select_episodes: int = 10
    select_horizon_s: float = 35.0
    snapshot_every: int = 4
    slow: float = 0.5
    stroke: float = 1.5
    workers: int = 2


def object_base(stage1: CartesianGait, cfg: ObjectTuneConfig) -> CartesianGait:
    """Stage 2's starting gait: ``stage1`` slowed by cfg.slow, tangential strokes x cfg.stroke, no second
    harmonic, full stiffness."""
    return CartesianGait(stage1.frequency_hz * cfg.slow, stage1.phase, tuple(a * cfg.stroke for a in stage1.a_t),
                         stage1.a_r, stage1.a_n, stage1.d_r, stage1.d_n, (0.0,) * 4, (1.0,) * 4)


def decode_ext(z: Sequence[float], base: CartesianGait) -> CartesianGait:
    """CartesianGait from a stage-2 CMA-ES vector of N_EXT O(1) values (zeros = ``base``): the 25 stage-1 codes
    as offsets from ``base``, then 4 radial second-harmonic amplitudes and 4 per-finger stiffness scales."""
    z = np.asarray(z, dtype=float)
    c = lambda v, lo, hi: tuple(float(x) for x in np.clip(v, lo, hi))  # noqa: E731
    a = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    return CartesianGait(
        frequency_hz=float(np.clip(base.frequency_hz + 0.2 * z[0], 0.2, 1.6)),
        phase=tuple(float(b + x * math.pi / 4) for b, x in zip(base.phase, z[1:5])),
        a_t=c(a(base.a_t) + 0.007 * z[5:9], 0.0, 0.04),
        a_r=c(a(base.a_r) + 0.006 * z[9:13], -0.01, 0.03),
        a_n=c(a(base.a_n) + 0.005 * z[13:17], -0.02, 0.02),
        d_r=c(a(base.d_r) + 0.004 * z[17:21], -0.012, 0.012),
        d_n=c(a(base.d_n) + 0.005 * z[21:25], -0.02, 0.02),
        a_r2=c(a(base.a_r2) + 0.004 * z[25:29], -0.015, 0.015),
        stiffness=c(a(base.stiffness) + 0.2 * z[29:33], 0.2, 1.0),
    )


class _DeflectionProbe:
    """A policy that holds the grasp and records its first observation's deflection q - g (rad)."""

    def __init__(self):
        from eval.policy import PolicySpec

        self.spec = PolicySpec(name="probe", obs_fields=("joint_pos", "step"), action_mode="absolute")
        self.deflection = None

    def reset(self, seed: int, q_grasp: np.ndarray) -> None:
        self.q_grasp, self.deflection = np.asarray(q_grasp, float), None

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.deflection is None:
            self.deflection = np.asarray(obs[:16], float) - self.q_grasp
        return self.q_grasp


def object_classifier(scenes: "Scenes", objects: Sequence[str] = CLASS_OBJECTS,
                      tilts: Sequence[float] = TILTS_DEG) -> builtin.Classifier:
    """1-NN references: the grasp deflection q - g (rad) at the first control step of every stock-tip
    grasp-cache state of ``objects`` at ``tilts``, recorded through the eval runner itself (its settle, no
    randomisation), so the policy sees exactly these values in the eval grid; rounded to 1e-6 rad."""
    from eval.runner import EpisodeSpec, run_episode as run_eval_episode

    labels, refs = [], []
    probe = _DeflectionProbe()
    for obj in objects:
        for tilt in tilts:
            sc, _, grasps = scenes.get(obj, tilt)
            for g in grasps:
                run_eval_episode(sc, probe, g, 0, EpisodeSpec(cap_s=0.05))
                labels.append(obj)
                refs.append(tuple(round(float(v), 6) for v in probe.deflection))
    return builtin.Classifier(tuple(labels), tuple(refs))


_WORKER: dict = {}


def _worker_init(basis: TipBasis) -> None:
    _WORKER["scenes"], _WORKER["basis"] = Scenes(), basis


def _score(job) -> float:
    z, base, cells, horizon_s = job
    pol = as_policy(decode_ext(z, base).joint_gait(_WORKER["basis"], 1), 1)
    return fitness(evaluate(_WORKER["scenes"], pol, cells, horizon_s), 1)


def tune_object(cfg: ObjectTuneConfig, stage1: CartesianGait, basis: TipBasis, seed: int = 0,
                log: Callable[[str], None] = print, tick: Callable[[], None] = lambda: None) -> Tuple[Gait, dict]:
    """Stage 2: CMA-ES for ``cfg.obj``'s own gait (direction +1) from ``object_base(stage1)``; returns the
    selected joint-space gait and its provenance record."""
    import cma
    from concurrent.futures import ProcessPoolExecutor

    base = object_base(stage1, cfg)
    es = cma.CMAEvolutionStrategy(np.zeros(N_EXT), cfg.sigma0, {"seed": 101 + seed, "popsize": cfg.popsize,
                                                                 "verbose": -9, "maxfevals": cfg.evals})
    rng = np.random.default_rng([seed, 5])
    train = ((cfg.obj, 0.0),) * cfg.episodes
    snaps = _Snapshots(N_EXT, cfg.snapshot_every)
    gen, t0 = 0, time.time()
    with ProcessPoolExecutor(max(1, cfg.workers), initializer=_worker_init, initargs=(basis,)) as pool:
        while gen * cfg.popsize < cfg.evals:
            cells = _cells(rng, train)
            xs = es.ask()
            fs = []
            for f in pool.map(_score, [(x, base, cells, cfg.horizon_s) for x in xs]):
                fs.append(f)
                tick()
            es.tell(xs, [-f for f in fs])
            gen += 1
            i = snaps.update(gen, xs, fs, es.mean)
            log(f"{cfg.obj} gen {gen:3d}: best {fs[i]:+.3f} mean {np.mean(fs):+.3f} [{time.time() - t0:.0f} s]")
        uniq = snaps.final(gen, es.mean)
        sel = _cells(np.random.default_rng([seed, 6]), ((cfg.obj, 0.0),) * cfg.select_episodes)
        scores = list(pool.map(_score, [(x, base, sel, cfg.select_horizon_s) for x in uniq.values()]))
    for (tag, _), sc in zip(uniq.items(), scores):
        log(f"{cfg.obj} select {tag:9s}: {sc:+.3f}")
    k = int(np.argmax(scores))
    tag, x = list(uniq.items())[k]
    cart = decode_ext(x, base)
    record = {"object": cfg.obj, "direction": 1, "generations": gen, "evaluations": gen * cfg.popsize,
              "episodes_per_eval": cfg.episodes, "train_horizon_s": cfg.horizon_s, "popsize": cfg.popsize,
              "sigma0": cfg.sigma0, "selected": tag, "selection_fitness": round(float(scores[k]), 6),
              "select_episodes": cfg.select_episodes, "select_horizon_s": cfg.select_horizon_s,
              "start": f"stage-1 gait (+1), frequency x {cfg.slow}, tangential strokes x {cfg.stroke}",
              "cartesian_gait": cart.to_dict()}
    return cart.joint_gait(basis, 1), record


def tune(seed: int = 0, out: Optional[Path] = None, evals: Optional[int] = None, minutes: Optional[float] = None,
         log: Callable[[str], None] = print, tick: Callable[[], None] = lambda: None,
         object_evals: int = 0, reuse_stage1: Optional[Path] = None, workers: int = 2,
         reflex_gain: float = REFLEX_GAIN) -> dict:
    """Tune the built-in policy on the stock fingertip and write the policy JSON to ``out`` (default: the shipped
    ``eval/policies/builtin_gait.json``). Returns the written dict.

    Stage 1: one gait per direction (``evals`` candidate evaluations each); ``minutes`` caps its wall time per
    direction (then the result depends on the machine and is marked not reproducible). ``reuse_stage1``: take
    stage 1 (gaits and records) from that policy file instead of re-running it (stage 1 is deterministic, so
    with the shipped file and seed 0 this gives the same result as a full run). The cuboid's gait (direction
    +1): stage 2's tuned gait when ``object_evals`` > 0 (experimental, off by default), else the stage-1 +1
    gait; with ``reflex_gain`` > 0 it gets the corner reflex (``with_reflex``). Whenever there is a cuboid
    gait the proprioceptive classifier is recorded; ``reflex_gain`` 0 and no stage 2: default gaits only."""
    import json

    from fingertips.outputs import json_bytes, write_json

    if seed < 0:
        raise EvalError(f"--seed = {seed}; valid: >= 0")
    cfg = TuneConfig(seed=seed) if evals is None else TuneConfig(seed=seed, evals=int(evals))
    if cfg.evals < cfg.popsize:
        raise EvalError(f"--evals = {cfg.evals}; valid: >= {cfg.popsize} (one generation)")
    ocfg = ObjectTuneConfig(evals=int(object_evals), workers=max(1, int(workers)))
    if ocfg.evals != 0 and ocfg.evals < ocfg.popsize:
        raise EvalError(f"--object-evals = {object_evals}; valid: 0 (skip stage 2) or >= {ocfg.popsize}")
    if minutes is not None and not minutes > 0:
        raise EvalError(f"--minutes = {minutes}; valid: > 0")
    if not reflex_gain >= 0:
        raise EvalError(f"--reflex-gain = {reflex_gain}; valid: >= 0 (0 = off)")
    scenes = Scenes()
    basis = tip_basis(scenes.get("cylinder", 0.0)[0])
    gaits, records = {}, []
    if reuse_stage1 is not None:
        prev = builtin.load(reuse_stage1)
        prov = prev.meta or {}
        if prov.get("seed") != seed or not prov.get("directions"):
            raise EvalError(f"--reuse-stage1 {reuse_stage1}: its stage 1 is not from seed {seed}")
        gaits, records = dict(prev.gaits), list(prov["directions"])
        cfg = TuneConfig(seed=seed, evals=int(prov["evals_per_direction"]))
        reproducible = bool(prov.get("reproducible", False))
    else:
        reproducible = minutes is None
        for direction in cfg.directions:
            gait, rec = tune_direction(cfg, direction, scenes, basis, log, minutes, tick)
            gaits[direction] = gait
            records.append(rec)
    object_gaits, classifier, object_records = {}, None, []
    box_gait, rec = None, {"object": ocfg.obj, "direction": 1, "gait": "the stage-1 +1 gait"}
    if ocfg.evals > 0:
        # the stage-1 gait as written to the file (canonical JSON rounding), so reuse and full runs agree
        stage1 = CartesianGait.from_dict(json.loads(json_bytes(records[0]["cartesian_gait"])))
        box_gait, rec = tune_object(ocfg, stage1, basis, seed, log, tick)
    elif reflex_gain > 0:
        box_gait = Gait.from_dict(json.loads(json_bytes(gaits[1].to_dict())))
    if box_gait is not None:
        if reflex_gain > 0:
            box_gait = with_reflex(box_gait, basis, reflex_gain, REFLEX_THRESHOLD)
            rec = {**rec, "reflex_gain": float(reflex_gain), "reflex_threshold_m": REFLEX_THRESHOLD}
        object_gaits = {1: {ocfg.obj: box_gait}}
        object_records.append(rec)
        classifier = object_classifier(scenes)
    provenance = {"tool": "tipcast policy tune", "seed": seed,
                  "hand": "eval.hands.hand_spec(stock) = hand_models.variant_spec(stock, base=builtin)",
                  "fingertip": "stock", "mujoco": mujoco.__version__, "optimizer": "CMA-ES (cma)",
                  "search_space": "fingertip ellipses mapped through the q0 tip Jacobians (eval/tune.py decode)",
                  "popsize": cfg.popsize, "sigma0": cfg.sigma0, "evals_per_direction": cfg.evals,
                  "train_horizon_s": cfg.horizon_s, "select_horizon_s": cfg.select_horizon_s,
                  "train_cells": [list(c) for c in TRAIN_CELLS], "select_cells": [list(c) for c in SELECT_CELLS],
                  "start_states": "eval grid grasp cache (eval.grasp_cache.grasp_set, stock, tilts 0/45/90/180), "
                                  "held 0.3 s",
                  "randomisation": "object mass x U(0.8, 1.2), friction x U(0.85, 1.15)",
                  "fitness": "mean over episodes of direction * turns (0.5 s mean rate clipped to %.1f rad/s, counted "
                             "while held) + 0.5 * held fraction - 1 * dropped" % OMEGA_CLIP,
                  "reproducible": reproducible, "directions": records,
                  "object_gaits": object_records,
                  "classifier": ("1-NN on the settled grasp deflection q - g over the stock-tip grasp "
                                 "cache of %s at tilts %s" % ("/".join(CLASS_OBJECTS), "/".join(f"{t:g}" for t in TILTS_DEG))
                                 if classifier is not None else None)}
    d = builtin.policy_dict(gaits, provenance, control_hz=CONTROL_HZ, object_gaits=object_gaits,
                            classifier=classifier)
    write_json(Path(out) if out is not None else builtin.DEFAULT_PATH, d)
    return d

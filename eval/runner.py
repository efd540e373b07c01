"""Rollouts: the runner owns physics and PD control; the policy only sees proprioception.

``run_episode(scene, policy, grasp, seed, spec)`` -> :class:`EpisodeResult` with a JSON-able ``summary`` and
per-control-step arrays (object pose in F_h, cumulative rotation, grasp quality, fingertip contact points in
each tip frame). Metrics are computed post hoc from the recorded trajectory (:mod:`eval.metrics`).

Per control step (policy rate, 20 Hz by default): obs -> policy.act -> joint targets -> ``mj_step(m, d, n)``
(n = 25 physics steps at 1/500 s) -> record. Termination: the object falls ``fall_depth`` below its reset height
("fell"), leaves a ``max_displacement`` ball around its reset position ("displaced"), the cap is reached
("timeout"), or the simulation goes unstable ("unstable": MuJoCo warnings, non-finite state, object speed or
hand-object penetration beyond bounds) - marked, never raised.
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from . import EvalError
from .metrics import (TURN, axis_drift, contact_migration, is_success, rotation_increments,
                      time_to_first_turn)
from .policy import ObsBuilder, PolicySpec, action_to_targets, check_policy
from .frames import mat_to_quat, quat_mul_batch
from .quality import grasp_quality_batch
from .scene import Scene


@dataclass(frozen=True)
class GraspState:
    """An initial hand-object configuration xi = [q_h (16, rad), p_o (3, m, F_h), q_o (4, w x y z, F_h)], plus
    the initial joint targets ``ctrl`` (16, rad; None = q_h) the grasp was closed with (they keep the squeeze)."""

    q: tuple[float, ...]
    obj_pos: tuple[float, ...]
    obj_quat: tuple[float, ...]
    ctrl: tuple[float, ...] | None = None

    def to_list(self) -> list[float]:
        return [*self.q, *self.obj_pos, *self.obj_quat]

    @classmethod
    def from_list(cls, v) -> "GraspState":
        v = [float(x) for x in v]
        return cls(tuple(v[:16]), tuple(v[16:19]), tuple(v[19:23]))


@dataclass(frozen=True)
class Randomization:
    """Seeded domain randomisation ranges (the paper's table); a field set to None is not randomised.
    mass (kg), friction (-), CoM offset half-range per axis (m), PD P gain (N m/rad), D gain (N m s/rad)."""

    mass: tuple[float, float] | None = (0.01, 0.25)
    friction: tuple[float, float] | None = (0.3, 3.0)
    com_offset: float | None = 0.01
    kp: tuple[float, float] | None = (2.9, 3.1)
    kd: tuple[float, float] | None = (0.09, 0.11)

    def sample(self, rng: np.random.Generator) -> dict:
        """One draw: {mass, friction, com_offset (3,), kp, kd} (None where not randomised)."""
        u = lambda r: None if r is None else float(rng.uniform(*r))  # noqa: E731
        return {"mass": u(self.mass), "friction": u(self.friction),
                "com_offset": None if self.com_offset is None else
                rng.uniform(-self.com_offset, self.com_offset, 3).tolist(),
                "kp": u(self.kp), "kd": u(self.kd)}


@dataclass(frozen=True)
class EpisodeSpec:
    """Task and termination settings (SI). ``task_axis_h``: task axis a in F_h (default palm normal +x);
    ``direction``: +1 / -1 (sign s of the paper's n_target = s R_wh a); ``cap_s``: episode cap (s);
    ``settle_s``: time the grasp is held before the policy starts (not counted); ``grasp_noise``: joint noise
    half-range (rad) added to the initial grasp."""

    cap_s: float = 35.0
    task_axis_h: tuple[float, float, float] = (1.0, 0.0, 0.0)
    direction: int = 1
    fall_depth: float = 0.05
    max_displacement: float = 0.08
    max_speed: float = 5.0        # m/s
    max_ang_speed: float = 100.0  # rad/s
    max_penetration: float = 0.01  # m
    settle_s: float = 0.3
    grasp_noise: float = 0.0
    randomization: Randomization | None = None

    def __post_init__(self):
        if not (0.05 <= self.cap_s <= 3600):
            raise EvalError(f"cap_s = {self.cap_s} s; valid: [0.05, 3600]")
        if self.direction not in (1, -1):
            raise EvalError(f"direction = {self.direction}; valid: +1, -1")
        if np.linalg.norm(self.task_axis_h) < 1e-9:
            raise EvalError(f"task_axis_h = {self.task_axis_h} must be a non-zero vector (hand frame)")

    @property
    def axis_h(self) -> np.ndarray:
        """Unit signed task axis s * a in F_h."""
        a = np.asarray(self.task_axis_h, float)
        return self.direction * a / np.linalg.norm(a)

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "randomization"}
        d["task_axis_h"] = list(self.task_axis_h)
        r = self.randomization
        d["randomization"] = None if r is None else {k: getattr(r, k) for k in r.__dataclass_fields__}
        return d


@dataclass
class EpisodeResult:
    """``summary``: JSON-able metrics; arrays per control step k (time t[k] after the step)."""

    summary: dict
    t: np.ndarray
    cum_turns: np.ndarray
    obj_pos_h: np.ndarray
    obj_quat_h: np.ndarray
    quality: np.ndarray
    tip_mask: np.ndarray
    tip_points: np.ndarray  # (N, 4, 3) in each tip frame, NaN where no contact
    frames: list = field(default_factory=list)

    def arrays(self) -> dict:
        return {"t": self.t, "cum_turns": self.cum_turns, "obj_pos_h": self.obj_pos_h,
                "obj_quat_h": self.obj_quat_h, "quality": self.quality, "tip_mask": self.tip_mask,
                "tip_points": self.tip_points}


@contextlib.contextmanager
def muted_warnings():
    """Mute MuJoCo's warning printer (we read ``data.warning`` counters instead)."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _msg: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def run_episode(scene: Scene, policy, grasp: GraspState, seed: int, spec: EpisodeSpec = EpisodeSpec(),
                data: mujoco.MjData | None = None, renderer=None) -> EpisodeResult:
    """One rollout of ``policy`` from ``grasp`` in ``scene``; deterministic for a given seed.

    ``renderer``: optional callable(model, data) -> image, called once per control step (for video).
    MuJoCo's warning printer (stderr + MUJOCO_LOG.TXT) is muted during the episode: warnings are read from
    ``data.warning`` and end the episode as "unstable"."""
    with muted_warnings():
        return _run_episode(scene, policy, grasp, seed, spec, data, renderer)


def _run_episode(scene, policy, grasp, seed, spec, data, renderer) -> EpisodeResult:
    m = scene.model
    d = data if data is not None else mujoco.MjData(m)
    pspec: PolicySpec = policy.spec
    rng = np.random.default_rng(seed)
    # -- model randomisation (reset to nominal first: models are reused across episodes)
    scene.reset_model()
    rnd = spec.randomization.sample(rng) if spec.randomization is not None else None
    if rnd is not None:
        scene.set_object_params(rnd["mass"], rnd["friction"], rnd["com_offset"])
        scene.set_gains(rnd["kp"] if rnd["kp"] is not None else scene.physics.kp,
                        rnd["kd"] if rnd["kd"] is not None else scene.physics.damping)
    q0 = np.asarray(grasp.q, float)
    c0 = np.asarray(grasp.ctrl if grasp.ctrl is not None else grasp.q, float)
    if spec.grasp_noise > 0:
        noise = rng.uniform(-spec.grasp_noise, spec.grasp_noise, 16)
        q0, c0 = q0 + noise, c0 + noise
    q0, c0 = np.clip(q0, scene.q_low, scene.q_high), np.clip(c0, scene.q_low, scene.q_high)
    scene.set_state(d, q0, np.asarray(grasp.obj_pos), np.asarray(grasp.obj_quat))
    d.ctrl[scene.act_ids] = c0
    nsub = max(1, int(round(1.0 / (pspec.control_hz * m.opt.timestep))))
    dt_ctrl = nsub * m.opt.timestep
    if spec.settle_s > 0:
        mujoco.mj_step(m, d, max(1, int(round(spec.settle_s / m.opt.timestep))))
    q_start = scene.joint_pos(d)
    targets = c0.copy()
    builder = ObsBuilder(pspec, scene.q_low, scene.q_high, c0)
    perm = pspec.perm
    policy.reset(int(rng.integers(0, 2**31 - 1)), c0[perm])
    warn0 = scene.warnings(d)
    p0 = d.xpos[scene.obj_body].copy()
    n_steps = int(math.ceil(spec.cap_s / dt_ctrl - 1e-9))
    # raw per-step records (world frame); processed in batch after the loop
    rec_xpos, rec_xquat, rec_com, rec_mask, rec_cp, rec_tp, rec_tr = [], [], [], [], [], [], []

    def record():
        b = scene.obj_body
        rec_xpos.append(d.xpos[b].copy())
        rec_xquat.append(d.xquat[b].copy())
        rec_com.append(d.xipos[b].copy())
        mask, cp = scene.tip_contacts(d)
        rec_mask.append(mask)
        rec_cp.append(cp)
        tp, tr = scene.tip_frames(d)
        rec_tp.append(tp)
        rec_tr.append(tr)

    record()
    termination = "timeout"
    bad_actions = 0
    frames = []
    if renderer is not None:
        frames.append(renderer(m, d))
    obj_dof, obj_body = scene.obj_dofadr, scene.obj_body
    fall_z = p0[2] - spec.fall_depth
    steps_done = 0
    for k in range(n_steps):
        obs = builder(d.qpos[scene.qadr], targets, k * dt_ctrl, k)
        a = np.asarray(policy.act(obs), float).reshape(-1)
        if a.size != 16:
            raise EvalError(f"policy {pspec.name!r} returned an action of size {a.size}; expected 16")
        if not np.isfinite(a).all():
            bad_actions += 1
            a = np.where(np.isfinite(a), a, 0.0) if pspec.action_mode != "absolute" else targets[perm]
        targets = action_to_targets(pspec, a, targets, c0, scene.q_low, scene.q_high)
        d.ctrl[scene.act_ids] = targets
        mujoco.mj_step(m, d, nsub)
        # -- stability: MuJoCo warnings (it resets the state on bad qacc), non-finite state, speeds, penetration
        vel = d.qvel[obj_dof:obj_dof + 6]
        if (scene.warnings(d) != warn0 or not np.isfinite(vel).all() or vel[:3] @ vel[:3] > spec.max_speed ** 2
                or vel[3:] @ vel[3:] > spec.max_ang_speed ** 2 or scene.penetration(d) > spec.max_penetration):
            termination = "unstable"
            break
        steps_done = k + 1
        record()
        if renderer is not None:
            frames.append(renderer(m, d))
        pos_w = d.xpos[obj_body]
        if pos_w[2] < fall_z:
            termination = "fell"
            break
        dp = pos_w - p0
        if dp @ dp > spec.max_displacement ** 2:
            termination = "displaced"
            break
    # -- post-processing (hand frame F_h)
    R_hw = scene.R_wh.T
    t = np.arange(steps_done + 1) * dt_ctrl
    xquat = np.asarray(rec_xquat)
    q_wh = mat_to_quat(scene.R_wh)
    quats = quat_mul_batch(np.broadcast_to(q_wh * [1, -1, -1, -1], xquat.shape), xquat)  # F_h orientations
    poss = (np.asarray(rec_xpos) - scene.p_wh) @ R_hw.T
    masks = np.asarray(rec_mask)
    cp = np.asarray(rec_cp)
    com = np.asarray(rec_com)
    qual = grasp_quality_batch((cp - com[:, None, :]) @ R_hw.T, masks)
    tp, tr = np.asarray(rec_tp), np.asarray(rec_tr)
    tip_points = np.einsum("nkji,nkj->nki", tr, cp - tp)
    on, off = rotation_increments(quats, spec.axis_h)
    cum = np.concatenate([[0.0], np.cumsum(on)]) / TURN
    duration = float(t[-1])
    rot = float(cum[-1])
    summary = {
        "rot_turns": rot,
        "duration": duration,
        "termination": termination,
        "success": is_success(duration, rot, termination),
        "ttft": time_to_first_turn(t, cum),
        "drift": axis_drift(quats, spec.axis_h),
        "off_axis": float(np.sum(off)),
        "q_mean": float(np.mean(qual)),
        "migration": [float(x) for x in contact_migration(tip_points, window=max(1, int(round(0.5 / dt_ctrl))))],
        "contact_fraction": [float(x) for x in np.mean(masks, axis=0)],
        "final_pos_h": [float(x) for x in poss[-1]],
        "final_quat_h": [float(x) for x in quats[-1]],
        "start_q": [float(x) for x in q_start],
        "bad_actions": bad_actions,
        "randomization": rnd,
    }
    return EpisodeResult(summary, t, cum, poss, quats, qual, masks, tip_points, frames)


__all__ = ["EpisodeResult", "EpisodeSpec", "GraspState", "Randomization", "check_policy", "run_episode"]

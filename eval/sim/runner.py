"""Rollouts: the runner owns physics and PD control; the policy only sees proprioception.

:class:`Episode` is the one episode loop of tipcast, steppable: the evaluation (:func:`run_episode`), the tuner of
the built-in policy and the RL environment all drive it. Per control step (policy rate, 20 Hz by default):
action -> joint targets -> ``mj_step(m, d, n)`` (n = 25 physics steps at 1/500 s) -> stability and termination
checks -> record. Termination: the object falls ``fall_depth`` below its reset height ("fell"), leaves a
``max_displacement`` ball around its reset position ("displaced"), the cap is reached ("timeout"), or the
simulation goes unstable ("unstable": MuJoCo warnings, non-finite state, object speed, per-step rotation or
hand-object penetration beyond bounds) - marked, never raised.

Metrics are computed post hoc from the recorded trajectory (:mod:`eval.sim.metrics`), contact landing from the
recorded individual fingertip contacts (:mod:`eval.sim.landing`).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..errors import EvalError
from .episode import MAX_STEP_ROTATION, EpisodeSpec, GraspState, Randomization
from .frames import mat_to_quat, quat_mul_batch
from .interface import ObsBuilder, PolicySpec, TargetMap, check_policy
from .landing import landing_summary
from .metrics import (
    TURN,
    axial_slide,
    axis_drift,
    axis_tilt_final,
    contact_migration,
    is_success,
    rotation_increments,
    time_to_first_turn,
)
from .quality import grasp_quality_batch
from .scene import Scene, per_sample_contacts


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
        return {
            "t": self.t,
            "cum_turns": self.cum_turns,
            "obj_pos_h": self.obj_pos_h,
            "obj_quat_h": self.obj_quat_h,
            "quality": self.quality,
            "tip_mask": self.tip_mask,
            "tip_points": self.tip_points,
        }


@contextlib.contextmanager
def muted_warnings():
    """Mute MuJoCo's warning printer (we read ``data.warning`` counters instead)."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _msg: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


class Episode:
    """One rollout in ``scene`` from ``grasp`` for a policy declaring ``pspec``; deterministic for a seed.

    Construction resets the model (nominal object and gains, then the seeded randomisation of ``spec``), sets
    the grasp (plus seeded joint noise), holds it for ``spec.settle_s`` and records the first sample. Then
    call :meth:`step` with the policy's action (policy joint order) until :attr:`done`; :attr:`obs` is the
    observation for the next action, :attr:`policy_seed` and :attr:`policy_grasp` are what the policy's
    ``reset`` gets; :attr:`qpos`, :attr:`qvel`, :attr:`obj_pos`, :attr:`obj_quat` and :attr:`contact` are the
    current state as read once per step (Python lists; see ``_read``). :meth:`result` post-processes the
    recording (``record=False`` keeps none: the RL environment, which needs only the step loop, its checks and
    :attr:`last_contacts`). MuJoCo's warning printer should be muted around the loop (:func:`muted_warnings`;
    :func:`run_episode` does it): warnings end the episode as "unstable"."""

    def __init__(
        self,
        scene: Scene,
        pspec: PolicySpec,
        grasp: GraspState,
        seed: int,
        spec: EpisodeSpec = EpisodeSpec(),
        data: mujoco.MjData | None = None,
        record: bool = True,
    ):
        self.scene, self.pspec, self.spec = scene, pspec, spec
        self.record = record  # False: no trajectory is kept (RL training); result() is then unavailable
        m = scene.model
        self.model = m
        self.data = d = data if data is not None else mujoco.MjData(m)
        rng = np.random.default_rng(seed)
        scene.reset_model()  # models are reused across episodes
        self.randomization = spec.randomization.sample(rng) if spec.randomization is not None else None
        rnd = self.randomization
        if rnd is not None:
            scene.set_object_params(rnd["mass"], rnd["friction"], rnd["com_offset"])
            scene.set_gains(
                rnd["kp"] if rnd["kp"] is not None else scene.physics.kp,
                rnd["kd"] if rnd["kd"] is not None else scene.physics.damping,
            )
        q0 = np.asarray(grasp.q, float)
        c0 = np.asarray(grasp.ctrl if grasp.ctrl is not None else grasp.q, float)
        if spec.grasp_noise > 0:
            noise = rng.uniform(-spec.grasp_noise, spec.grasp_noise, 16)
            q0, c0 = q0 + noise, c0 + noise
        q0, c0 = np.clip(q0, scene.q_low, scene.q_high), np.clip(c0, scene.q_low, scene.q_high)
        scene.set_state(d, q0, np.asarray(grasp.obj_pos), np.asarray(grasp.obj_quat))
        d.ctrl[scene.act_ids] = c0
        self.nsub = max(1, int(round(1.0 / (pspec.control_hz * m.opt.timestep))))
        self.dt = self.nsub * m.opt.timestep
        if spec.settle_s > 0:
            mujoco.mj_step(m, d, max(1, int(round(spec.settle_s / m.opt.timestep))))
        self.q_start = scene.joint_pos(d)
        self.grasp_targets = c0
        self._targets = c0.copy()  # runner order (rad)
        self._map = TargetMap(pspec, c0, scene.q_low, scene.q_high)
        self._builder = ObsBuilder(pspec, scene.q_low, scene.q_high, c0)
        self.policy_seed = int(rng.integers(0, 2**31 - 1))
        self.policy_grasp = c0[pspec.perm]
        self._warn0 = scene.warnings(d)
        self.p0 = d.xpos[scene.obj_body].copy()  # reset position (m, world)
        self._fall_z = float(self.p0[2]) - spec.fall_depth
        self.n_steps = int(math.ceil(spec.cap_s / self.dt - 1e-9))
        self.k = 0  # control steps done (and recorded)
        self.termination = "timeout"
        self.done = self.n_steps == 0
        self.bad_actions = 0
        self._rec = {"xpos": [], "xquat": [], "com": [], "tp": [], "tr": []}
        self._contacts: list = []  # raw contacts per recorded sample: (sample, geom pairs, points, normals)
        self._read()
        self._prev_quat = self.obj_quat
        self._record()
        self.obs = self._builder(self.data.qpos[scene.qadr], self._targets, 0.0, 0)

    @property
    def targets(self) -> np.ndarray:
        """The current joint targets (16, rad, runner order)."""
        return self._targets.copy()

    def _read(self) -> None:
        """Read the current state once, as Python lists, for the step's checks and for its callers (the RL
        environment): :attr:`qpos`, :attr:`qvel` (the whole model's), :attr:`obj_pos` (m, world), :attr:`obj_quat`
        (w x y z, world), :attr:`contact` (``d.contact``, None without contacts)."""
        d, b = self.data, self.scene.obj_body
        self.qpos, self.qvel = d.qpos.tolist(), d.qvel.tolist()
        self.obj_pos, self.obj_quat = d.xpos[b].tolist(), d.xquat[b].tolist()
        self.contact = d.contact if d.ncon else None

    def _record(self) -> None:
        """Keep the object pose, the tip frames and the raw contacts of the current state (processed in
        :meth:`result`: the loop itself never needs them, so a sample costs a few array copies)."""
        if not self.record:
            return
        d, sc, rec = self.data, self.scene, self._rec
        b = sc.obj_body
        k = len(rec["xpos"])
        rec["xpos"].append(d.xpos[b].copy())
        rec["xquat"].append(d.xquat[b].copy())
        rec["com"].append(d.xipos[b].copy())
        tip_pos_w, world_R_tip = sc.tip_frames(d)  # fresh arrays (fancy-indexed)
        rec["tp"].append(tip_pos_w)
        rec["tr"].append(world_R_tip)
        if d.ncon:
            con = d.contact
            self._contacts.append((k, con.geom.copy(), con.pos.copy(), con.frame[:, :3].copy()))

    @property
    def last_contacts(self) -> tuple[list, list[float]]:
        """The latest recorded sample's fingertip-object contacts: per tip (4) the mean contact point ([x, y, z],
        m, world) or None where it has none (:meth:`eval.sim.scene.Scene.tip_contact_means`), and the object CoM
        ([x, y, z], m, world), computed from the current state, which is the latest sample (the RL environment's
        grasp-quality reward; Python floats, as its step arithmetic is)."""
        return self.scene.tip_contact_means(self.data, self.contact), self.data.xipos[self.scene.obj_body].tolist()

    def step(self, action) -> bool:
        """Apply ``action`` (policy order; see :func:`eval.sim.interface.action_to_targets`), advance one control step,
        check stability and termination, record. Returns :attr:`done`."""
        if self.done:
            raise EvalError("step() called on a finished episode")
        sc, m, d, spec = self.scene, self.model, self.data, self.spec
        a = np.asarray(action, float).reshape(-1)
        if a.size != 16:
            raise EvalError(f"policy {self.pspec.name!r} returned an action of size {a.size}; expected 16")
        if not np.isfinite(a).all():  # counted; a delta becomes 0, an absolute target the current one
            self.bad_actions += 1
            a = (
                np.where(np.isfinite(a), a, 0.0)
                if self.pspec.action_mode != "absolute"
                else self._targets[self.pspec.perm]
            )
        self._targets = self._map(a, self._targets)
        d.ctrl[sc.act_ids] = self._targets
        mujoco.mj_step(m, d, self.nsub)
        self._read()
        o = sc.obj_dofadr
        vx, vy, vz, wx, wy, wz = self.qvel[o : o + 6]
        quat = self.obj_quat
        aw, ax, ay, az = self._prev_quat
        turned = 2.0 * math.acos(min(1.0, abs(quat[0] * aw + quat[1] * ax + quat[2] * ay + quat[3] * az)))
        lin, ang = vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz  # NaN or inf: not finite below
        if (
            sc.warnings(d) != self._warn0
            or not math.isfinite(lin + ang)
            or lin > spec.max_speed**2
            or ang > spec.max_ang_speed**2
            or turned > MAX_STEP_ROTATION
            or sc.penetration(d, self.contact) > spec.max_penetration
        ):
            self.termination, self.done = "unstable", True
            return True
        self._prev_quat = quat
        self.k += 1
        self._record()
        x, y, z = self.obj_pos
        x0, y0, z0 = self.p0
        if z < self._fall_z:
            self.termination, self.done = "fell", True
        elif (x - x0) ** 2 + (y - y0) ** 2 + (z - z0) ** 2 > spec.max_displacement**2:
            self.termination, self.done = "displaced", True
        elif self.k >= self.n_steps:
            self.done = True
        if not self.done:
            self.obs = self._builder(d.qpos[sc.qadr], self._targets, self.k * self.dt, self.k)
        return self.done

    def result(self, frames: list | None = None) -> EpisodeResult:
        """Post-process the recording (hand frame F_h; contact points in each tip frame) into metrics."""
        if not self.record:
            raise EvalError("result() of an episode run without recording (record=False)")
        sc, spec, rec = self.scene, self.spec, self._rec
        R_hw = sc.R_wh.T
        t = np.arange(self.k + 1) * self.dt
        xquat = np.asarray(rec["xquat"])
        q_wh = mat_to_quat(sc.R_wh)
        quats = quat_mul_batch(np.broadcast_to(q_wh * [1, -1, -1, -1], xquat.shape), xquat)  # F_h orientations
        poss = (np.asarray(rec["xpos"]) - sc.p_wh) @ R_hw.T
        steps, tips, pos_w, normal_w = self._tip_contacts()
        masks, contact_w = per_sample_contacts(self.k + 1, steps, tips, pos_w)  # mean point per tip, world
        com_w = np.asarray(rec["com"])
        qual = grasp_quality_batch((contact_w - com_w[:, None, :]) @ R_hw.T, masks)
        tip_pos_w, world_R_tip = np.asarray(rec["tp"]), np.asarray(rec["tr"])
        tip_points = np.einsum("nkji,nkj->nki", world_R_tip, contact_w - tip_pos_w)  # tip_R_world per tip
        on, off = rotation_increments(quats, spec.axis_h)
        cum = np.concatenate([[0.0], np.cumsum(on)]) / TURN
        duration = float(t[-1])
        rot = float(cum[-1])
        summary = {
            "rot_turns": rot,
            "duration": duration,
            "termination": self.termination,
            "success": is_success(duration, rot, self.termination),
            "ttft": time_to_first_turn(t, cum),
            "drift": axis_drift(quats, spec.axis_h),
            "axis_tilt_final": axis_tilt_final(quats, spec.axis_h),
            "axial_slide_m": axial_slide(poss, spec.axis_h),
            "off_axis": float(np.sum(off)),
            "q_mean": float(np.mean(qual)),
            "migration": [float(x) for x in contact_migration(tip_points, window=max(1, int(round(0.5 / self.dt))))],
            "contact_fraction": [float(x) for x in np.mean(masks, axis=0)],
            "landing": self._landing(steps, tips, pos_w, normal_w, tip_pos_w, world_R_tip),
            "final_pos_h": [float(x) for x in poss[-1]],
            "final_quat_h": [float(x) for x in quats[-1]],
            "start_q": [float(x) for x in self.q_start],
            "bad_actions": self.bad_actions,
            "randomization": self.randomization,
        }
        return EpisodeResult(summary, t, cum, poss, quats, qual, masks, tip_points, frames or [])

    def _tip_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All recorded fingertip-object contacts: sample index (n,), fingertip index (n,), point (n, 3) and unit
        normal from the fingertip into the object (n, 3), world frame."""
        if not self._contacts:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3))
        steps = np.concatenate([np.full(len(c[1]), c[0]) for c in self._contacts])
        geom = np.concatenate([c[1] for c in self._contacts])
        pos_w = np.concatenate([c[2] for c in self._contacts])
        frame = np.concatenate([c[3] for c in self._contacts])
        keep, tips, normal_w = self.scene.tip_object_rows(geom, frame)
        return steps[keep], tips, pos_w[keep], normal_w

    def _landing(self, steps, tips, pos_w, normal_w, tip_pos_w: np.ndarray, world_R_tip: np.ndarray) -> dict:
        """Contact landing from the individual contacts (world) expressed in their tip frames."""
        R = world_R_tip[steps, tips]
        pts = np.einsum("nji,nj->ni", R, pos_w - tip_pos_w[steps, tips])
        nrm = np.einsum("nji,nj->ni", R, normal_w)
        return landing_summary(self.scene.patch, steps, tips, pts, nrm, self.dt)


def run_episode(
    scene: Scene,
    policy,
    grasp: GraspState,
    seed: int,
    spec: EpisodeSpec = EpisodeSpec(),
    data: mujoco.MjData | None = None,
    renderer=None,
) -> EpisodeResult:
    """One rollout of ``policy`` from ``grasp`` in ``scene`` (an :class:`Episode` driven to its end);
    deterministic for a given seed. ``renderer``: optional callable(model, data) -> image, called after the
    settle and after every recorded control step (for video)."""
    with muted_warnings():
        ep = Episode(scene, policy.spec, grasp, seed, spec, data)
        policy.reset(ep.policy_seed, ep.policy_grasp)
        frames = [renderer(ep.model, ep.data)] if renderer is not None else []
        while not ep.done:
            ep.step(policy.act(ep.obs))
            if renderer is not None and ep.termination != "unstable":
                frames.append(renderer(ep.model, ep.data))
        return ep.result(frames)


__all__ = [
    "Episode",
    "EpisodeResult",
    "EpisodeSpec",
    "GraspState",
    "Randomization",
    "check_policy",
    "muted_warnings",
    "per_sample_contacts",
    "run_episode",
]

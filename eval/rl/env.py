"""The Gymnasium environment: in-hand rotation on tipcast's own scene, grasp cache and episode loop.

One environment = one :class:`eval.sim.scene.Scene` (fingertip, object, hand palm up in its world) driven through
:class:`eval.sim.runner.Episode`, the same episode loop ``tipcast eval`` uses (terminations fell / displaced /
timeout / unstable, 20 Hz control, 500 Hz physics, PD-tracked joint targets). Per reset: a grasp from the
training grasp cache (cache seed 1, never the evaluation's 0), the evaluation's domain randomisation (mass,
friction, CoM, PD gains; drawn by the Episode from its seed) plus the object scale, and a hand orientation
from the curriculum bound (gravity turned in the hand frame, :mod:`eval.rl.curriculum`). Per step: random
pushes on the object, the action, the reward of :mod:`eval.rl.reward`.

- Action: 16 numbers in [-1, 1] (THE joint order): targets = cached grasp targets + ``action_scale`` * a (rad),
  or with a residual base, the base gait's targets + ``residual_scale`` * a; clipped to the joint ranges.
- Observation (Dict): ``policy`` (32, float32) = normalised joint positions and previous targets, the actor's
  proprioceptive frame (exactly what the exported policy gets from ``tipcast eval``); ``privileged`` (critic
  only; :data:`eval.rl.settings.PRIVILEGED_FIELDS`, in the training scene's world frame where the hand is
  fixed): object pose and velocity, gravity direction, object scale, mass, friction, CoM offset, push force.
- ``terminated``: fell, displaced or unstable; ``truncated``: the episode cap. ``info["terms"]``: the weighted
  reward terms; at the end ``info["episode"]``: return, length, turns about the task axis, success (>= 1 full
  turn), termination.
"""

from __future__ import annotations

import math

import gymnasium
import mujoco
import numpy as np

from ..errors import EvalError
from ..policies.residual import N_RESIDUAL_OBS, RESIDUAL_OBS, compose, composite_spec, load_base
from ..sim.episode import EpisodeSpec, GraspState, Randomization
from ..sim.interface import PolicySpec
from ..sim.objects import parse_object
from ..sim.quality import grasp_quality
from ..sim.runner import Episode, muted_warnings
from ..sim.scene import PhysicsSpec, Scene
from .curriculum import rotated_gravity, sample_rotation
from .reward import GqScale, regularisers, step_reward
from .settings import N_PRIVILEGED, EnvSettings

DROPS = ("fell", "displaced", "unstable")
TURN = 2.0 * math.pi


def training_grasps(settings: EnvSettings, physics: PhysicsSpec = PhysicsSpec()) -> list[GraspState]:
    """The training start states: the grasp cache of (fingertip, object) built with ``settings.cache_seed`` (1 by
    default; the evaluation uses 0), grasps stable at every checked tilt. Built once and read from the disk
    cache afterwards (``$TIPCAST_CACHE/grasps``). EvalError when none is stable."""
    from ..sim.episode import TASK_AXIS_H
    from ..sim.grasp_cache import grasp_set

    gs = grasp_set(
        settings.fingertip,
        parse_object(settings.object),
        settings.cache_tilts,
        physics,
        TASK_AXIS_H,
        n_candidates=settings.cache_candidates,
        seed=settings.cache_seed,
    )
    grasps = gs.stable_grasps()
    if not grasps:
        raise EvalError(f"no training grasp: {gs.summary_line()}; valid: more cache candidates or another object")
    return grasps


def policy_spec(settings: EnvSettings) -> tuple[PolicySpec, object, str]:
    """(the PolicySpec the episode runs under, the residual base policy or None, the base file's text)."""
    if settings.residual is None:
        return (
            PolicySpec(
                name="rl",
                obs_fields=RESIDUAL_OBS,
                action_mode="default_plus_scaled",
                action_scale=settings.action_scale,
            ),
            None,
            "",
        )
    base, text = load_base(settings.residual)
    return composite_spec(base.spec, "rl-residual"), base, text


def _quat_turn(q_now: np.ndarray, q_prev: np.ndarray, axis: np.ndarray) -> float:
    """Rotation (rad, signed) about unit ``axis`` from orientation q_prev to q_now (w x y z, one frame): the
    rotation vector of q_now * conj(q_prev) projected on the axis (as :func:`eval.sim.metrics.rotation_increments`)."""
    aw, ax, ay, az = q_now
    bw, bx, by, bz = q_prev[0], -q_prev[1], -q_prev[2], -q_prev[3]
    w = aw * bw - ax * bx - ay * by - az * bz
    vx = aw * bx + bw * ax + (ay * bz - az * by)
    vy = aw * by + bw * ay + (az * bx - ax * bz)
    vz = aw * bz + bw * az + (ax * by - ay * bx)
    if w < 0:
        w, vx, vy, vz = -w, -vx, -vy, -vz
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    scale = 2.0 * math.atan2(s, w) / s if s > 1e-12 else 2.0
    return scale * (vx * axis[0] + vy * axis[1] + vz * axis[2])


def spaces() -> tuple[gymnasium.spaces.Dict, gymnasium.spaces.Box]:
    """(observation space, action space) of one environment. The bounds are generous, not tight: normalised
    joints stay near [-1, 1]; privileged entries are SI values (m, m/s, rad/s, kg, N)."""
    obs = gymnasium.spaces.Dict(
        {
            "policy": gymnasium.spaces.Box(-10.0, 10.0, (N_RESIDUAL_OBS,), np.float32),
            "privileged": gymnasium.spaces.Box(-1e3, 1e3, (N_PRIVILEGED,), np.float32),
        }
    )
    return obs, gymnasium.spaces.Box(-1.0, 1.0, (16,), np.float32)


class RotationEnv(gymnasium.Env):
    """In-hand rotation about the hand's task axis (see the module doc). ``grasps``: start states (default:
    :func:`training_grasps`); ``max_angle_deg``: the curriculum's orientation bound (deg; 0 = palm up)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        settings: EnvSettings = EnvSettings(),
        grasps: list[GraspState] | None = None,
        max_angle_deg: float = 0.0,
        physics: PhysicsSpec = PhysicsSpec(),
    ):
        self.settings = settings
        self.scene = Scene.create(settings.fingertip, parse_object(settings.object), 0.0, physics)
        self.grasps = list(grasps) if grasps is not None else training_grasps(settings, physics)
        if not self.grasps:
            raise EvalError("RotationEnv needs at least one start grasp")
        self.pspec, self.base, self.base_text = policy_spec(settings)
        self.episode_spec = EpisodeSpec(
            cap_s=settings.cap_s,
            grasp_noise=settings.grasp_noise,
            randomization=Randomization() if settings.randomize else None,
        )
        self.observation_space, self.action_space = spaces()
        sc, m = self.scene, self.scene.model
        self.data = mujoco.MjData(m)
        self.max_angle_deg = float(max_angle_deg)
        self.weights = settings.reward
        self.gq_scale = GqScale(self.weights.gq_beta_ema, self.weights.gq_eps, self.weights.gq_m_star)
        self.axis_w = sc.R_wh @ self.episode_spec.axis_h  # the hand stays put: n_target is constant
        self._axis_w = self.axis_w.tolist()
        g = sc.obj_geom
        self._size0, self._rbound0, self._aabb0 = m.geom_size[g].copy(), float(m.geom_rbound[g]), m.geom_aabb[g].copy()
        self._scalable = sc.obj.shape in ("cylinder", "box", "sphere")
        self.episode: Episode | None = None
        self._gravity_w = [0.0, 0.0, -1.0]
        self._ipos0 = sc.nominal["ipos"].tolist()
        self._force = [0.0, 0.0, 0.0]  # push force on the object (N, world)
        #: mute MuJoCo's warning printer around each step (the Episode reads the warning counters); a caller that
        #: mutes it around many steps (:class:`eval.rl.vec.BatchEnv`) sets this False
        self.mute = True

    # ---------------------------------------------------------------- curriculum hook
    def set_max_angle(self, deg: float) -> None:
        """Set the orientation bound (deg, 0..180) used from the next reset on."""
        if not (0.0 <= float(deg) <= 180.0):
            raise EvalError(f"max_angle_deg = {deg}; valid: 0..180")
        self.max_angle_deg = float(deg)

    # ---------------------------------------------------------------- gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng, sc, m, s = self.np_random, self.scene, self.scene.model, self.settings
        gi = int(rng.integers(len(self.grasps)))
        rot = sample_rotation(rng, self.max_angle_deg)
        m.opt.gravity[:] = rotated_gravity(rot)
        self._gravity_w = (m.opt.gravity / np.linalg.norm(m.opt.gravity)).tolist()
        self.obj_scale = (
            1.0 + float(rng.uniform(-s.scale_jitter, s.scale_jitter)) if (s.randomize and self._scalable) else 1.0
        )
        self._apply_scale(self.obj_scale)
        with muted_warnings():
            self.episode = ep = Episode(
                sc,
                self.pspec,
                self.grasps[gi],
                int(rng.integers(0, 2**63 - 1)),
                self.episode_spec,
                self.data,
                record=False,
            )
        if self.base is not None:
            self.base.reset(ep.policy_seed, ep.policy_grasp)
        self._q_cache = np.asarray(self.grasps[gi].q, float)
        self._p0_w = ep.obj_pos
        self._prev_quat = ep.obj_quat
        b = sc.obj_body  # the episode's constants of the privileged observation (set by the Episode's reset)
        self._priv_const = [self.obj_scale, float(m.body_mass[b]), float(m.geom_friction[sc.obj_geom, 0])]
        self._priv_const += [x - y for x, y in zip(m.body_ipos[b].tolist(), self._ipos0)]
        self._push_k = s.push.scale * float(m.body_mass[b])  # N per unit draw
        self._force = [0.0, 0.0, 0.0]
        self._push_clock = 0.0
        self.turns = 0.0
        self.ep_return = 0.0
        self.ep_length = 0
        return self._obs(), {"grasp_index": gi, "max_angle_deg": self.max_angle_deg, "scale": self.obj_scale}

    def step(self, action):
        ep = self.episode
        if ep is None or ep.done:
            raise EvalError("step() before reset() or after the episode ended; call reset()")
        sc, d = self.scene, self.data
        a = np.asarray(action, float).reshape(16)
        self._push(ep.dt)
        d.xfrc_applied[sc.obj_body, :3] = self._force
        if self.mute:
            with muted_warnings():
                self._advance(ep, a)
        else:
            self._advance(ep, a)
        done, why = ep.done, ep.termination
        dropped = done and why in DROPS
        xm = d.xmat[sc.obj_body].copy()  # the object's rotation (world, row-major), for the reward and the observation
        if why == "unstable":  # the state is not trustworthy: no term but the drop penalty
            reward = -self.weights.drop_penalty
            info = {"terms": {"drop": reward, "total": reward}}
        else:
            terms = self._reward(dropped, xm)
            reward = terms.total
            info = {"terms": terms.to_dict()}
            quat = ep.obj_quat
            self.turns += _quat_turn(quat, self._prev_quat, self._axis_w) / TURN
            self._prev_quat = quat
        self.ep_return += reward
        self.ep_length += 1
        terminated, truncated = done and why != "timeout", done and why == "timeout"
        if done:
            info["episode"] = {
                "return": self.ep_return,
                "length": self.ep_length,
                "turns": self.turns,
                "success": bool(self.turns >= 1.0),
                "termination": why,
                "max_angle_deg": self.max_angle_deg,
            }
        return self._obs(xm), float(reward), bool(terminated), bool(truncated), info

    # ---------------------------------------------------------------- internals
    def _advance(self, ep: Episode, a: np.ndarray) -> None:
        """One control step with the action ``a`` clipped to [-1, 1] (a NaN stays: the Episode handles it), on
        the residual base's targets where there is one."""
        if self.base is not None:
            ep.step(compose(self.base.act(None), a, self.settings.residual_scale))
        else:
            ep.step(np.clip(a, -1.0, 1.0))

    def _apply_scale(self, k: float) -> None:
        """Object size = nominal * k (primitive shapes; bounding sphere and box follow)."""
        m, g = self.scene.model, self.scene.obj_geom
        m.geom_size[g] = self._size0 * k
        m.geom_rbound[g] = self._rbound0 * k
        m.geom_aabb[g] = self._aabb0 * k

    def _push(self, dt: float) -> None:
        """Advance the push force by one control step of ``dt`` s (decay and redraw every interval_s)."""
        p = self.settings.push
        if p.scale <= 0.0:
            return
        self._push_clock += dt
        while self._push_clock >= p.interval_s - 1e-12:
            self._push_clock -= p.interval_s
            self._force = [f * p.decay for f in self._force]  # Python floats: numpy's bits, off its SIMD kernels
            if self.np_random.random() < p.probability:
                k = self._push_k
                self._force = [k * f for f in self.np_random.normal(size=3).tolist()]

    def _reward(self, dropped: bool, xm: np.ndarray):
        """This step's :class:`eval.rl.reward.RewardTerms`; ``xm``: the object's rotation matrix (9, row-major)."""
        sc, d, ep = self.scene, self.data, self.episode
        vel = d.qvel[sc.obj_dofadr : sc.obj_dofadr + 6]
        omega_w = np.reshape(xm, (3, 3)) @ vel[3:]  # the free joint's angular velocity is in the body frame
        lam = 0.0
        if self.weights.gq:
            means, com = ep.last_contacts
            r = [np.subtract(p, com) for p in means if p is not None]
            # lambda_min(G G^T) does not depend on the frame the offsets are in (a rotation of all of them is a
            # similarity transform of G G^T), so the world-frame offsets give the hand frame's value
            lam = grasp_quality(np.array(r)) if len(r) > 2 else 0.0  # fewer than 3 contacts: 0 exactly
        reg = regularisers(
            vel[:3], d.qpos[sc.qadr], self._q_cache, d.actuator_force[sc.act_ids], d.qvel[sc.dofadr], ep.dt
        )
        return step_reward(self.weights, omega_w, self.axis_w, lam, self.gq_scale, reg, dropped)

    def _obs(self, xm: np.ndarray | None = None) -> dict:
        """Observations; the privileged part in the training scene's world frame, in which the hand is fixed
        (F_h up to the constant rotation R_wh; see PRIVILEGED_FIELDS). ``xm``: the object's rotation matrix where
        the caller has read it (else read here)."""
        ep, d, a = self.episode, self.data, self.scene.obj_dofadr
        if xm is None:
            xm = d.xmat[self.scene.obj_body]
        priv = np.concatenate(
            [
                np.subtract(ep.obj_pos, self._p0_w),
                xm[:6],
                d.qvel[a : a + 6],
                self._gravity_w,
                self._priv_const,
                self._force,
            ]
        ).astype(np.float32)
        if not np.isfinite(priv).all():  # only after an unstable step
            priv = np.nan_to_num(priv, posinf=1e3, neginf=-1e3)
        return {"policy": ep.obs[:N_RESIDUAL_OBS].astype(np.float32), "privileged": priv}


__all__ = ["RotationEnv", "policy_spec", "spaces", "training_grasps"]

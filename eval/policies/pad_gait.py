"""The built-in fixed policy: a periodic gait of the fingertip pads, one code path for every fingertip and object.

The policy is proprioceptive only. At ``reset`` it takes the episode's grasp joint targets ``g`` and, with its
own kinematic model of the Allegro hand (the embedded model, stock tips: only the tip frames matter, and they
are the same for every fingertip), computes for each finger k at ``g``: the pad point (the tip frame's palmar
point (12 mm, 0, 0), the centre of every fingertip's designed patch), its normal n_k (tip +x, F_h), the
tangential direction t_k = s n_k x a along which the object's surface moves when it turns about the policy's
task axis a in direction s, and the pad Jacobian J_k (F_h, m/rad). Each control step the pad is moved by

    dp_k(t) = r(t) (a_t,k sin(psi_k) t_k + a_r,k cos(psi_k) n_k) + d_r,k n_k,   psi_k = 2 pi f t + phase_k

(pressed in while it sweeps forward, released on the way back, with a static squeeze d_r), mapped to the
joints through the damped pseudo-inverse of J_k, around g, clipped to the joint ranges. ``r`` fades the sweep
in over ``ramp_s`` s. It never reads the object's pose, the contacts, its observation's content or which
fingertip is mounted, and has no object classifier and no object-specific gait.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from hand_models.kinematics import FINGERS, JOINT_NAMES, TIP_SITES, joint_ranges

from ..errors import EvalError
from ..sim.episode import TASK_AXIS_H

FORMAT = "tipcast-pad-gait"
FORMAT_VERSION = 1
PAD_TIP = np.array([0.012, 0.0, 0.0])  # m, tip frame
JOINT_RANGES = joint_ranges()
DAMPING = 1e-6  # m^2, of the pad Jacobians' pseudo-inverse


@dataclass(frozen=True)
class PadGait:
    """One pad gait (SI): ``frequency_hz`` (Hz); per finger (ff, mf, rf, th): ``phase`` (rad), tangential sweep
    amplitude ``a_t``, radial press amplitude ``a_r`` and static squeeze ``d_r`` (m, along the pad normal)."""

    frequency_hz: float
    phase: tuple
    a_t: tuple
    a_r: tuple
    d_r: tuple

    def __post_init__(self) -> None:
        for key in ("phase", "a_t", "a_r", "d_r"):
            v = getattr(self, key)
            if len(v) != 4:
                raise EvalError(f"pad gait field {key} has {len(v)} values; valid: 4 (ff, mf, rf, th)")
        vals = np.array([self.frequency_hz, *self.phase, *self.a_t, *self.a_r, *self.d_r], dtype=float)
        if not np.all(np.isfinite(vals)):
            raise EvalError("pad gait has non-finite values; valid: finite numbers (Hz, rad, m)")
        if not 0.0 < self.frequency_hz <= 10.0:
            raise EvalError(f"pad gait frequency_hz = {self.frequency_hz}; valid: above 0 up to 10 Hz")
        if max(abs(v) for v in (*self.a_t, *self.a_r, *self.d_r)) > 0.05:
            raise EvalError("pad gait amplitudes must be within 0.05 m")

    def to_dict(self) -> dict:
        return {
            "frequency_hz": self.frequency_hz,
            "phase_rad": list(self.phase),
            "a_t_m": list(self.a_t),
            "a_r_m": list(self.a_r),
            "d_r_m": list(self.d_r),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> PadGait:
        try:
            t = lambda k: tuple(_number(v, k) for v in d[k])  # noqa: E731
            return cls(_number(d["frequency_hz"], "frequency_hz"), t("phase_rad"), t("a_t_m"), t("a_r_m"), t("d_r_m"))
        except (KeyError, TypeError, ValueError) as exc:
            raise EvalError(
                f"pad gait is incomplete or not numeric ({exc.__class__.__name__}: {exc}); valid: "
                "frequency_hz, phase_rad, a_t_m, a_r_m, d_r_m (4 each)"
            ) from None


@functools.lru_cache(maxsize=1)
def _kinematic_model() -> mujoco.MjModel:
    """The policy's own kinematic model of the hand: the embedded Allegro with its stock tips."""
    from hand_models import builtin_spec

    return builtin_spec().compile()


def pad_frames(q: np.ndarray, task_axis_h: Sequence[float], direction: int = 1):
    """Per finger at joint positions ``q`` (16, rad): pad normal n (3), sweep direction t = direction * n x a
    (3, unit), and the damped pseudo-inverse of the pad Jacobian (4 x 3, rad/m), all in the hand frame F_h."""
    m = _kinematic_model()
    d = mujoco.MjData(m)
    jids = [m.joint(n).id for n in JOINT_NAMES]
    d.qpos[m.jnt_qposadr[jids]] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    palm = m.body("palm").id
    R_hw = d.xmat[palm].reshape(3, 3).T
    a = np.asarray(task_axis_h, float) / np.linalg.norm(task_axis_h)
    out = []
    J = np.zeros((3, m.nv))
    for k, site in enumerate(TIP_SITES):
        s = m.site(site).id
        r = d.site_xmat[s].reshape(3, 3)
        point = d.site_xpos[s] + r @ PAD_TIP
        mujoco.mj_jac(m, d, J, None, point, m.site_bodyid[s])
        Jk = R_hw @ J[:, m.jnt_dofadr[jids[4 * k : 4 * k + 4]]]
        n = R_hw @ r[:, 0]
        t = np.cross(n, a)
        t = direction * t / max(np.linalg.norm(t), 1e-9)
        out.append((n, t, Jk.T @ np.linalg.inv(Jk @ Jk.T + DAMPING * np.eye(3))))
    return out


_LOW, _HIGH = JOINT_RANGES[:, 0].copy(), JOINT_RANGES[:, 1].copy()  # joint limits (rad), THE joint order


class PadGaitPolicy:
    """The built-in fixed policy (eval Policy interface): proprioception in, 16 absolute joint targets (rad) out,
    at ``control_hz`` (20 Hz). ``gaits`` {direction: PadGait}; ``task_axis_h``: the axis (F_h) the gait turns
    the object about; ``direction`` +1 (right-handed about it) or -1."""

    def __init__(
        self,
        gaits: Mapping[int, PadGait],
        task_axis_h=TASK_AXIS_H,
        control_hz: float = 20.0,
        ramp_s: float = 1.0,
        direction: int = 1,
        meta: dict | None = None,
    ):
        from ..sim.interface import PolicySpec

        if direction not in (1, -1):
            raise EvalError(f"direction = {direction!r}; valid: +1 or -1")
        if direction not in gaits:
            raise EvalError(f"the policy file has no gait for direction {direction:+d}")
        axis = np.asarray(task_axis_h, float)
        if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
            raise EvalError(f"policy task_axis_h = {task_axis_h}; valid: three finite numbers, not all zero")
        self.gaits = dict(gaits)
        self.task_axis_h = tuple(float(v) for v in axis / np.linalg.norm(axis))
        self.control_hz = float(control_hz)
        self.ramp_s = float(ramp_s)
        self.direction = direction
        self.meta = dict(meta or {})
        self.spec = PolicySpec(
            name="builtin" if direction > 0 else "builtin (reverse)",
            control_hz=self.control_hz,
            obs_fields=("joint_pos", "step"),
            action_mode="absolute",
            joint_order=JOINT_NAMES,
        )
        self._step = 0
        self._g = np.zeros(16)
        self._n = self._t = np.zeros((4, 3))
        self._pinv = np.zeros((4, 4, 3))

    @property
    def gait(self) -> PadGait:
        """The gait of the current direction."""
        return self.gaits[self.direction]

    def hold_mode(self) -> PadGaitPolicy:
        """The same policy in its hold mode: the static squeeze ``d_r`` of every pad kept, the sweep amplitudes
        ``a_t`` and ``a_r`` zero, so its targets stay at grasp + squeeze (the perturbation tests' default hold,
        ``load_policy("builtin-hold")``). Named ``builtin (hold)``."""
        held = {k: PadGait(g.frequency_hz, g.phase, (0.0,) * 4, (0.0,) * 4, g.d_r) for k, g in self.gaits.items()}
        out = PadGaitPolicy(held, self.task_axis_h, self.control_hz, self.ramp_s, self.direction, self.meta)
        out.spec = replace(out.spec, name="builtin (hold)")
        return out

    def with_direction(self, direction: int) -> PadGaitPolicy:
        """The same policy turning the other way (its own gait for that direction)."""
        return PadGaitPolicy(self.gaits, self.task_axis_h, self.control_hz, self.ramp_s, direction, self.meta)

    def reset(self, seed: int = 0, q_grasp: np.ndarray | None = None) -> None:
        """Start a new episode around the grasp targets ``q_grasp`` (16, rad, THE joint order); ``seed`` unused."""
        self._step = 0
        q = np.zeros(16) if q_grasp is None else np.asarray(q_grasp, float).reshape(16)
        if not np.all(np.isfinite(q)):
            raise EvalError("pad gait: the grasp joint targets are not finite")
        self._g = np.clip(q, JOINT_RANGES[:, 0], JOINT_RANGES[:, 1])
        frames = pad_frames(self._g, self.task_axis_h, self.direction)
        self._n = np.array([n for n, _, _ in frames])  # (4, 3) pad normals, F_h
        self._t = np.array([t for _, t, _ in frames])  # (4, 3) sweep directions, F_h
        self._pinv = np.array([p for _, _, p in frames])  # (4, 4, 3) rad/m
        g = self.gait
        self._arrays = tuple(np.asarray(v, float) for v in (g.phase, g.a_t, g.a_r, g.d_r))

    def act(self, obs: np.ndarray | None = None) -> np.ndarray:
        """Joint position targets (rad, THE joint order, within the joint ranges) for the next control step."""
        t = self._step / self.control_hz
        self._step += 1
        ramp = min(1.0, t / self.ramp_s) if self.ramp_s > 0 else 1.0
        phase, a_t, a_r, d_r = self._arrays  # the gait's per-finger parameters as arrays (set at reset)
        psi = 2.0 * math.pi * self.gait.frequency_hz * t + phase
        sweep = (a_t * np.sin(psi))[:, None] * self._t + (a_r * np.cos(psi))[:, None] * self._n
        dp = ramp * sweep + d_r[:, None] * self._n  # (4, 3) pad displacements (m, F_h)
        dq = np.einsum("kij,kj->ki", self._pinv, dp).reshape(16)  # through each finger's damped pseudo-inverse
        return np.clip(self._g + dq, _LOW, _HIGH)


def policy_dict(
    gaits: Mapping[int, PadGait],
    provenance: dict,
    task_axis_h=TASK_AXIS_H,
    control_hz: float = 20.0,
    ramp_s: float = 1.0,
) -> dict:
    """The JSON-ready policy file content."""
    return {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "control_hz": control_hz,
        "ramp_s": ramp_s,
        "joint_order": list(JOINT_NAMES),
        "fingers": list(FINGERS),
        "task_axis_h": list(task_axis_h),
        "pad_point_tip_m": PAD_TIP.tolist(),
        "gaits": {f"{k:+d}": g.to_dict() for k, g in sorted(gaits.items())},
        "provenance": provenance,
    }


def _number(v, key: str) -> float:
    """A JSON number of a policy file as a float; TypeError naming ``key`` for anything else (a string, a bool)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise TypeError(f"{key} = {str(v)[:30]!r} is not a number")
    return float(v)


def policy_from_dict(d, where: str, direction: int = 1) -> PadGaitPolicy:
    """A :class:`PadGaitPolicy` from a policy file's content ``d`` (``where`` names the file in errors)."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise EvalError(f"policy file {where}: not a tipcast pad-gait file (format {FORMAT!r})")
    if d.get("version") != FORMAT_VERSION:
        raise EvalError(f"policy file {where}: version {d.get('version')!r}; valid: {FORMAT_VERSION}")
    try:
        if list(d["joint_order"]) != list(JOINT_NAMES):
            raise EvalError(f"joint order differs from {', '.join(JOINT_NAMES)}")
        gaits = {int(k): PadGait.from_dict(v) for k, v in dict(d["gaits"]).items()}
        hz, ramp = _number(d["control_hz"], "control_hz"), _number(d["ramp_s"], "ramp_s")
        if not (math.isfinite(hz) and 0 < hz <= 1000):
            raise EvalError(f"control_hz = {hz:g}; valid: above 0 up to 1000 Hz")
        if not (math.isfinite(ramp) and 0 <= ramp <= 60):
            raise EvalError(f"ramp_s = {ramp:g}; valid: 0 to 60 s")
        return PadGaitPolicy(
            gaits,
            tuple(_number(v, "task_axis_h") for v in d["task_axis_h"]),
            hz,
            ramp,
            direction,
            meta=d.get("provenance"),
        )
    except EvalError as exc:
        raise EvalError(f"policy file {where}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise EvalError(f"policy file {where}: missing or malformed field ({exc.__class__.__name__}: {exc})") from None

"""The policy interface: what a policy declares, what it sees, and how its actions become joint targets.

A policy gets proprioception only (joint positions, its own previous targets, optionally elapsed time and the
grasp it started from); never object state or contacts, so it cannot see which fingertip is mounted.
The runner (:mod:`eval.sim.runner`) owns physics and PD control.

Joint order: :data:`JOINT_NAMES` (ffj0..ffj3, mfj0..mfj3, rfj0..rfj3, thj0..thj3) unless the policy declares
another ``joint_order`` (a permutation of the same 16 names); observations and actions then use that order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol, runtime_checkable

import numpy as np

from hand_models.kinematics import JOINT_NAMES

from ..errors import EvalError

# Observation fields, each a block of the per-frame observation vector, in the order the policy lists them.
OBS_FIELDS = {
    "joint_pos": 16,  # measured joint positions (rad)
    "joint_pos_normalised": 16,  # joint positions mapped to [-1, 1] over each joint's range
    "prev_targets": 16,  # the joint targets of the previous control step (rad)
    "prev_targets_normalised": 16,  # the same, mapped to [-1, 1]
    "grasp_q": 16,  # joint positions of the initial grasp of this episode (rad, constant)
    "time": 1,  # elapsed episode time (s)
    "step": 1,  # control-step index (0, 1, ...)
}
ACTION_MODES = ("absolute", "delta", "default_plus_scaled")


@dataclass(frozen=True)
class PolicySpec:
    """What a policy declares.

    - ``control_hz``: policy rate (Hz); the runner uses round(1 / (control_hz * timestep)) physics substeps.
    - ``obs_fields``: the blocks of one observation frame (keys of :data:`OBS_FIELDS`), in order.
    - ``history``: number of frames stacked, oldest first; ``obs`` is flat, shape (history * frame_dim,).
      Before the first step the history is filled with copies of the first frame.
    - ``action_mode``: ``"absolute"`` target = a (rad); ``"delta"`` target = previous target + action_scale * a
      (HORA); ``"default_plus_scaled"`` target = grasp_q + action_scale * a (Playground LEAP). Targets are then
      clipped to the joint ranges.
    - ``joint_order``: order of the 16 joints in observations and actions.
    """

    name: str
    control_hz: float = 20.0
    obs_fields: tuple[str, ...] = ("joint_pos_normalised", "prev_targets_normalised")
    history: int = 1
    action_mode: str = "absolute"
    action_scale: float = 1.0
    joint_order: tuple[str, ...] = JOINT_NAMES

    def __post_init__(self):
        for f in self.obs_fields:
            if f not in OBS_FIELDS:
                raise EvalError(f"policy {self.name!r}: obs field {f!r} unknown; valid: {', '.join(OBS_FIELDS)}")
        if self.action_mode not in ACTION_MODES:
            raise EvalError(
                f"policy {self.name!r}: action_mode = {self.action_mode!r}; valid: {', '.join(ACTION_MODES)}"
            )
        if not (1 <= int(self.history) <= 1000):
            raise EvalError(f"policy {self.name!r}: history = {self.history}; valid: 1..1000")
        if not (0.5 <= self.control_hz <= 500):
            raise EvalError(f"policy {self.name!r}: control_hz = {self.control_hz}; valid: 0.5..500 Hz")
        if sorted(self.joint_order) != sorted(JOINT_NAMES):
            raise EvalError(f"policy {self.name!r}: joint_order must be a permutation of {', '.join(JOINT_NAMES)}")

    @property
    def frame_dim(self) -> int:
        """Length of one observation frame."""
        return sum(OBS_FIELDS[f] for f in self.obs_fields)

    @property
    def n_obs(self) -> int:
        """Length of the flat observation vector given to ``act``."""
        return self.frame_dim * self.history

    @property
    def n_act(self) -> int:
        """Length of the action vector ``act`` must return (always 16)."""
        return 16

    @cached_property
    def perm(self) -> np.ndarray:
        """Index array: policy-order vector v_p relates to runner order v_r by v_p = v_r[perm]."""
        return np.array([JOINT_NAMES.index(n) for n in self.joint_order])

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "control_hz": self.control_hz,
            "obs_fields": list(self.obs_fields),
            "history": self.history,
            "action_mode": self.action_mode,
            "action_scale": self.action_scale,
            "joint_order": list(self.joint_order),
        }


@runtime_checkable
class Policy(Protocol):
    """A policy: ``spec``, ``reset(seed, q_grasp)`` at the start of each episode, ``act(obs)`` each control step.

    ``q_grasp`` is the episode's initial joint configuration (16, rad, in the policy's joint order); ``obs`` is
    a float64 array of shape (spec.n_obs,); ``act`` returns an array of shape (16,) (or (1, 16)).
    """

    spec: PolicySpec

    def reset(self, seed: int, q_grasp: np.ndarray) -> None: ...

    def act(self, obs: np.ndarray) -> np.ndarray: ...


class HoldPolicy:
    """Fallback policy that holds the initial grasp (absolute targets = grasp q). Rotates nothing on purpose."""

    def __init__(self, name: str = "hold"):
        self.spec = PolicySpec(name=name, obs_fields=("grasp_q",), action_mode="absolute")
        self._q = np.zeros(16)

    def reset(self, seed: int, q_grasp: np.ndarray) -> None:
        self._q = np.asarray(q_grasp, float).copy()

    def act(self, obs: np.ndarray) -> np.ndarray:
        return obs[:16].copy()


class ZeroPolicy:
    """Zero action in ``default_plus_scaled`` mode: targets stay at the grasp (a shape-checking placeholder)."""

    def __init__(self, name: str = "zero"):
        self.spec = PolicySpec(name=name, action_mode="default_plus_scaled", action_scale=0.0)

    def reset(self, seed: int, q_grasp: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(16)


@dataclass
class ObsBuilder:
    """Builds the flat observation of a policy from runner-order proprioception (rad, s)."""

    spec: PolicySpec
    q_low: np.ndarray  # joint lower limits (rad), runner order
    q_high: np.ndarray  # joint upper limits (rad), runner order
    q_grasp: np.ndarray  # episode's initial joint positions (rad), runner order
    _frames: list = field(default_factory=list)

    def _norm(self, q: np.ndarray) -> np.ndarray:
        """Joint values mapped to [-1, 1] over each joint's range."""
        return 2.0 * (q - self.q_low) / (self.q_high - self.q_low) - 1.0

    def frame(self, q, prev_targets, t: float, step: int) -> np.ndarray:
        """One frame from runner-order joint positions and previous targets (rad)."""
        perm = self.spec.perm
        q, prev = np.asarray(q, float), np.asarray(prev_targets, float)
        blocks = {
            "joint_pos": lambda: q[perm],
            "joint_pos_normalised": lambda: self._norm(q)[perm],
            "prev_targets": lambda: prev[perm],
            "prev_targets_normalised": lambda: self._norm(prev)[perm],
            "grasp_q": lambda: np.asarray(self.q_grasp, float)[perm],
            "time": lambda: np.array([float(t)]),
            "step": lambda: np.array([float(step)]),
        }
        return np.concatenate([blocks[f]() for f in self.spec.obs_fields])

    def __call__(self, q, prev_targets, t, step) -> np.ndarray:
        fr = self.frame(q, prev_targets, t, step)
        if self.spec.history == 1:
            return fr
        if not self._frames:
            self._frames = [fr] * self.spec.history
        else:
            self._frames = self._frames[1:] + [fr]
        return np.concatenate(self._frames)


class TargetMap:
    """:func:`action_to_targets` for one policy spec, grasp and joint range: ``map(action, prev_targets)`` takes a
    policy-order action (16) and the runner-order previous targets (rad) and gives the runner-order targets (rad),
    clipped to the joint ranges (``np.clip``: a NaN stays)."""

    def __init__(self, spec: PolicySpec, q_grasp, q_low, q_high):
        self.mode, self.k = spec.action_mode, float(spec.action_scale)
        self._inv = np.argsort(spec.perm)  # runner joint j takes policy entry inv[j]
        self._grasp = np.asarray(q_grasp, float).reshape(16)
        self._low, self._high = np.asarray(q_low, float), np.asarray(q_high, float)

    def __call__(self, action, prev_targets) -> np.ndarray:
        a = np.asarray(action, float).reshape(16)[self._inv]
        if self.mode == "absolute":
            tgt = a
        else:
            base = np.asarray(prev_targets, float) if self.mode == "delta" else self._grasp
            tgt = base + self.k * a
        return np.clip(tgt, self._low, self._high)


def action_to_targets(
    spec: PolicySpec,
    action: np.ndarray,
    prev_targets: np.ndarray,
    q_grasp: np.ndarray,
    q_low: np.ndarray,
    q_high: np.ndarray,
) -> np.ndarray:
    """Runner-order joint targets (rad, clipped to the joint ranges) from a policy-order action (:class:`TargetMap`)."""
    return TargetMap(spec, q_grasp, q_low, q_high)(action, prev_targets)


def check_policy(policy) -> PolicySpec:
    """Refuse a policy whose interface or shapes do not match, before any episode runs (raises EvalError).

    Calls ``reset`` and one ``act`` on a zero observation of shape (spec.n_obs,) and checks the action shape.
    """
    spec = getattr(policy, "spec", None)
    if not isinstance(spec, PolicySpec):
        raise EvalError(f"policy {policy!r} has no PolicySpec 'spec' attribute")
    for meth in ("reset", "act"):
        if not callable(getattr(policy, meth, None)):
            raise EvalError(f"policy {spec.name!r} has no {meth}() method")
    expected_in = getattr(policy, "input_dim", None)
    if expected_in is not None and int(expected_in) != spec.n_obs:
        raise EvalError(
            f"policy {spec.name!r}: network input size {expected_in} does not match the declared "
            f"observation ({spec.n_obs} = {spec.history} x {spec.frame_dim} from {', '.join(spec.obs_fields)})"
        )
    expected_out = getattr(policy, "output_dim", None)
    if expected_out is not None and int(expected_out) != 16:
        raise EvalError(f"policy {spec.name!r}: network output size {expected_out} does not match the 16 joint targets")
    try:
        policy.reset(0, np.zeros(16))
        out = np.asarray(policy.act(np.zeros(spec.n_obs)), float)
    except EvalError:
        raise
    except Exception as exc:  # noqa: BLE001 - report any failure of a foreign policy as one line
        raise EvalError(
            f"policy {spec.name!r} failed on an observation of shape ({spec.n_obs},): "
            f"{type(exc).__name__}: {exc}".replace("\n", " ")
        ) from None
    if out.size != 16:
        raise EvalError(f"policy {spec.name!r}: action shape {out.shape} does not match the 16 joint targets")
    if not np.isfinite(out).all():
        raise EvalError(
            f"policy {spec.name!r} gives non-finite actions (NaN or inf) on a zero observation; "
            "valid: a policy with finite weights"
        )
    return spec

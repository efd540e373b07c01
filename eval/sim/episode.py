"""What one episode is: its initial grasp, its randomisation and its task and termination settings (SI units).

Frames: hand frame F_h (the ``palm`` body; palm normal +x, fingers along +z). Used by the runner
(:mod:`eval.sim.runner`), the grid, the tuner and the RL environment alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EvalError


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
    def from_list(cls, v) -> GraspState:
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
        return {
            "mass": u(self.mass),
            "friction": u(self.friction),
            "com_offset": None
            if self.com_offset is None
            else rng.uniform(-self.com_offset, self.com_offset, 3).tolist(),
            "kp": u(self.kp),
            "kd": u(self.kd),
        }


#: The default task axis in the hand frame F_h: -y, across the finger row (perpendicular to every finger's
#: flexion plane). Turning right-handedly about it (direction +1), the top of an object lying on the upturned
#: palm rolls toward the fingertips.
TASK_AXIS_H = (0.0, -1.0, 0.0)

#: Largest object rotation (rad) between two control steps that is still measured unambiguously: the
#: increment is read from R_now R_prev^T, so rotations approaching pi per step would alias. Above this the
#: episode ends as "unstable" (at 20 Hz: 31 rad/s, far beyond any manipulation).
MAX_STEP_ROTATION = 0.5 * math.pi


@dataclass(frozen=True)
class EpisodeSpec:
    """Task and termination settings (SI). ``task_axis_h``: task axis a in F_h (default :data:`TASK_AXIS_H`, -y);
    ``direction``: +1 / -1 (sign s of the paper's n_target = s R_wh a); ``cap_s``: episode cap (s);
    ``settle_s``: time the grasp is held before the policy starts (not counted); ``grasp_noise``: joint noise
    half-range (rad) added to the initial grasp. Termination: ``fall_depth`` (m below the reset height),
    ``max_displacement`` (m from the reset position); instability: object speed above ``max_speed`` (m/s) or
    ``max_ang_speed`` (rad/s), hand-object penetration beyond ``max_penetration`` (m), a rotation above
    :data:`MAX_STEP_ROTATION` within one control step, MuJoCo warnings or a non-finite state."""

    cap_s: float = 35.0
    task_axis_h: tuple[float, float, float] = TASK_AXIS_H
    direction: int = 1
    fall_depth: float = 0.05
    max_displacement: float = 0.08
    max_speed: float = 5.0  # m/s
    max_ang_speed: float = 30.0  # rad/s
    max_penetration: float = 0.01  # m
    settle_s: float = 0.3
    grasp_noise: float = 0.0
    randomization: Randomization | None = None

    def __post_init__(self):
        if not (0.05 <= self.cap_s <= 3600):
            raise EvalError(f"cap_s = {self.cap_s} s; valid: [0.05, 3600]")
        if self.direction not in (1, -1):
            raise EvalError(f"direction = {self.direction}; valid: +1, -1")
        a = np.asarray(self.task_axis_h, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-9:
            raise EvalError(f"task_axis_h = {self.task_axis_h}; valid: three finite numbers, not all zero (hand frame)")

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

    @classmethod
    def from_dict(cls, d: dict) -> EpisodeSpec:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        rnd = d.pop("randomization", None)
        d["task_axis_h"] = tuple(d["task_axis_h"])
        return cls(
            **d,
            randomization=None
            if rnd is None
            else Randomization(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in rnd.items()}),
        )

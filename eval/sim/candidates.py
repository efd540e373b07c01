"""Start-grasp candidates shared by every fingertip: diverse perturbations of the canonical claw (hand frame F_h).

A candidate is where the object is put and how the hand closes on it, before any fingertip touches it: the
joint targets the hand closes to (16, rad), the opened joints the closing starts from (16, rad), and the
object's position (m) and orientation (w x y z) in F_h. It depends on the hand's kinematics, the object and
the task axis (the claw of :mod:`eval.sim.canonical`), never on the mounted fingertip: candidate c is the same
start on every tip, so the episodes of two tips that start from candidate c are *paired*.

Candidate 0 is the canonical grasp itself; candidate c >= 1 is seeded by (seed, c) alone, so a set of n
candidates is the first n of any larger set with the same seed and settings. Perturbations:

- joint targets: U(-joint_noise, joint_noise) rad per joint;
- roll of the object about its own axis: U(0, 2 pi) (a box keeps a face on the palm: k 90 deg + U(-box_spin,
  box_spin));
- axial offset along the task axis: U(-1, 1) x axial_fraction x the object's half extent along it;
- offset across the axis, toward the fingers: U(-pos_noise, pos_noise) m;
- yaw of the object's axis in the palm plane (about the palm normal): U(-yaw_deg, yaw_deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EvalError
from .canonical import FLEXION, cached_claw_pose, canonical_grasp, task_frame
from .episode import TASK_AXIS_H
from .frames import axis_angle, mat_to_quat, quat_to_mat


@dataclass(frozen=True)
class CandidateSettings:
    """Perturbation ranges (see the module doc): joint noise (rad), finger opening before closing (rad), offset
    across the axis (m), axial offset as a fraction of the object's half extent along the axis (-), yaw of the
    axis (deg), box spin about its own axis besides the quarter turns (rad)."""

    joint_noise: float = 0.08
    open_by: float = 0.3
    pos_noise: float = 0.003
    axial_fraction: float = 0.2
    yaw_deg: float = 5.0
    box_spin: float = 0.15

    def __post_init__(self):
        for name, lo, hi in (
            ("joint_noise", 0.0, 0.5),
            ("open_by", 0.0, 1.0),
            ("pos_noise", 0.0, 0.02),
            ("axial_fraction", 0.0, 1.0),
            ("yaw_deg", 0.0, 30.0),
            ("box_spin", 0.0, 0.8),
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise EvalError(f"candidate {name} = {v!r}; valid: {lo} to {hi}")

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class Candidate:
    """One start: ``index`` in its set, closing targets ``q_t`` and opened joints ``q_open`` (16 each, rad, THE
    joint order), the object's position ``obj_pos`` (m) and orientation ``obj_quat`` (w x y z), both F_h."""

    index: int
    q_t: tuple[float, ...]
    q_open: tuple[float, ...]
    obj_pos: tuple[float, ...]
    obj_quat: tuple[float, ...]


def extent_along(obj) -> float:
    """Half extent (m) of the object along its own axis (the task axis once placed)."""
    if obj.shape == "sphere":
        return float(obj.size[0])
    if obj.shape == "box":
        return float(obj.size[2])
    return float(obj.half_height)


def candidates(
    scene, n: int, seed: int = 0, settings: CandidateSettings = CandidateSettings(), task_axis_h=TASK_AXIS_H
) -> list[Candidate]:
    """The first ``n`` candidates of (the scene's object, ``seed``, ``settings``); the scene's fingertip plays no
    part (the claw is solved on the embedded hand, :func:`eval.sim.canonical.cached_claw_pose`)."""
    canon = canonical_grasp(scene, task_axis_h)
    engaged = cached_claw_pose(scene, task_axis_h).engaged
    flex = [j for j in FLEXION if engaged[j // 4]]
    a, u1, u2 = task_frame(task_axis_h)
    p_can, r_can = np.asarray(canon.obj_pos, float), quat_to_mat(np.asarray(canon.obj_quat, float))
    q_can = np.asarray(canon.ctrl, float)
    s = settings
    axial = s.axial_fraction * extent_along(scene.obj)
    out = []
    for c in range(n):
        rng = np.random.default_rng([int(seed), c])
        if c == 0:
            dq, spin, d_ax, d_across, yaw = np.zeros(16), 0.0, 0.0, 0.0, 0.0
        else:
            dq = rng.uniform(-s.joint_noise, s.joint_noise, 16)
            if scene.obj.shape == "box":
                spin = 0.5 * math.pi * int(rng.integers(0, 4)) + rng.uniform(-s.box_spin, s.box_spin)
            else:
                spin = rng.uniform(0.0, 2.0 * math.pi)
            d_ax = rng.uniform(-axial, axial)
            d_across = rng.uniform(-s.pos_noise, s.pos_noise)
            yaw = math.radians(rng.uniform(-s.yaw_deg, s.yaw_deg))
        q_t = np.clip(q_can + dq, scene.q_low, scene.q_high)
        q_open = q_t.copy()
        q_open[flex] -= s.open_by
        q_open = np.clip(q_open, scene.q_low, scene.q_high)
        pos = p_can + d_ax * a + d_across * u2
        rot = axis_angle(u1, yaw) @ axis_angle(a, spin) @ r_can
        out.append(
            Candidate(
                c, tuple(q_t.tolist()), tuple(q_open.tolist()), tuple(pos.tolist()), tuple(mat_to_quat(rot).tolist())
            )
        )
    return out

"""tipcast's built-in fixed in-hand rotation policy: a tuned periodic finger gait for the embedded Allegro hand.

The policy is proprioceptive only: it keeps its own clock and oscillates around the episode's grasp joint
targets (open loop beyond that); it never sees the object pose or contacts. It outputs 16 joint position targets (rad) in THE joint order
``ffj0..ffj3, mfj0..mfj3, rfj0..rfj3, thj0..thj3`` at the control rate (20 Hz), clipped to the joint ranges:

    target_j(t) = clip(g_j + ramp(t) * (offset_j + amp_j * sin(2 pi f t + finger_phase_k(j) + joint_phase_j)))

``g`` is the episode's grasp (the joint targets the grasp was closed with, given to ``reset``; default the
canonical grasp ``q0`` the gait was designed around), ``ramp`` fades the gait in over ``ramp_s`` seconds.
One parameter set per rotation direction (+1 = right-handed about the task axis, the palm normal +x of the hand frame F_h;
-1 = the opposite), because running a gait backwards does not reliably reverse the object's rotation.
The parameters are frozen in ``builtin_gait.json`` (produced by ``tipcast policy tune --seed 0``).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Optional, Sequence

import numpy as np

from eval import EvalError

JOINT_NAMES = tuple(f"{f}j{i}" for f in ("ff", "mf", "rf", "th") for i in range(4))
# Allegro V4 joint ranges (rad), THE joint order; equal to Menagerie's wonik_allegro/right_hand.xml.
JOINT_RANGES = np.array([[-0.47, 0.47], [-0.196, 1.61], [-0.174, 1.709], [-0.227, 1.618]] * 3
                        + [[0.263, 1.396], [-0.105, 1.163], [-0.189, 1.644], [-0.162, 1.719]])
# Canonical grasp (rad), THE joint order (names.md).
Q0 = np.array([-0.147, 0.715, 1.552, 1.044, 0.108, 0.397, 1.459, 1.092, 0.266, 0.570, 1.495, 1.061,
               0.858, 1.078, 1.240, 1.234])
DEFAULT_PATH = Path(__file__).with_name("builtin_gait.json")
FORMAT_VERSION = 1
N_PARAMS = 1 + 4 + 3 * 16  # frequency, finger phases, per-joint (offset, amplitude, phase)


@dataclass(frozen=True)
class Gait:
    """One periodic gait. Units: frequency_hz in Hz, offsets/amplitudes in rad, phases in rad."""

    frequency_hz: float
    finger_phase: tuple  # 4 values (ff, mf, rf, th)
    offset: tuple  # 16 values
    amplitude: tuple  # 16 values
    joint_phase: tuple  # 16 values

    @classmethod
    def from_vector(cls, x: Sequence[float]) -> "Gait":
        """Gait from the physical parameter vector [f, finger_phase(4), offset(16), amplitude(16), joint_phase(16)]."""
        x = [float(v) for v in x]
        if len(x) != N_PARAMS:
            raise EvalError(f"gait parameter vector has {len(x)} values; expected {N_PARAMS}")
        return cls(x[0], tuple(x[1:5]), tuple(x[5:21]), tuple(x[21:37]), tuple(x[37:53]))

    def to_vector(self) -> np.ndarray:
        return np.array([self.frequency_hz, *self.finger_phase, *self.offset, *self.amplitude, *self.joint_phase])

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "finger_phase_rad": list(self.finger_phase),
                "offset_rad": list(self.offset), "amplitude_rad": list(self.amplitude),
                "joint_phase_rad": list(self.joint_phase)}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Gait":
        return cls(float(d["frequency_hz"]), tuple(map(float, d["finger_phase_rad"])),
                   tuple(map(float, d["offset_rad"])), tuple(map(float, d["amplitude_rad"])),
                   tuple(map(float, d["joint_phase_rad"])))


def gait_targets(gait: Gait, t: float, q_grasp: np.ndarray = Q0, ramp_s: float = 1.0,
                 ranges: np.ndarray = JOINT_RANGES) -> np.ndarray:
    """Joint targets (rad, THE joint order) of ``gait`` at time ``t`` (s since the policy's reset), around the
    episode's grasp targets ``q_grasp`` (rad): q_grasp + r(t) (offset + amplitude sin(2 pi f t + phases)),
    where r ramps from 0 to 1 over ``ramp_s`` seconds; clipped to ``ranges`` (16 x 2, rad)."""
    finger = np.repeat(np.asarray(gait.finger_phase), 4)
    ramp = min(1.0, max(0.0, t / ramp_s)) if ramp_s > 0 else 1.0
    phase = 2.0 * np.pi * gait.frequency_hz * t + finger + np.asarray(gait.joint_phase)
    q = np.asarray(q_grasp, dtype=float) + ramp * (np.asarray(gait.offset) + np.asarray(gait.amplitude) * np.sin(phase))
    return np.clip(q, ranges[:, 0], ranges[:, 1])


class GaitPolicy:
    """The built-in fixed policy (eval Policy interface): proprioception in, 16 joint targets (rad) out.

    ``spec``: absolute joint targets at ``control_hz`` (20 Hz), observation = joint positions + control-step
    index. The policy keeps its own clock (control steps since ``reset`` / control_hz) and oscillates around
    ``reset``'s ``q_grasp`` (the episode's grasp joint targets); it never uses object state or contacts.
    ``direction`` +1 rotates the object right-handedly about the task axis (palm normal, +x of F_h), -1 reverses.
    """

    def __init__(self, gaits: Mapping[int, Gait], q0: np.ndarray = Q0, control_hz: float = 20.0,
                 ramp_s: float = 1.0, direction: int = 1, ranges: np.ndarray = JOINT_RANGES,
                 meta: Optional[dict] = None):
        from eval.policy import PolicySpec

        if direction not in (1, -1):
            raise EvalError(f"direction = {direction!r}; valid: +1 or -1")
        if direction not in gaits:
            raise EvalError(f"the policy file has no gait for direction {direction:+d}")
        self.gaits = dict(gaits)
        self.q0 = np.asarray(q0, dtype=float)
        self.control_hz = float(control_hz)
        self.ramp_s = float(ramp_s)
        self.direction = direction
        self.ranges = np.asarray(ranges, dtype=float)
        self.meta = dict(meta or {})
        self.spec = PolicySpec(name="builtin" if direction > 0 else "builtin (reverse)", control_hz=self.control_hz,
                               obs_fields=("joint_pos", "step"), action_mode="absolute", joint_order=JOINT_NAMES)
        self._step = 0
        self._q_start = self.q0.copy()

    @property
    def gait(self) -> Gait:
        return self.gaits[self.direction]

    def with_direction(self, direction: int) -> "GaitPolicy":
        """The same policy rotating in ``direction`` (+1 / -1)."""
        return GaitPolicy(self.gaits, self.q0, self.control_hz, self.ramp_s, direction, self.ranges, self.meta)

    def reset(self, seed: int = 0, q_grasp: Optional[np.ndarray] = None) -> None:
        """Start a new episode: clock to 0, gait centred on ``q_grasp`` (16 grasp joint targets, rad, THE joint
        order; None or all zeros = q0). ``seed`` is unused (the policy is deterministic)."""
        self._step = 0
        q = self.q0 if q_grasp is None else np.asarray(q_grasp, dtype=float).reshape(16)
        if not np.all(np.isfinite(q)) or np.allclose(q, 0.0):
            q = self.q0
        self._q_start = np.clip(q, self.ranges[:, 0], self.ranges[:, 1])

    def act(self, obs: Optional[np.ndarray] = None) -> np.ndarray:
        """Joint position targets (rad, THE joint order, within the joint ranges) for the next control step."""
        t = self._step / self.control_hz
        self._step += 1
        return gait_targets(self.gait, t, self._q_start, self.ramp_s, self.ranges)


def policy_dict(gaits: Mapping[int, Gait], provenance: dict, q0: np.ndarray = Q0, control_hz: float = 20.0,
                ramp_s: float = 1.0) -> dict:
    """The JSON-ready policy file content."""
    return {"format": "tipcast-builtin-gait", "version": FORMAT_VERSION, "control_hz": control_hz,
            "ramp_s": ramp_s, "joint_order": list(JOINT_NAMES), "q0_rad": [float(v) for v in q0],
            "joint_ranges_rad": JOINT_RANGES.tolist(),
            "gaits": {f"{k:+d}": g.to_dict() for k, g in sorted(gaits.items())}, "provenance": provenance}


def load(path: Optional[Path] = None, direction: int = 1) -> GaitPolicy:
    """Load the frozen built-in policy (default: the shipped ``builtin_gait.json``)."""
    path = Path(path) if path is not None else DEFAULT_PATH
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise EvalError(f"policy file {path}: cannot read ({exc.__class__.__name__})") from None
    if d.get("format") != "tipcast-builtin-gait" or d.get("version") != FORMAT_VERSION:
        raise EvalError(f"policy file {path}: not a tipcast builtin gait v{FORMAT_VERSION}")
    if list(d["joint_order"]) != list(JOINT_NAMES):
        raise EvalError(f"policy file {path}: joint order differs from {JOINT_NAMES}")
    gaits = {int(k): Gait.from_dict(v) for k, v in d["gaits"].items()}
    return GaitPolicy(gaits, np.array(d["q0_rad"]), d["control_hz"], d["ramp_s"], direction,
                      np.array(d["joint_ranges_rad"]), meta=d.get("provenance"))

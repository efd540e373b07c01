"""tipcast's built-in fixed in-hand rotation policy: a tuned periodic finger gait for the embedded Allegro hand.

The policy is proprioceptive only: it keeps its own clock and oscillates around the episode's grasp joint
targets; the only feedback is its measured joint positions (joint_pos); it never sees the object pose or contacts.
It outputs 16 joint position targets (rad) in THE joint order ``ffj0..ffj3, mfj0..mfj3, rfj0..rfj3, thj0..thj3`` at
the control rate (20 Hz), clipped to the joint ranges:

    phi_k(t)    = 2 pi f t + finger_phase_k(j)
    desired_j   = clip(g_j + ramp(t) * (offset_j + amp_j sin(phi_k + joint_phase_j) + amp2_j sin(2 phi_k + phase2_j)))
    target_j(t) = clip(q_j + s_j (desired_j - q_j))      (q = measured joint positions; s = stiffness scale)

``s_j`` < 1 lowers the joint's effective PD stiffness to s_j kp (the gait yields more to the object); s = 1 (and
no second harmonic) is the plain position gait of format version 1.

Object-aware gaits: a file may hold extra gaits per direction for some objects (``object_gaits``; the shipped
file: the cuboid, direction +1 = the +1 gait plus the corner reflex of :func:`reflex_push`, added to the
target after the fade-in from the previous target and the measured joints) and a proprioceptive classifier:
at the first control step
the policy compares the grasp deflection ``q - g`` (measured joint positions minus the grasp targets after
the grasp has settled) with references recorded on the stock fingertip (1-nearest-neighbour) and runs the
identified object's gait (the default gait when that object has none) for the episode. This is the
proprioceptive object identification an RL student does implicitly from its history.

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
FORMAT_VERSION = 2
READS_VERSIONS = (1, 2)
N_PARAMS = 1 + 4 + 3 * 16  # frequency, finger phases, per-joint (offset, amplitude, phase)


@dataclass(frozen=True)
class Gait:
    """One periodic gait. Units: frequency_hz in Hz, offsets/amplitudes in rad, phases in rad; stiffness: scale
    of the PD stiffness (-), empty = 1 (pure position control); harmonic2: empty = none."""

    frequency_hz: float
    finger_phase: tuple  # 4 values (ff, mf, rf, th)
    offset: tuple  # 16 values
    amplitude: tuple  # 16 values
    joint_phase: tuple  # 16 values
    harmonic2_amplitude: tuple = ()  # 16 values or empty
    harmonic2_phase: tuple = ()  # 16 values or empty
    stiffness: tuple = ()  # 16 values in (0, 1] or empty
    reflex_gain: float = 0.0  # corner reflex (m of tangential push per m of radial error); 0 = off
    reflex_threshold: float = 0.0  # m of radial tracking error before the reflex acts
    reflex_radial: tuple = ()  # 16 values: per finger, d(radial tip displacement)/dq at q0 (m/rad)
    reflex_tangential: tuple = ()  # 16 values: per finger, joint change per m of tangential tip motion (rad/m)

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
        d = {"frequency_hz": self.frequency_hz, "finger_phase_rad": list(self.finger_phase),
             "offset_rad": list(self.offset), "amplitude_rad": list(self.amplitude),
             "joint_phase_rad": list(self.joint_phase)}
        if self.harmonic2_amplitude:
            d["harmonic2_amplitude_rad"] = list(self.harmonic2_amplitude)
            d["harmonic2_phase_rad"] = list(self.harmonic2_phase)
        if self.stiffness:
            d["stiffness_scale"] = list(self.stiffness)
        if self.reflex_gain:
            d["reflex"] = {"gain": self.reflex_gain, "threshold_m": self.reflex_threshold,
                           "radial_m_per_rad": list(self.reflex_radial),
                           "tangential_rad_per_m": list(self.reflex_tangential)}
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "Gait":
        f = lambda key: tuple(map(float, d.get(key, ())))  # noqa: E731
        r = d.get("reflex") or {}
        g = cls(float(d["frequency_hz"]), f("finger_phase_rad"), f("offset_rad"), f("amplitude_rad"),
                f("joint_phase_rad"), f("harmonic2_amplitude_rad"), f("harmonic2_phase_rad"), f("stiffness_scale"),
                float(r.get("gain", 0.0)), float(r.get("threshold_m", 0.0)),
                tuple(map(float, r.get("radial_m_per_rad", ()))), tuple(map(float, r.get("tangential_rad_per_m", ()))))
        if g.reflex_gain and (len(g.reflex_radial) != 16 or len(g.reflex_tangential) != 16):
            raise EvalError("gait reflex needs 16 radial_m_per_rad and 16 tangential_rad_per_m values")
        sizes = {"finger_phase_rad": (len(g.finger_phase), (4,)), "offset_rad": (len(g.offset), (16,)),
                 "amplitude_rad": (len(g.amplitude), (16,)), "joint_phase_rad": (len(g.joint_phase), (16,)),
                 "harmonic2_amplitude_rad": (len(g.harmonic2_amplitude), (0, 16)),
                 "harmonic2_phase_rad": (len(g.harmonic2_phase), (len(g.harmonic2_amplitude),)),
                 "stiffness_scale": (len(g.stiffness), (0, 16))}
        for key, (n, ok) in sizes.items():
            if n not in ok:
                raise EvalError(f"gait field {key} has {n} values; valid: {' or '.join(map(str, ok))}")
        if g.stiffness and not all(0.0 < v <= 1.0 for v in g.stiffness):
            raise EvalError(f"gait stiffness_scale = {list(g.stiffness)}; valid: each in (0, 1]")
        return g


def gait_targets(gait: Gait, t: float, q_grasp: np.ndarray = Q0, ramp_s: float = 1.0,
                 ranges: np.ndarray = JOINT_RANGES, q_meas: Optional[np.ndarray] = None) -> np.ndarray:
    """Joint targets (rad, THE joint order) of ``gait`` at time ``t`` (s since the policy's reset), around the
    episode's grasp targets ``q_grasp`` (rad): q_grasp + r(t) (offset + amplitude sin(phi + joint phase) +
    amplitude2 sin(2 phi + phase2)), phi = 2 pi f t + finger phase, r ramping from 0 to 1 over ``ramp_s`` s,
    clipped to ``ranges`` (16 x 2, rad); then, for a gait with a stiffness scale s and measured joint positions
    ``q_meas`` (rad), blended to q_meas + s (target - q_meas) and clipped again."""
    finger = 2.0 * np.pi * gait.frequency_hz * t + np.repeat(np.asarray(gait.finger_phase), 4)
    ramp = min(1.0, max(0.0, t / ramp_s)) if ramp_s > 0 else 1.0
    wave = np.asarray(gait.amplitude) * np.sin(finger + np.asarray(gait.joint_phase))
    if gait.harmonic2_amplitude:
        wave = wave + np.asarray(gait.harmonic2_amplitude) * np.sin(2.0 * finger + np.asarray(gait.harmonic2_phase))
    q = np.clip(np.asarray(q_grasp, dtype=float) + ramp * (np.asarray(gait.offset) + wave), ranges[:, 0], ranges[:, 1])
    if gait.stiffness and q_meas is not None:
        qm = np.asarray(q_meas, dtype=float)
        q = np.clip(qm + np.asarray(gait.stiffness) * (q - qm), ranges[:, 0], ranges[:, 1])
    return q


def reflex_push(gait: Gait, q_meas: np.ndarray, prev_target: np.ndarray) -> np.ndarray:
    """Corner reflex (rad, THE joint order): per finger, the radial tracking error e = radial . (q_meas -
    prev_target) (m, > 0 when the object pushes the fingertip out, e.g. a cuboid corner) drives an extra
    tangential push gain * max(0, e - threshold) in the rotation direction, through the q0 Jacobian maps."""
    err = np.asarray(q_meas, float) - np.asarray(prev_target, float)
    rad = np.asarray(gait.reflex_radial).reshape(4, 4)
    tan = np.asarray(gait.reflex_tangential).reshape(4, 4)
    e = np.einsum("kj,kj->k", rad, err.reshape(4, 4))
    push = gait.reflex_gain * np.maximum(0.0, e - gait.reflex_threshold)
    return (tan * push[:, None]).reshape(16)


@dataclass(frozen=True)
class Classifier:
    """Proprioceptive object identification by 1-nearest-neighbour: ``labels`` (object names) and
    ``references`` (one 16-vector per label, rad, THE joint order): grasp deflections q - g (measured joint
    positions minus grasp targets at the first control step, after the grasp has settled) recorded on the stock
    fingertip's grasp cache during tuning."""

    labels: tuple
    references: tuple

    def classify(self, deflection: np.ndarray) -> str:
        """The label of the reference nearest (Euclidean, rad) to ``deflection`` (16, rad)."""
        r = np.asarray(self.references, dtype=float)
        return self.labels[int(np.argmin(np.linalg.norm(r - np.asarray(deflection, float)[None, :], axis=1)))]

    def to_dict(self) -> dict:
        return {"method": "1-nearest-neighbour", "feature": "q_measured - q_grasp at the first control step (rad, "
                "THE joint order)", "labels": list(self.labels),
                "deflections_rad": [list(map(float, r)) for r in self.references]}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Classifier":
        labels, refs = list(d.get("labels", ())), list(d.get("deflections_rad", ()))
        if not labels or len(labels) != len(refs) or any(len(r) != 16 for r in refs):
            raise EvalError("classifier needs one 16-value deflections_rad row per label")
        return cls(tuple(labels), tuple(tuple(map(float, r)) for r in refs))


class GaitPolicy:
    """The built-in fixed policy (eval Policy interface): proprioception in, 16 joint targets (rad) out.

    ``spec``: absolute joint targets at ``control_hz`` (20 Hz), observation = joint positions + control-step
    index. The policy keeps its own clock (control steps since ``reset`` / control_hz) and oscillates around
    ``reset``'s ``q_grasp`` (the episode's grasp joint targets); it never uses object state or contacts.
    ``direction`` +1 rotates the object right-handedly about the task axis (palm normal, +x of F_h), -1 reverses.
    ``object_gaits`` {direction: {object: Gait}} and ``classifier``: see the module docstring; after the first
    ``act`` of an episode, ``identified`` holds the classifier's label (None without classifier or observation).
    """

    def __init__(self, gaits: Mapping[int, Gait], q0: np.ndarray = Q0, control_hz: float = 20.0,
                 ramp_s: float = 1.0, direction: int = 1, ranges: np.ndarray = JOINT_RANGES,
                 meta: Optional[dict] = None, object_gaits: Optional[Mapping[int, Mapping[str, Gait]]] = None,
                 classifier: Optional[Classifier] = None):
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
        self.object_gaits = {k: dict(v) for k, v in (object_gaits or {}).items()}
        self.classifier = classifier
        self.spec = PolicySpec(name="builtin" if direction > 0 else "builtin (reverse)", control_hz=self.control_hz,
                               obs_fields=("joint_pos", "step"), action_mode="absolute", joint_order=JOINT_NAMES)
        self._step = 0
        self._q_start = self.q0.copy()
        self._active: Optional[Gait] = None
        self._prev: Optional[np.ndarray] = None
        self.identified: Optional[str] = None

    @property
    def gait(self) -> Gait:
        """The default gait of the current direction."""
        return self.gaits[self.direction]

    def with_direction(self, direction: int) -> "GaitPolicy":
        """The same policy rotating in ``direction`` (+1 / -1)."""
        return GaitPolicy(self.gaits, self.q0, self.control_hz, self.ramp_s, direction, self.ranges, self.meta,
                          self.object_gaits, self.classifier)

    def _choose(self, q_meas: Optional[np.ndarray]) -> Gait:
        own = self.object_gaits.get(self.direction, {})
        if not own or self.classifier is None or q_meas is None:
            return self.gait
        self.identified = self.classifier.classify(q_meas - self._q_start)
        return own.get(self.identified, self.gait)

    def reset(self, seed: int = 0, q_grasp: Optional[np.ndarray] = None) -> None:
        """Start a new episode: clock to 0, gait centred on ``q_grasp`` (16 grasp joint targets, rad, THE joint
        order; None or all zeros = q0). ``seed`` is unused (the policy is deterministic)."""
        self._step = 0
        self._active, self.identified, self._prev = None, None, None
        q = self.q0 if q_grasp is None else np.asarray(q_grasp, dtype=float).reshape(16)
        if not np.all(np.isfinite(q)) or np.allclose(q, 0.0):
            q = self.q0
        self._q_start = np.clip(q, self.ranges[:, 0], self.ranges[:, 1])

    def act(self, obs: Optional[np.ndarray] = None) -> np.ndarray:
        """Joint position targets (rad, THE joint order, within the joint ranges) for the next control step;
        ``obs`` = [16 measured joint positions (rad), step] (None: open loop, the default gait)."""
        q_meas = None if obs is None else np.asarray(obs, dtype=float).reshape(-1)[:16]
        if self._active is None:
            self._active = self._choose(q_meas)
        t = self._step / self.control_hz
        self._step += 1
        q = gait_targets(self._active, t, self._q_start, self.ramp_s, self.ranges, q_meas)
        if self._active.reflex_gain and q_meas is not None and self._prev is not None and t > self.ramp_s:
            q = np.clip(q + reflex_push(self._active, q_meas, self._prev), self.ranges[:, 0], self.ranges[:, 1])
        self._prev = q.copy()
        return q


def policy_dict(gaits: Mapping[int, Gait], provenance: dict, q0: np.ndarray = Q0, control_hz: float = 20.0,
                ramp_s: float = 1.0, object_gaits: Optional[Mapping[int, Mapping[str, Gait]]] = None,
                classifier: Optional[Classifier] = None) -> dict:
    """The JSON-ready policy file content."""
    d = {"format": "tipcast-builtin-gait", "version": FORMAT_VERSION, "control_hz": control_hz,
         "ramp_s": ramp_s, "joint_order": list(JOINT_NAMES), "q0_rad": [float(v) for v in q0],
         "joint_ranges_rad": JOINT_RANGES.tolist(),
         "gaits": {f"{k:+d}": g.to_dict() for k, g in sorted(gaits.items())}}
    if object_gaits:
        d["object_gaits"] = {f"{k:+d}": {n: g.to_dict() for n, g in sorted(v.items())}
                             for k, v in sorted(object_gaits.items())}
    if classifier is not None:
        d["classifier"] = classifier.to_dict()
    d["provenance"] = provenance
    return d


def load(path: Optional[Path] = None, direction: int = 1) -> GaitPolicy:
    """Load the frozen built-in policy (default: the shipped ``builtin_gait.json``)."""
    path = Path(path) if path is not None else DEFAULT_PATH
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise EvalError(f"policy file {path}: cannot read ({exc.__class__.__name__})") from None
    if d.get("format") != "tipcast-builtin-gait" or d.get("version") not in READS_VERSIONS:
        raise EvalError(f"policy file {path}: not a tipcast builtin gait (versions {READS_VERSIONS})")
    if list(d["joint_order"]) != list(JOINT_NAMES):
        raise EvalError(f"policy file {path}: joint order differs from {JOINT_NAMES}")
    gaits = {int(k): Gait.from_dict(v) for k, v in d["gaits"].items()}
    object_gaits = {int(k): {n: Gait.from_dict(g) for n, g in v.items()} for k, v in d.get("object_gaits", {}).items()}
    classifier = Classifier.from_dict(d["classifier"]) if "classifier" in d else None
    return GaitPolicy(gaits, np.array(d["q0_rad"]), d["control_hz"], d["ramp_s"], direction,
                      np.array(d["joint_ranges_rad"]), meta=d.get("provenance"), object_gaits=object_gaits,
                      classifier=classifier)

"""The task's contact frame and the push directions: the one mapping every perturbation test uses.

**Contact frame of the task** (hand frame F_h; the evaluation's claw, :mod:`eval.sim.canonical`):

- X_c = the rolling direction along the fingers: u2 of :func:`eval.sim.canonical.task_frame`, across the task
  axis and toward the fingertips (+z_h for the default task axis -y_h);
- Y_c = the task axis = the object's own axis, the off-axis direction of the paper's contact model:
  :attr:`eval.sim.episode.EpisodeSpec.axis_h` (its sign included; -y_h by default);
- Z_c = into the palm: -x_h (the palm normal is +x_h), the direction the pads press the object.

With the default task axis (X_c, Y_c, Z_c) = (+z_h, -y_h, -x_h). The triad is the paper's naming, not a
right-handed frame: Z_c = -(X_c x Y_c) here. Torques are named by the axis they turn about (``+RY``: a torque
vector along +Y_c), so handedness never enters a direction.

World: ``R_wh`` of the scene's palm tilt (:func:`eval.sim.scene.palm_rotation`); MuJoCo applies
``data.xfrc_applied`` of the object body (world frame, the force at the body's CoM) each physics step.
At tilt 0 (palm up) X_c = +x_w, Y_c = +y_w, Z_c = -z_w (down, along gravity); at 90 X_c = +x_w, Y_c = +z_w (up:
gravity along -Y_c), Z_c = +y_w; at 180 X_c = +x_w, Y_c = -y_w, Z_c = +z_w (palm down: gravity pulls along -Z_c).

**Directions** (``--directions``, ``--impulse-directions``): forces ``+X``, ``-X``, ``+Y``, ``-Y``, ``+Z``,
``-Z`` (along the contact axes); ``tA``: a force in the contact tangent plane at A deg from +X_c toward +Y_c
(``t90`` = ``+Y``; the four axis angles are named as axes); torques ``+RX``, ``-RX``, ``+RY``, ``-RY``, ``+RZ``,
``-RZ`` (about the contact axes). Groups: ``tangent8``, ``tangent12`` (every 45 / 30 deg in the X_c-Y_c plane),
``axes`` (the six forces), ``torques`` (the six torques), ``all`` (tangent12, +-Z and the six torques).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import EvalError
from ..sim.canonical import task_frame
from ..sim.episode import EpisodeSpec

#: Force directions along the contact axes, torque directions about them.
AXES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
TORQUES = ("+RX", "-RX", "+RY", "-RY", "+RZ", "-RZ")
#: Tangent-plane angles (deg from +X_c toward +Y_c) that have an axis name.
AXIS_ANGLES = {0: "+X", 90: "+Y", 180: "-X", 270: "-Y"}
_TANGENT = re.compile(r"^t(\d+(?:\.\d+)?)$")
VALID = (
    "+X, -X, +Y, -Y, +Z, -Z (forces along the contact axes), tA (a force at A deg from +X_c toward +Y_c, "
    "0 <= A < 360), +RX, -RX, +RY, -RY, +RZ, -RZ (torques about them), or the groups tangent8, tangent12, axes, "
    "torques, all"
)


def contact_frame_h(episode: EpisodeSpec = EpisodeSpec()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X_c, Y_c, Z_c): the task's contact axes as unit vectors in F_h (see the module docstring)."""
    _a, _u1, u2 = task_frame(episode.axis_h)
    return u2, np.asarray(episode.axis_h, float), np.array([-1.0, 0.0, 0.0])


@dataclass(frozen=True)
class Direction:
    """One push direction: its ``name`` (``+X``, ``t30``, ``+RY``, ...), whether it is a force or a ``torque``,
    and its unit vector in the contact frame (components along X_c, Y_c, Z_c). ``angle_deg``: its angle in the
    X_c-Y_c plane from +X_c toward +Y_c (None off that plane and for torques)."""

    name: str
    torque: bool
    c: tuple[float, float, float]
    angle_deg: float | None = None

    @property
    def unit(self) -> str:
        """Unit of its load: N (force) or N m (torque)."""
        return "N m" if self.torque else "N"

    def vector_h(self, episode: EpisodeSpec = EpisodeSpec()) -> np.ndarray:
        """The unit vector in F_h."""
        x, y, z = contact_frame_h(episode)
        return self.c[0] * x + self.c[1] * y + self.c[2] * z

    def wrench_world(self, R_wh: np.ndarray, magnitude: float, episode: EpisodeSpec = EpisodeSpec()) -> np.ndarray:
        """``data.xfrc_applied`` row (6: force N, torque N m; world) of ``magnitude`` (N or N m) along it."""
        v = np.asarray(R_wh, float) @ self.vector_h(episode) * float(magnitude)
        out = np.zeros(6)
        if self.torque:
            out[3:] = v
        else:
            out[:3] = v
        return out


def direction(name: str) -> Direction:
    """The :class:`Direction` called ``name`` (EvalError naming the valid ones otherwise)."""
    n = str(name).strip()
    axis = {"X": 0, "Y": 1, "Z": 2}
    if n in AXES or n in TORQUES:
        torque = n[1] == "R"
        c = [0.0, 0.0, 0.0]
        c[axis[n[-1]]] = 1.0 if n[0] == "+" else -1.0
        angle = None
        if not torque and n[-1] in "XY":
            angle = {"+X": 0.0, "+Y": 90.0, "-X": 180.0, "-Y": 270.0}[n]
        return Direction(n, torque, (c[0], c[1], c[2]), angle)
    m = _TANGENT.match(n)
    if m:
        a = float(m.group(1))
        if not (0.0 <= a < 360.0):
            raise EvalError(f"direction {n!r}: angle {a:g} deg; valid: 0 <= A < 360")
        if a in AXIS_ANGLES:
            return direction(AXIS_ANGLES[int(a)])
        r = math.radians(a)
        return Direction(f"t{a:g}", False, (math.cos(r), math.sin(r), 0.0), a)
    raise EvalError(f"direction {n!r} does not exist; valid: {VALID}")


def tangent(n: int) -> list[str]:
    """Names of ``n`` directions evenly spaced in the X_c-Y_c plane, from +X_c toward +Y_c."""
    return [direction(f"t{360.0 * k / n:g}").name for k in range(n)]


GROUPS = {
    "tangent8": lambda: tangent(8),
    "tangent12": lambda: tangent(12),
    "axes": lambda: list(AXES),
    "torques": lambda: list(TORQUES),
    "all": lambda: tangent(12) + ["+Z", "-Z"] + list(TORQUES),
}


def parse_directions(text: str, flag: str = "⟦directions⟧") -> tuple[Direction, ...]:
    """Directions from a comma list of names and groups (duplicates kept once, in first order); EvalError
    naming ``flag``, the item and the valid names on anything else."""
    items = [s.strip() for s in str(text).split(",")]
    if not any(items) or not all(items):
        raise EvalError(f"{flag} = {str(text)!r} is empty or has an empty item; valid: a comma list of {VALID}")
    out: list[Direction] = []
    for item in items:
        names = GROUPS[item]() if item in GROUPS else [item]
        for nm in names:
            try:
                d = direction(nm)
            except EvalError as exc:
                raise EvalError(f"{flag}: {exc}") from None
            if d.name not in [o.name for o in out]:
                out.append(d)
    return tuple(out)

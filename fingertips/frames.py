"""Frames used everywhere in tipcast, written down once.

Allegro tip frame (``tip``), from the upstream models (see ``../shared/allegro/README.md``):
origin 26.7 mm (fingers) / 42.3 mm (thumb) along +z from the distal joint axis; +z along the
finger (proximal to distal), +x palmar (positive flexion swings +z toward +x), +y lateral
(right-handed). The distal link's flat 19.6 x 26.9 mm end face, on which every fingertip
mounts, lies in the plane z = -11 mm of this frame.

Paper contact frame (``contact``) at the nominal contact point on the fingertip:
X_c = task rolling direction (tangent), Y_c = off-axis tangent, Z_c = inward normal of the
*object*, i.e. pointing from the fingertip into the object. On a palmar contact face Z_c is +x
of the tip frame. The default mapping is

    X_c = +z_tip (along the finger),  Y_c = -y_tip (lateral),  Z_c = +x_tip (palmar),

which is right-handed (z x -y = x). It is the evaluation task's: the object lies across the
finger row with its axis along the hand's y axis (perpendicular to every finger's flexion plane),
the fingertip pads press on it, and as it turns about that axis the contact rolls along the finger
(X_c) while the object's axis lies along Y_c (so a cylinder is curved along X_c only, as in the
paper's mobility table). ``tip_R_contact`` holds X_c, Y_c, Z_c as its columns, so a vector
v_contact maps to v_tip = tip_R_contact @ v_contact.
"""

from __future__ import annotations

import numpy as np

from .errors import FingertipError

#: Tip-frame z (m) of the distal link's end face, where every fingertip mounts.
MOUNT_Z = -0.011
#: Distal link end face size (m): x (palmar-dorsal) and y (lateral), fingers / thumb.
DISTAL_FACE_X = 0.0196
DISTAL_FACE_Y = 0.0269
#: Distal joint axis to tip-frame origin (m) along z.
FINGER_TIP_OFFSET = 0.0267
THUMB_TIP_OFFSET = 0.0423

_AXES = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}
AXIS_NAMES = tuple(_AXES)


def axis_vector(name: str, parameter: str = "axis") -> np.ndarray:
    """Unit vector (tip frame) of a signed axis name such as ``"+y"``."""
    key = name if name[:1] in "+-" else "+" + name
    if key not in _AXES:
        raise FingertipError(f"{parameter} = {name!r} is not an axis; valid: {', '.join(AXIS_NAMES)}")
    return np.array(_AXES[key])


def tip_R_contact(rolling_axis: str = "+y", offaxis_axis: str = "+z", normal_axis: str = "+x") -> np.ndarray:
    """Rotation from the contact frame to the tip frame (columns X_c, Y_c, Z_c in tip axes).

    Only palmar contact faces are generated, so ``normal_axis`` must be ``+x``; the rolling and
    off-axis directions must be the two remaining tip axes and form a right-handed frame.
    """
    z = axis_vector(normal_axis, "normal_axis")
    if not np.allclose(z, [1.0, 0.0, 0.0]):
        raise FingertipError(f"normal_axis = {normal_axis!r} is not supported; valid: +x (the palmar face)")
    x = axis_vector(rolling_axis, "rolling_axis")
    y = axis_vector(offaxis_axis, "offaxis_axis")
    if abs(float(x @ z)) > 0.5:
        raise FingertipError(f"rolling_axis = {rolling_axis!r} must be tangent to the palmar face; valid: ±y, ±z")
    if abs(float(y @ z)) > 0.5 or abs(float(y @ x)) > 0.5:
        raise FingertipError(
            f"offaxis_axis = {offaxis_axis!r} must be the tangent axis other than rolling_axis; valid: ±y, ±z"
        )
    if not np.allclose(np.cross(x, y), z):
        raise FingertipError(
            f"offaxis_axis = {offaxis_axis!r} makes a left-handed contact frame with rolling_axis = {rolling_axis!r}; "
            f"valid: {'-' if offaxis_axis.startswith('+') else '+'}{offaxis_axis.lstrip('+-')}"
        )
    return np.column_stack([x, y, z])

"""The Allegro Hand V4 (right) kinematics, written once; both the MJCF and the URDF are built from it.

Facts (metres, radians, kilograms) read from the hand's published descriptions (link offsets,
joint axes and ranges, palm-to-finger-base poses, link masses; see ``../shared/allegro/README.md``).
Frames follow the URDF / Menagerie convention: every link frame sits on its joint axis, +z along
the finger; the palm frame F_h has the fingers along +z and the palmar side along +x.

Each link's inertia is a solid box of the link's collision box (mass from the URDF, centre of
mass at the box centre): the published inertia tensors sit at the joint origins and are not
physically consistent, so they are not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fingertips.frames import FINGER_TIP_OFFSET, THUMB_TIP_OFFSET

FINGERS = ("ff", "mf", "rf", "th")
LINKS = ("base", "proximal", "medial", "distal")
#: THE joint order (docs/names.md): ffj0..ffj3, mfj0..mfj3, rfj0..rfj3, thj0..thj3.
JOINT_NAMES = tuple(f"{f}j{i}" for f in FINGERS for i in range(4))
ACTUATOR_NAMES = tuple(f"{f}a{i}" for f in FINGERS for i in range(4))
TIP_BODIES = tuple(f"{f}_tip" for f in FINGERS)
TIP_SITES = tuple(f"{f}_tip_site" for f in FINGERS)

#: Palm pose in the world (Menagerie's palm quat "0 1 0 1": palm +x along world +z, i.e. palm up).
WORLD_QUAT_PALM = (0.0, 0.5**0.5, 0.0, 0.5**0.5)  # (w, x, y, z): 180 deg about (x + z)/sqrt 2


@dataclass(frozen=True)
class Box:
    """A box: half sizes and centre (m) in its link frame."""

    half: tuple[float, float, float]
    pos: tuple[float, float, float]

    def inertia(self, mass: float) -> tuple[float, float, float]:
        """Principal moments (kg m^2) of a solid box of ``mass`` about its centre."""
        a, b, c = (2 * h for h in self.half)
        return (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)


@dataclass(frozen=True)
class Link:
    """One moving link: its joint (in the parent link frame) and its body properties.

    ``pos`` (m) and ``rpy`` (rad, URDF fixed-axis roll-pitch-yaw) give parent_T_link; the joint is
    a hinge about ``axis`` (link frame) with ``range`` (rad); ``mass`` in kg; ``box`` is the
    collision box in the link frame.
    """

    name: str
    joint: str
    joint_class: str
    pos: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    range: tuple[float, float]
    mass: float
    box: Box

    def quat(self) -> tuple[float, float, float, float]:
        """parent_R_link as a unit quaternion (w, x, y, z)."""
        return rpy_to_quat(self.rpy)


@dataclass(frozen=True)
class Finger:
    """A finger (or the thumb): four links, then the fixed tip frame ``tip_offset`` m along distal +z."""

    name: str
    links: tuple[Link, Link, Link, Link]
    tip_offset: float
    tip_mass: float  # kg, the stock tip (URDF)

    @property
    def tip_body(self) -> str:
        return f"{self.name}_tip"

    @property
    def distal_body(self) -> str:
        return self.links[-1].name


@dataclass(frozen=True)
class Palm:
    """The palm (the hand frame F_h): mass (kg) and collision box."""

    mass: float
    box: Box


def rpy_to_quat(rpy: tuple[float, float, float]) -> tuple[float, float, float, float]:
    """URDF roll-pitch-yaw (rad; R = Rz(yaw) Ry(pitch) Rx(roll)) -> unit quaternion (w, x, y, z)."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    q = (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
    return q if q[0] >= 0 else tuple(-v for v in q)


def quat_to_matrix(q) -> np.ndarray:
    """Unit quaternion (w, x, y, z) -> 3x3 rotation matrix."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


# ---------------------------------------------------------------- the table
_FINGER_BOX_HALF_XY = (0.0098, 0.01375)


def _zbox(half_z: float) -> Box:
    """A link box from the joint along +z (Menagerie-style collision box)."""
    return Box((*_FINGER_BOX_HALF_XY, half_z), (0.0, 0.0, half_z))


def _finger(name: str, base_pos: tuple[float, float, float], base_roll: float) -> Finger:
    return Finger(
        name,
        (
            Link(
                f"{name}_base",
                f"{name}j0",
                "base",
                base_pos,
                (base_roll, 0.0, 0.0),
                (0, 0, 1),
                (-0.47, 0.47),
                0.0119,
                _zbox(0.0082),
            ),
            Link(
                f"{name}_proximal",
                f"{name}j1",
                "proximal",
                (0, 0, 0.0164),
                (0, 0, 0),
                (0, 1, 0),
                (-0.196, 1.61),
                0.065,
                _zbox(0.027),
            ),
            Link(
                f"{name}_medial",
                f"{name}j2",
                "medial",
                (0, 0, 0.054),
                (0, 0, 0),
                (0, 1, 0),
                (-0.174, 1.709),
                0.0355,
                _zbox(0.0192),
            ),
            Link(
                f"{name}_distal",
                f"{name}j3",
                "distal",
                (0, 0, 0.0384),
                (0, 0, 0),
                (0, 1, 0),
                (-0.227, 1.618),
                0.0096,
                _zbox(0.00785),
            ),  # to the 15.7 mm end face
        ),
        FINGER_TIP_OFFSET,
        0.0168,
    )


_SPLAY = 0.08726646255  # 5 deg: index/ring base roll

PALM = Palm(0.4154, Box((0.0204, 0.0565, 0.0475), (-0.0093, 0.0, -0.0475)))

HAND: tuple[Finger, Finger, Finger, Finger] = (
    _finger("ff", (0.0, 0.0435, -0.001542), -_SPLAY),
    _finger("mf", (0.0, 0.0, 0.0007), 0.0),
    _finger("rf", (0.0, -0.0435, -0.001542), _SPLAY),
    Finger(
        "th",
        (
            Link(
                "th_base",
                "thj0",
                "thumb_base",
                (-0.0182, 0.019333, -0.045987),
                (0.0, -1.65806278845, -1.5707963259),
                (-1, 0, 0),
                (0.263, 1.396),
                0.0176,
                Box((0.0179, 0.017, 0.02275), (-0.0179, 0.009, 0.0145)),
            ),
            Link(
                "th_proximal",
                "thj1",
                "thumb_proximal",
                (-0.027, 0.005, 0.0399),
                (0, 0, 0),
                (0, 0, 1),
                (-0.105, 1.163),
                0.0119,
                _zbox(0.00885),
            ),
            Link(
                "th_medial",
                "thj2",
                "thumb_medial",
                (0, 0, 0.0177),
                (0, 0, 0),
                (0, 1, 0),
                (-0.189, 1.644),
                0.038,
                _zbox(0.0257),
            ),
            Link(
                "th_distal",
                "thj3",
                "thumb_distal",
                (0, 0, 0.0514),
                (0, 0, 0),
                (0, 1, 0),
                (-0.162, 1.719),
                0.0388,
                _zbox(0.01565),
            ),  # to the 31.3 mm end face
        ),
        THUMB_TIP_OFFSET,
        0.0168,
    ),
)

#: Link pairs whose contacts are excluded (parent-child contacts are filtered by MuJoCo already).
CONTACT_EXCLUDES = (
    ("palm", "ff_base"),
    ("palm", "mf_base"),
    ("palm", "rf_base"),
    ("palm", "th_base"),
    ("palm", "th_proximal"),
)

#: Position-actuator and joint gains (the paper's PD: P ~ 3 N m/rad, D ~ 0.1 N m s/rad), torque limit (N m).
KP = 3.0
DAMPING = 0.1
FORCE_LIMIT = 0.5

#: The stock tip (cylinder R 12 mm from z = -11 mm to 0 + hemisphere; tip frame) as a capsule.
STOCK_TIP_RADIUS = 0.012
STOCK_TIP_HALF = 0.0055
STOCK_TIP_Z = -0.0055
#: Density (kg/m^3) that gives the stock tip shape (8575 mm^3) the URDF's stock tip mass 16.8 g.
STOCK_TIP_DENSITY = 1960.0


def finger(name: str) -> Finger:
    """The finger ``name`` (ff, mf, rf, th)."""
    for f in HAND:
        if f.name == name:
            return f
    raise KeyError(name)


def joint_classes() -> dict[str, tuple[tuple[float, float, float], tuple[float, float]]]:
    """Joint class name -> (axis, range) (the same for every finger using the class)."""
    out: dict = {}
    for f in HAND:
        for link in f.links:
            out.setdefault(link.joint_class, (link.axis, link.range))
    return out


def joint_ranges() -> np.ndarray:
    """Joint ranges (16 x 2, rad) in THE joint order (:data:`JOINT_NAMES`)."""
    return np.array([link.range for f in HAND for link in f.links], dtype=float)

"""The embedded Allegro Hand V4 (right) as an ``mujoco.MjSpec``, built from :mod:`hand_models.kinematics`.

Menagerie-style: bodies ``palm``, ``{ff,mf,rf,th}_{base,proximal,medial,distal,tip}``, joints
``ffj0..thj3``, position actuators ``ffa0..tha3``; default classes ``allegro_right`` >
``visual`` / ``collision`` (> ``tip_collision``) and one class per joint type. Box collisions
like Menagerie's, primitive visuals, the stock tip as a capsule. Tip bodies have the Allegro
tip frame (distal frame + 26.7 mm / thumb 42.3 mm along z) and carry the site ``{f}_tip_site``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

import fingertips as ft

from . import kinematics as kin
from .errors import HandModelError
from .inertia import Inertial, tip_inertial
from .physics import SimOptions


@dataclass(frozen=True)
class TipContact:
    """Contact parameters of the fingertip collision geoms (class ``tip_collision``), for silicone:
    sliding/torsional/rolling friction (-, m, m), condim, solref (time constant s, damping ratio),
    solimp (dmin, dmax, width m). Defaults: the evaluation physics of docs/names.md."""

    friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    condim: int = 4
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)

    def __post_init__(self) -> None:
        if not (0.0 < self.friction[0] <= 10.0) or min(self.friction) < 0:
            raise HandModelError(f"friction = {self.friction[0]!r} is out of range; valid: 0 < friction <= 10")
        if self.condim not in (1, 3, 4, 6):
            raise HandModelError(f"condim = {self.condim!r} is invalid; valid: 1, 3, 4, 6")
        if not (self.solref[0] > 0 and self.solref[1] > 0):
            raise HandModelError(f"solref = {self.solref!r} is invalid; valid: time constant > 0 s, damping ratio > 0")
        if not (0 < self.solimp[0] <= self.solimp[1] < 1 and self.solimp[2] > 0):
            raise HandModelError(f"solimp = {self.solimp!r} is invalid; valid: 0 < dmin <= dmax < 1, width > 0 m")

    def with_friction(self, mu: float) -> TipContact:
        """A copy with sliding friction ``mu`` (-)."""
        return TipContact((float(mu), *self.friction[1:]), self.condim, self.solref, self.solimp)


#: Hand (non-tip) collision contacts: stiff, as the tips (the default solref 0.02 lets held objects
#: sink into the knuckle and palm boxes; field notes "Gait probe").
HAND_SOLREF = (0.004, 1.0)
HAND_SOLIMP = (0.95, 0.99, 0.001)

BLACK = (0.2, 0.2, 0.2, 1.0)
WHITE = (0.9, 0.9, 0.9, 1.0)


def _set_inertial(body: mujoco.MjsBody, mass: float, pos, full_inertia) -> None:
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = [float(v) for v in pos]
    body.fullinertia = [float(v) for v in full_inertia]


def _box_inertial(body: mujoco.MjsBody, mass: float, box: kin.Box) -> None:
    ixx, iyy, izz = box.inertia(mass)
    _set_inertial(body, mass, box.pos, [ixx, iyy, izz, 0.0, 0.0, 0.0])


def add_defaults(spec: mujoco.MjSpec, contact: TipContact = TipContact()) -> dict[str, mujoco.MjsDefault]:
    """Add the ``allegro_right`` default classes to ``spec``; returns them by name."""
    root = spec.add_default("allegro_right", spec.default)
    root.joint.damping = [kin.DAMPING, 0.0, 0.0]
    root.actuator.set_to_position(kp=kin.KP)
    root.actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    root.actuator.forcerange = [-kin.FORCE_LIMIT, kin.FORCE_LIMIT]
    classes = {"allegro_right": root}
    vis = spec.add_default("visual", root)
    vis.geom.contype = 0
    vis.geom.conaffinity = 0
    vis.geom.group = 2
    vis.geom.material = "black"
    classes["visual"] = vis
    tipvis = spec.add_default("tip_visual", vis)
    tipvis.geom.material = "white"
    classes["tip_visual"] = tipvis
    col = spec.add_default("collision", root)
    col.geom.group = 3
    col.geom.type = mujoco.mjtGeom.mjGEOM_BOX
    col.geom.solref = list(HAND_SOLREF)
    col.geom.solimp = [*HAND_SOLIMP, 0.5, 2.0]
    classes["collision"] = col
    classes["tip_collision"] = add_tip_collision_default(spec, col, contact)
    for name, (axis, rng) in kin.joint_classes().items():
        c = spec.add_default(name, root)
        c.joint.axis = [float(v) for v in axis]
        c.joint.range = [float(v) for v in rng]
        c.actuator.ctrlrange = [float(v) for v in rng]
        classes[name] = c
    return classes


def add_tip_collision_default(
    spec: mujoco.MjSpec, parent: mujoco.MjsDefault, contact: TipContact = TipContact()
) -> mujoco.MjsDefault:
    """Add the ``tip_collision`` default class (silicone contact parameters) under ``parent``."""
    tip = spec.add_default("tip_collision", parent)
    tip.geom.group = 3
    tip.geom.type = mujoco.mjtGeom.mjGEOM_MESH
    tip.geom.condim = int(contact.condim)
    tip.geom.friction = [float(v) for v in contact.friction]
    tip.geom.solref = [float(v) for v in contact.solref]
    tip.geom.solimp = [*(float(v) for v in contact.solimp), 0.5, 2.0]  # + MuJoCo's default midpoint, power
    return tip


def add_stock_tip(body: mujoco.MjsBody, finger: str, classes, inertial: Inertial) -> None:
    """The stock tip in the tip body ``body`` (its frame = tip frame): primitive visual, one capsule
    collision ``{finger}_tip_collision_0``, the tip site and the inertial."""
    capsule = {
        "type": mujoco.mjtGeom.mjGEOM_CAPSULE,
        "size": [kin.STOCK_TIP_RADIUS, kin.STOCK_TIP_HALF, 0.0],
        "pos": [0.0, 0.0, kin.STOCK_TIP_Z],
    }
    body.add_geom(classes["tip_visual"], name=f"{finger}_tip_visual", **capsule)
    body.add_geom(classes["tip_collision"], name=f"{finger}_tip_collision_0", **capsule)
    body.add_site(name=f"{finger}_tip_site", size=[0.002, 0.0, 0.0], group=4)
    _set_inertial(body, inertial.mass, inertial.com, inertial.full())


def builtin_spec(contact: TipContact = TipContact()) -> mujoco.MjSpec:
    """A fresh MjSpec of the embedded Allegro Hand V4 (right) with its stock tips.

    SI units, radians. The ``palm`` body (hand frame F_h) hangs from the world with
    Menagerie's palm quat (palm up: palm +x along world +z). Physics options: :class:`SimOptions`
    (timestep 2 ms, implicitfast, elliptic cones, impratio 10, multiccd and nativeccd set explicitly).
    ``contact`` sets the tip contact parameters.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "allegro_right"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    SimOptions().apply(spec)
    spec.add_material(name="black", rgba=list(BLACK))
    spec.add_material(name="white", rgba=list(WHITE))
    classes = add_defaults(spec, contact)

    palm = spec.worldbody.add_body(name="palm", quat=list(kin.WORLD_QUAT_PALM))
    palm.childclass = "allegro_right"
    _box_inertial(palm, kin.PALM.mass, kin.PALM.box)
    _add_boxes(palm, "palm", kin.PALM.box, classes)
    stock = tip_inertial(ft.preset("stock"))
    for finger in kin.HAND:
        parent = palm
        for link in finger.links:
            body = parent.add_body(name=link.name, pos=list(link.pos), quat=list(link.quat()))
            body.add_joint(classes[link.joint_class], name=link.joint)
            _box_inertial(body, link.mass, link.box)
            _add_boxes(body, link.name, link.box, classes)
            parent = body
        tip = parent.add_body(name=finger.tip_body, pos=[0.0, 0.0, finger.tip_offset])
        add_stock_tip(tip, finger.name, classes, stock)
    for a, b in kin.CONTACT_EXCLUDES:
        spec.add_exclude(bodyname1=a, bodyname2=b)
    for finger in kin.HAND:
        for link in finger.links:
            spec.add_actuator(
                classes[link.joint_class],
                name=link.joint.replace("j", "a"),
                target=link.joint,
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
            )
    return spec


def _add_boxes(body: mujoco.MjsBody, name: str, box: kin.Box, classes) -> None:
    body.add_geom(
        classes["visual"], name=f"{name}_visual", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(box.half), pos=list(box.pos)
    )
    body.add_geom(classes["collision"], name=f"{name}_collision", size=list(box.half), pos=list(box.pos))

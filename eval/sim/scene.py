"""Evaluation scene: one hand variant fixed in the world at a palm tilt, plus one free object.

Frames: hand frame F_h = the ``palm`` body frame (palm normal = +x, fingers along +z). World: tilt 0 = palm up
(palm +x along world +z, Menagerie's palm quat (0, 1, 0, 1)); tilt theta rolls the hand by theta about its own
z axis (along the middle finger, i.e. the forearm): R_wh(theta) = R_wh(0) Rz(theta). 90 = palm facing sideways
(gravity along +y of F_h, the task axis), 180 = palm down. The palm origin sits at the world origin; no floor.

Physics: every global option of :class:`hand_models.physics.SimOptions` set explicitly (dt 1/500 s,
implicitfast, elliptic cones, impratio 10, multiccd and nativeccd on, Newton solver); fingertip-object
contacts use the object's condim 4, friction (silicone on the object: 1.0), solref (0.004, 1), solimp (0.95,
0.99, 0.001) (the object geom has priority over the tips); contacts with the rest of the hand (palm and
phalanges: hard plastic and aluminium) use ``link_friction`` (0.5), the links having priority over the object;
PD control by position actuators kp 3 N m/rad, joint damping 0.1 N m s/rad, torque limit 0.5 N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

import fingertips as ft
from fingertips.frames import FINGER_TIP_OFFSET, THUMB_TIP_OFFSET
from fingertips.patch import designed_patch
from hand_models.kinematics import ACTUATOR_NAMES, FINGERS, JOINT_NAMES
from hand_models.physics import SimOptions

from ..errors import EvalError
from .frames import axis_angle, mat_to_quat, quat_to_mat
from .objects import ObjectSpec

R_WH0 = quat_to_mat([0.0, 1.0, 0.0, 1.0])  # palm up: palm +x -> world +z
TIP_OFFSET = {"ff": FINGER_TIP_OFFSET, "mf": FINGER_TIP_OFFSET, "rf": FINGER_TIP_OFFSET, "th": THUMB_TIP_OFFSET}
OBJECT_PRIORITY = 5
LINK_PRIORITY = 10


@dataclass(frozen=True)
class PhysicsSpec:
    """Simulation settings (SI): ``sim``, the global MuJoCo options (:class:`hand_models.physics.SimOptions`, the
    one type of them: timestep (s), integrator, cone, impratio, solver, multiccd, nativeccd, ...), the control
    rate (Hz), the hand-object contact parameters (the object geom has priority, so its condim/friction/solref/
    solimp rule every contact it makes) and the PD parameters. :meth:`to_dict` is flat (the MuJoCo options beside
    the rest, as journals and caches have always keyed them); :meth:`from_dict` reads it back."""

    sim: SimOptions = SimOptions()
    control_hz: float = 20.0
    condim: int = 4
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    torsional_friction: float = 0.005  # m
    rolling_friction: float = 0.0001  # m
    link_friction: float = 0.5  # sliding friction of object contacts with the palm and phalanges (not the tips)
    kp: float = 3.0  # N m / rad
    damping: float = 0.1  # N m s / rad (joint damping = the paper's D gain)
    force_limit: float = 0.5  # N m
    armature: float = 0.0  # kg m^2, hand joints (a --hand variant's own value from its base is replaced)
    frictionloss: float = 0.0  # N m, hand joints (likewise: e.g. the SimLab URDF's 5-12 N m would lock 0.5 N m motors)

    def __post_init__(self):
        if not isinstance(self.sim, SimOptions):
            raise EvalError(f"sim = {self.sim!r}; valid: a hand_models.physics.SimOptions")
        for name in ("armature", "frictionloss"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= 10.0):
                raise EvalError(f"{name} = {v!r}; valid: 0 to 10 (hand joints; kg m^2 / N m)")
        if not (0.01 <= self.link_friction <= 10.0):
            raise EvalError(f"link_friction = {self.link_friction}; valid: 0.01 to 10")
        if not (0.5 <= self.control_hz <= 1.0 / self.timestep):
            raise EvalError(f"control_hz = {self.control_hz}; valid: [0.5, {1 / self.timestep:g}] Hz")

    @property
    def timestep(self) -> float:
        """Physics step (s), the MuJoCo option's."""
        return self.sim.timestep

    def sim_options(self) -> SimOptions:
        """The global MuJoCo options of this spec."""
        return self.sim

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return max(1, int(round(1.0 / (self.control_hz * self.timestep))))

    def to_dict(self) -> dict:
        """Every field, the MuJoCo options flat among them, plus the MuJoCo version (part of the grid's config hash:
        --resume never mixes builds)."""
        own = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "sim"}
        return {**self.sim.to_dict(), **own}

    @classmethod
    def from_dict(cls, d: dict) -> PhysicsSpec:
        """The spec of a flat :meth:`to_dict` (its ``mujoco`` entry ignored; lists read as tuples). Raises
        EvalError on an unknown or invalid entry."""
        from hand_models import HandModelError

        sim_keys = set(SimOptions.__dataclass_fields__)
        d = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items() if k != "mujoco"}
        unknown = sorted(k for k in d if k not in sim_keys and (k == "sim" or k not in cls.__dataclass_fields__))
        if unknown:
            raise EvalError(f"physics: unknown settings {', '.join(unknown)}")
        try:
            sim = SimOptions(**{k: v for k, v in d.items() if k in sim_keys})
        except HandModelError as exc:
            raise EvalError(str(exc)) from None
        return cls(sim=sim, **{k: v for k, v in d.items() if k not in sim_keys})


#: The hand axis (F_h) the palm tilt turns about: z, along the middle finger (the forearm).
TILT_AXIS_H = (0.0, 0.0, 1.0)


def palm_rotation(tilt_deg: float) -> np.ndarray:
    """R_wh: hand-frame vectors to world frame at palm tilt ``tilt_deg`` (degrees, about TILT_AXIS_H)."""
    return R_WH0 @ axis_angle(TILT_AXIS_H, np.radians(tilt_deg))


def build_spec(hand: mujoco.MjSpec, obj: ObjectSpec, tilt_deg: float, physics: PhysicsSpec) -> mujoco.MjSpec:
    """Add the tilt, the physics options and the object to ``hand`` (modified in place and returned)."""
    physics.sim_options().apply(hand)
    palm = hand.body("palm")
    if palm is None:
        raise EvalError("hand model has no body 'palm'")
    palm.pos = [0.0, 0.0, 0.0]
    palm.quat = mat_to_quat(palm_rotation(tilt_deg)).tolist()
    hand.worldbody.add_light(
        name="eval_key_light", pos=[0.3, -0.3, 0.8], dir=[-0.3, 0.3, -0.8], diffuse=[0.8, 0.8, 0.8]
    )
    hand.visual.headlight.ambient = [0.35, 0.35, 0.35]
    hand.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    body = hand.worldbody.add_body(name="object", pos=[0.0, 0.0, 0.3])
    body.add_freejoint(name="object_free")
    kw = dict(
        name="object_geom",
        mass=obj.mass,
        condim=physics.condim,
        priority=OBJECT_PRIORITY,
        friction=[obj.friction, physics.torsional_friction, physics.rolling_friction],
        solref=list(physics.solref),
        solimp=list(physics.solimp) + [0.5, 2.0],
        rgba=[0.85, 0.45, 0.2, 1.0],
    )
    if obj.shape == "cylinder":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[obj.size[0], obj.size[1], 0], **kw)
    elif obj.shape == "box":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(obj.size), **kw)
    elif obj.shape == "sphere":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[obj.size[0], 0, 0], **kw)
    else:
        hand.add_mesh(name="object_mesh", file=str(obj.mesh))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="object_mesh", **kw)
    _link_contacts(hand, physics)
    return hand


def _link_contacts(hand: mujoco.MjSpec, physics: PhysicsSpec) -> None:
    """Give every colliding hand geom that is not a fingertip (palm, phalanges) ``link_friction``, the contact
    solref/solimp, and a priority above the object's, so the object's contacts with them use these (the tips
    keep the object's silicone friction); a --hand variant of another base so gets the evaluation's contacts."""
    for g in hand.geoms:
        name = g.name or ""
        if name == "object_geom" or "_tip_collision" in name:
            continue
        if g.contype == 0 and g.conaffinity == 0:
            continue
        g.priority = LINK_PRIORITY
        g.friction = [physics.link_friction, physics.torsional_friction, physics.rolling_friction]
        g.solref = list(physics.solref)  # the embedded hand's own values; other bases' (e.g. MuJoCo's 0.02 s) replaced
        g.solimp = list(physics.solimp) + [0.5, 2.0]


class Scene:
    """A compiled scene and the indices the runner needs. All positions in metres."""

    def __init__(
        self,
        model: mujoco.MjModel,
        obj: ObjectSpec,
        tilt_deg: float,
        physics: PhysicsSpec,
        tip: ft.FingertipSpec | None = None,
    ):
        self.model, self.obj, self.tilt_deg, self.physics = model, obj, float(tilt_deg), physics
        self.tip = tip
        self.tip_name = tip.name if tip is not None else ""
        #: the mounted fingertip's designed patch (tip frame), for contact landing
        self.patch = designed_patch(tip if tip is not None else ft.preset("stock"))
        m = model
        try:
            jids = [m.joint(n).id for n in JOINT_NAMES]
            self.act_ids = np.array([m.actuator(n).id for n in ACTUATOR_NAMES])
        except KeyError as exc:
            raise EvalError(f"hand model lacks joint/actuator {exc}") from None
        self.qadr = m.jnt_qposadr[jids].copy()
        self.dofadr = m.jnt_dofadr[jids].copy()
        self.q_low = m.jnt_range[jids, 0].copy()
        self.q_high = m.jnt_range[jids, 1].copy()
        self.obj_body = m.body("object").id
        self.obj_geom = m.geom("object_geom").id
        fj = m.joint("object_free").id
        self.obj_qadr, self.obj_dofadr = int(m.jnt_qposadr[fj]), int(m.jnt_dofadr[fj])
        self.palm_body = m.body("palm").id
        self.R_wh = palm_rotation(tilt_deg)
        self.p_wh = np.zeros(3)
        # fingertip geoms: named {f}_tip_collision_<i>; fallback: colliding geoms of body {f}_tip
        self.tip_of_geom = np.full(m.ngeom, -1, dtype=np.int64)
        for i in range(m.ngeom):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or ""
            for k, f in enumerate(FINGERS):
                if name.startswith(f"{f}_tip_collision"):
                    self.tip_of_geom[i] = k
        for k, f in enumerate(FINGERS):
            if not np.any(self.tip_of_geom == k):
                b = m.body(f"{f}_tip").id
                for i in np.where((m.geom_bodyid == b) & ((m.geom_contype | m.geom_conaffinity) > 0))[0]:
                    self.tip_of_geom[i] = k
            if not np.any(self.tip_of_geom == k):
                raise EvalError(f"hand model has no collision geom on fingertip {f}")
        self.palm_geom = (m.geom_bodyid == self.palm_body) & ((m.geom_contype | m.geom_conaffinity) > 0)
        self.tip_sites, self.tip_bodies = [], []
        for f in FINGERS:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{f}_tip_site")
            self.tip_sites.append(sid)
            self.tip_bodies.append(m.body(f"{f}_tip").id)
        self._sites = np.array(self.tip_sites) if min(self.tip_sites) >= 0 else None
        self._bodies = np.array(self.tip_bodies)
        self._offsets = np.array([TIP_OFFSET[f] for f in FINGERS])
        # (geom, geom) -> fingertip index where the pair is fingertip-object (either order), else -1
        self._pair_tip = np.full((m.ngeom, m.ngeom), -1, dtype=np.int8)
        self._pair_tip[self.obj_geom, :] = self.tip_of_geom
        self._pair_tip[:, self.obj_geom] = self.tip_of_geom
        self._pair_tip_rows = self._pair_tip.tolist()  # the same table, for one state's contacts in Python
        # the object's CoM may be moved per episode: it must not be compiled as a "simple" body
        m.body_simple[self.obj_body] = 0
        m.body_sameframe[self.obj_body] = 0
        m.dof_simplenum[self.obj_dofadr : self.obj_dofadr + 6] = 0
        self._const_data = mujoco.MjData(m)
        self.nominal = {
            "mass": float(m.body_mass[self.obj_body]),
            "inertia": m.body_inertia[self.obj_body].copy(),
            "ipos": m.body_ipos[self.obj_body].copy(),
            "friction": m.geom_friction[self.obj_geom].copy(),
        }
        self.set_gains(physics.kp, physics.damping)
        # the evaluation's joint dynamics, whatever base model the hand came from (gains and damping above)
        m.dof_armature[self.dofadr] = physics.armature
        m.dof_frictionloss[self.dofadr] = physics.frictionloss
        m.actuator_forcelimited[self.act_ids] = 1
        m.actuator_forcerange[self.act_ids] = [-physics.force_limit, physics.force_limit]
        self.palm_top = self._palm_top()

    # -- construction
    @classmethod
    def create(cls, tip, obj: ObjectSpec, tilt_deg: float, physics: PhysicsSpec = PhysicsSpec(), hand=None) -> Scene:
        """Build the scene for fingertip ``tip`` (a fingertip item or FingertipSpec) on the embedded hand
        (:func:`eval.sim.hands.hand_spec`), or on ``hand`` (:class:`eval.sim.variants.HandRef`, a variant folder loaded
        as written; ``tip`` then names its fingertip)."""
        from .hands import fingertip_spec, hand_spec

        spec = build_spec(hand_spec(tip) if hand is None else hand.mjspec(), obj, tilt_deg, physics)
        return cls(spec.compile(), obj, tilt_deg, physics, fingertip_spec(tip))

    def _palm_top(self) -> float:
        """Height of the palm's palmar collision surface along palm +x (m, in F_h)."""
        m = self.model
        top = -np.inf
        for i in np.where(self.palm_geom)[0]:
            r = quat_to_mat(m.geom_quat[i])
            half = np.abs(r) @ (
                m.geom_size[i] if m.geom_type[i] == mujoco.mjtGeom.mjGEOM_BOX else np.full(3, m.geom_rbound[i])
            )
            top = max(top, m.geom_pos[i][0] + half[0])
        return float(top) if np.isfinite(top) else 0.011

    # -- per-episode model changes
    def set_gains(self, kp: float, damping: float) -> None:
        """PD gains: position-actuator kp (N m/rad) and joint damping (N m s/rad)."""
        m = self.model
        m.actuator_gainprm[self.act_ids, 0] = kp
        m.actuator_biasprm[self.act_ids, 1] = -kp
        m.dof_damping[self.dofadr] = damping

    def set_object_params(self, mass: float | None = None, friction: float | None = None, com_offset=None) -> None:
        """Object mass (kg; inertia scaled with it), sliding friction and CoM offset (m, object frame);
        None = nominal."""
        m, nom = self.model, self.nominal
        mass = nom["mass"] if mass is None else mass
        m.body_mass[self.obj_body] = mass
        m.body_inertia[self.obj_body] = nom["inertia"] * (mass / nom["mass"])
        m.body_ipos[self.obj_body] = nom["ipos"] + (np.zeros(3) if com_offset is None else np.asarray(com_offset))
        fr = nom["friction"].copy()
        if friction is not None:
            fr[0] = friction
        m.geom_friction[self.obj_geom] = fr
        mujoco.mj_setConst(m, self._const_data)  # constraint weights follow the new mass

    def reset_model(self) -> None:
        """Nominal object parameters and PD gains."""
        self.set_object_params()
        self.set_gains(self.physics.kp, self.physics.damping)

    # -- state
    def set_state(self, d: mujoco.MjData, q: np.ndarray, obj_pos_h: np.ndarray, obj_quat_h: np.ndarray) -> None:
        """Hand joints q (rad, JOINT_NAMES order), object pose in F_h (m, quat w x y z); zero velocity; ctrl = q."""
        mujoco.mj_resetData(self.model, d)
        d.qpos[self.qadr] = q
        d.qpos[self.obj_qadr : self.obj_qadr + 3] = self.p_wh + self.R_wh @ obj_pos_h
        d.qpos[self.obj_qadr + 3 : self.obj_qadr + 7] = mat_to_quat(self.R_wh @ quat_to_mat(obj_quat_h))
        d.ctrl[self.act_ids] = np.clip(q, self.q_low, self.q_high)
        mujoco.mj_forward(self.model, d)

    def joint_pos(self, d) -> np.ndarray:
        return d.qpos[self.qadr].copy()

    def object_pose_h(self, d) -> tuple[np.ndarray, np.ndarray]:
        """Object CoM-frame position (m) and orientation quaternion in F_h."""
        p = self.R_wh.T @ (d.xpos[self.obj_body] - self.p_wh)
        return p, mat_to_quat(self.R_wh.T @ d.xmat[self.obj_body].reshape(3, 3))

    def tip_frames(self, d) -> tuple[np.ndarray, np.ndarray]:
        """World positions (4, 3) and rotations (4, 3, 3) of the four tip frames."""
        if self._sites is not None:
            return d.site_xpos[self._sites], d.site_xmat[self._sites].reshape(4, 3, 3)
        rot = d.xmat[self._bodies].reshape(4, 3, 3)  # Menagerie-style tip bodies with the distal frame
        return d.xpos[self._bodies] + rot[:, :, 2] * self._offsets[:, None], rot

    def tip_contact_means(self, d, con=None) -> list:
        """Per fingertip (4): the mean point of its contacts with the object ([x, y, z], m, world) or None where
        it has none. Summed in Python floats in the contacts' order: the arithmetic of the evaluation's recording
        (:func:`per_sample_contacts`, whose np.bincount sums in that order too), so both give equal bits.
        ``con``: ``d.contact`` where the caller has it already (the view of this state's contacts)."""
        if d.ncon == 0:
            return [None, None, None, None]
        if con is None:
            con = d.contact
        pair_tip = self._pair_tip_rows
        cnt, sums = [0, 0, 0, 0], [[0.0, 0.0, 0.0] for _ in range(4)]
        for (g0, g1), (x, y, z) in zip(con.geom.tolist(), con.pos.tolist()):
            t = pair_tip[g0][g1]  # fingertip index of a fingertip-object pair, else -1
            if t >= 0:
                s = sums[t]
                cnt[t] += 1
                s[0] += x
                s[1] += y
                s[2] += z
        return [[v / c for v in s] if c else None for c, s in zip(cnt, sums)]

    def tip_contacts(self, d) -> tuple[np.ndarray, np.ndarray]:
        """Per fingertip: in-contact mask (4,) and mean point of its contacts with the object (4, 3; world,
        NaN where none): :meth:`tip_contact_means` as arrays."""
        means = self.tip_contact_means(d)
        nan = math.nan
        return (
            np.array([p is not None for p in means]),
            np.array([p if p is not None else [nan, nan, nan] for p in means]),
        )

    def tip_object_rows(self, geom: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Which of MuJoCo's contacts (geom pairs (n, 2), contact frames (n, >= 3), world) are fingertip-object:
        their row indices, fingertip index and unit normal from the fingertip into the object (world)."""
        tip = self._pair_tip[geom[:, 0], geom[:, 1]]  # fingertip index of a fingertip-object pair, else -1
        keep = np.flatnonzero(tip >= 0)
        # MuJoCo's contact normal (frame row 0) points from geom 0 to geom 1
        normal = frame[keep, :3] * np.where(geom[keep, 0] == self.obj_geom, -1.0, 1.0)[:, None]
        return keep, tip[keep].astype(np.int64), normal

    def penetration(self, d, con=None) -> float:
        """Deepest contact penetration in the scene (m, >= 0); ``con`` as in :meth:`tip_contact_means`."""
        if d.ncon == 0:
            return 0.0
        return max(0.0, -float((con if con is not None else d.contact).dist.min()))

    def tip_palm_contact(self, d) -> bool:
        """True if any fingertip geom touches a palm geom."""
        n = d.ncon
        if n == 0:
            return False
        g = d.contact.geom
        t0, t1 = self.tip_of_geom[g[:, 0]] >= 0, self.tip_of_geom[g[:, 1]] >= 0
        p0, p1 = self.palm_geom[g[:, 0]], self.palm_geom[g[:, 1]]
        return bool(np.any((t0 & p1) | (t1 & p0)))

    def warnings(self, d) -> int:
        """Total count of MuJoCo warnings so far (bad qacc/qpos/qvel, contact/constraint buffer full, ...)."""
        return sum(d.warning.number.tolist())  # a Python sum: numpy's reduce costs more on 8 counters


def per_sample_contacts(n: int, steps: np.ndarray, tips: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-contact mask (n, 4) and mean contact point per fingertip (n, 4, 3; NaN where none) of ``n`` samples
    from individual contacts: sample index (c,), fingertip index 0..3 (c,), point (c, 3; any frame, kept).
    Sums run in the contacts' order (``np.bincount``), so one state and a whole recording give equal bits."""
    slot = np.asarray(steps, np.int64) * 4 + np.asarray(tips, np.int64) if len(tips) else np.zeros(0, np.int64)
    cnt = np.bincount(slot, minlength=4 * n).reshape(n, 4)
    mask = cnt > 0
    pts = np.full((n, 4, 3), np.nan)
    if len(slot):
        sums = np.stack([np.bincount(slot, pos[:, j], 4 * n) for j in range(3)], axis=1).reshape(n, 4, 3)
        pts[mask] = sums[mask] / cnt[mask][:, None]
    return mask, pts

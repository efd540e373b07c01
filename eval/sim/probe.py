"""Does the simulator reproduce the contact-geometry prior? A scripted rolling probe per fingertip and object.

No hand and no policy: one fingertip (its collision hulls, as spliced into every hand variant) is fixed with its
designed patch facing up, the contact frame on the world axes (X_c = world x, Y_c = world y, Z_c = world z, the
nominal contact point at the origin). The object (a cylinder with its axis along Y_c, or a sphere) rests on the
middle of the patch along X_c
under a normal load (default 1 N, through its centre along the contact normal; gravity off) and is rolled by
a PD torque:

- about Y_c by +theta and -theta (default 20 deg): the contact point moves along X_c on the fingertip; its
  travel (tip frame, from the start to each end) is compared with Montana's pure-rolling arc
  s_f = theta / (kappa_o + kappa_f) along X_c, for the rotation theta the object actually reached;
- about X_c by +theta and -theta: the contact moves along Y_c. Measured: the travel per side and whether the
  contact stayed on a smooth rolling path; classified as ``zero mobility`` (no relative curvature along Y_c:
  the object pivots about the end of its line contact, the contact jumps toward the patch edge instead of
  rolling), or ``nonzero mobility`` (it rolls, travel ~ theta / K_yy); then the torque is released and the
  response recorded: ``restoring`` (the object rolls back at least halfway), ``neutral`` (it stays) or
  ``diverging`` (it rolls further).

Frames and units: SI (m, rad, N); contact points in the tip frame, reported along the contact axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

import fingertips as ft
from fingertips.analysis import ObjectSurface, analyze

from ..errors import EvalError

TOLERANCE = 0.15  # relative: the goal for the X_c travel


@dataclass(frozen=True)
class ProbeSettings:
    """Probe settings: normal ``load`` (N), roll angle ``theta`` (rad), time to roll each way ``roll_s`` (s),
    settle time ``settle_s`` (s), hold time after releasing the torque ``release_s`` (s), PD gains of the
    roll torque (N m/rad, N m s/rad), physics timestep (s) and friction (-)."""

    load: float = 1.0
    theta: float = math.radians(20.0)
    roll_s: float = 1.5
    settle_s: float = 0.5
    release_s: float = 1.0
    kp: float = 0.05
    kd: float = 0.002
    timestep: float = 0.001
    friction: float = 1.0

    def __post_init__(self):
        if not (0.01 <= self.load <= 20.0):
            raise EvalError(f"⟦load_n⟧ = {self.load}; valid: 0.01 to 20 N")
        if not (math.radians(1.0) <= self.theta <= math.radians(60.0)):
            raise EvalError(f"⟦theta_deg⟧ = {math.degrees(self.theta):g}; valid: 1 to 60 deg")


def _scene(tip: ft.FingertipSpec, obj: ObjectSurface, s: ProbeSettings) -> tuple[mujoco.MjModel, float]:
    """The probe's model (fingertip welded to the world, patch up; the object free on top) and the object's
    radius (m)."""
    from hand_models.physics import SimOptions
    from hand_models.splice import tip_mesh_files
    from hand_models.tips import tip_geometry

    from .frames import mat_to_quat

    geo = tip_geometry(tip)
    files = tip_mesh_files(geo)
    spec = mujoco.MjSpec()
    SimOptions(timestep=s.timestep).apply(spec)
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.assets = dict(files)
    R_tc = tip.mapping.tip_R_contact()  # contact axes in the tip frame
    world_R_tip = R_tc.T  # contact frame = world
    centre = tip.contact_point() if tip.kind == "cast" else np.array([tip.stock_radius, 0.0, 0.0])
    body = spec.worldbody.add_body(name="tip", pos=list(-(world_R_tip @ centre)), quat=list(mat_to_quat(world_R_tip)))
    for i, name in enumerate(list(files)[1:]):
        spec.add_mesh(name=f"hull{i}", file=name)
        body.add_geom(
            name=f"tip_collision_{i}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"hull{i}",
            condim=4,
            friction=[s.friction, 0.005, 0.0001],
            solref=[0.004, 1.0],
            solimp=[0.95, 0.99, 0.001, 0.5, 2.0],
        )
    r = obj.radius
    from fingertips.patch import designed_patch

    (u0, u1), _ = designed_patch(tip).extent() if tip.kind == "cast" else ((0.0, 0.0), None)
    ob = spec.worldbody.add_body(name="object", pos=[0.5 * (u0 + u1), 0.0, r + 0.0002])  # the patch's middle
    ob.add_freejoint(name="object_free")
    kw = dict(
        name="object_geom",
        mass=0.02,
        condim=4,
        friction=[s.friction, 0.005, 0.0001],
        solref=[0.004, 1.0],
        solimp=[0.95, 0.99, 0.001, 0.5, 2.0],
    )
    if obj.name == "cylinder":  # axis along Y_c = world y
        ob.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[r, 0.06, 0.0],
            quat=[math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0],
            **kw,
        )
    else:
        ob.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0.0, 0.0], **kw)
    return spec.compile(), r


def _contact_tip(m: mujoco.MjModel, d: mujoco.MjData, R_tc: np.ndarray, centre: np.ndarray) -> np.ndarray | None:
    """Mean contact point between tip and object in contact coordinates relative to the patch centre (m)."""
    pts = [d.contact.pos[i] for i in range(d.ncon)]
    if not pts:
        return None
    tip = m.body("tip").id
    p_world = np.mean(pts, axis=0)
    R = d.xmat[tip].reshape(3, 3)
    p_tip = R.T @ (p_world - d.xpos[tip])
    return R_tc.T @ (p_tip - centre)


def _load_direction(m, d, oid: int) -> np.ndarray:
    """Unit direction (world) from the object into the fingertip along the current contact normal (-z before
    contact), so the normal load has no tangential part that would slide the object off a convex tip."""
    og = int(m.body_geomadr[oid])
    n = np.zeros(3)
    for i in range(d.ncon):
        c = d.contact[i]
        f = c.frame[:3]  # normal from geom 0 to geom 1
        n += f if c.geom[0] == og else -f
    if np.linalg.norm(n) < 1e-9:
        return np.array([0.0, 0.0, -1.0])
    return n / np.linalg.norm(n)


def _roll(
    m,
    d,
    axis: int,
    target: float,
    seconds: float,
    s: ProbeSettings,
    oid: int,
    qadr: int,
    dadr: int,
    torque_on: bool = True,
) -> None:
    """Drive the object's rotation about world axis ``axis`` (0 = x, 1 = y) toward ``target`` (rad) with a PD
    torque for ``seconds`` s, pressing it onto the fingertip with the normal load along the contact normal."""
    n = int(round(seconds / m.opt.timestep))
    for _ in range(n):
        quat = d.qpos[qadr + 3 : qadr + 7]
        rv = np.zeros(3)
        mujoco.mju_quat2Vel(rv, quat, 1.0)
        w = d.qvel[dadr + 3 : dadr + 6]
        tq = np.zeros(3)
        if torque_on:
            tq[axis] = s.kp * (target - rv[axis]) - s.kd * w[axis]
            other = [i for i in range(3) if i != axis]
            tq[other] = -s.kp * rv[other] - s.kd * w[other]  # hold the other rotations at zero
        d.xfrc_applied[oid] = [*(s.load * _load_direction(m, d, oid)), *tq]
        mujoco.mj_step(m, d)


def probe(tip: ft.FingertipSpec, obj_name: str, radius: float, s: ProbeSettings = ProbeSettings()) -> dict:
    """Run the probe for one fingertip and object (``cylinder`` or ``sphere`` of ``radius`` m); returns the
    analytic and simulated values side by side (see the module docstring)."""
    obj = ObjectSurface.named(obj_name, radius)
    ana = analyze(tip, obj)
    m, r = _scene(tip, obj, s)
    d = mujoco.MjData(m)
    oid = m.body("object").id
    j = m.joint("object_free")
    qadr, dadr = int(j.qposadr[0]), int(j.dofadr[0])
    R_tc = tip.mapping.tip_R_contact()
    centre = tip.contact_point() if tip.kind == "cast" else np.array([tip.stock_radius, 0.0, 0.0])
    out = {
        "fingertip": tip.name,
        "object": obj_name,
        "object_radius": r,
        "load_n": s.load,
        "theta_rad": s.theta,
        "K": np.asarray(ana.K).tolist(),
    }
    kxx, kyy = float(ana.K[0, 0]), float(ana.K[1, 1])
    with _muted():
        # ---- X_c: roll about Y_c (world y); the contact runs along X_c
        travel, reached = {}, {}
        for sign in (1, -1):
            mujoco.mj_resetData(m, d)
            _roll(m, d, 1, 0.0, s.settle_s, s, oid, qadr, dadr)
            p0 = _contact_tip(m, d, R_tc, centre)
            a0 = _angle(d, qadr, 1)
            _roll(m, d, 1, sign * s.theta, s.roll_s, s, oid, qadr, dadr)
            p1 = _contact_tip(m, d, R_tc, centre)
            reached[sign] = abs(_angle(d, qadr, 1) - a0)
            travel[sign] = None if p0 is None or p1 is None else float(abs(p1[0] - p0[0]))
        sim_x = [v for v in travel.values() if v is not None]
        theta_x = float(np.mean(list(reached.values())))
        # Montana's arc for the rotation actually reached (the PD torque stops a little short of theta)
        analytic_x = theta_x / kxx if kxx > 1e-9 else None
        mean_x = float(np.mean(sim_x)) if sim_x else None
        out["x"] = {
            "analytic_travel": analytic_x,
            "simulated_travel": [travel[1], travel[-1]],
            "theta_reached_rad": theta_x,
            "analytic_travel_commanded": s.theta / kxx if kxx > 1e-9 else None,
            "simulated_mean": mean_x,
            "relative_error": None if analytic_x is None or mean_x is None else (mean_x - analytic_x) / analytic_x,
            "within_tolerance": (
                analytic_x is not None and mean_x is not None and abs(mean_x - analytic_x) <= TOLERANCE * analytic_x
            ),
            "mobility_table": ana.mobility_x,
        }
        # ---- Y_c: roll about X_c (world x); the contact would run along Y_c
        ytravel, responses = [], []
        for sign in (1, -1):
            mujoco.mj_resetData(m, d)
            _roll(m, d, 0, 0.0, s.settle_s, s, oid, qadr, dadr)
            p0 = _contact_tip(m, d, R_tc, centre)
            _roll(m, d, 0, sign * s.theta, s.roll_s, s, oid, qadr, dadr)
            p1 = _contact_tip(m, d, R_tc, centre)
            rv = np.zeros(3)
            mujoco.mju_quat2Vel(rv, d.qpos[qadr + 3 : qadr + 7], 1.0)
            reached = float(rv[0])
            _roll(m, d, 0, 0.0, s.release_s, s, oid, qadr, dadr, torque_on=False)
            mujoco.mju_quat2Vel(rv, d.qpos[qadr + 3 : qadr + 7], 1.0)
            after = float(rv[0])
            ytravel.append(None if p0 is None or p1 is None else float(abs(p1[1] - p0[1])))
            if abs(after) <= 0.5 * abs(reached):
                responses.append("restoring")
            elif abs(after) > abs(reached) + math.radians(2.0):
                responses.append("diverging")
            else:
                responses.append("neutral")
        analytic_y = s.theta / kyy if kyy > 1e-9 else None
        sim_y = [v for v in ytravel if v is not None]
        mean_y = float(np.mean(sim_y)) if sim_y else None
        half = _patch_half_width(tip)
        if analytic_y is None:
            measured = "zero" if mean_y is None or mean_y < 0.25 * s.theta * r or mean_y >= 0.6 * half else "nonzero"
        else:
            measured = "nonzero" if mean_y is not None and mean_y > 0.25 * analytic_y else "zero"
        out["y"] = {
            "analytic_travel": analytic_y,
            "simulated_travel": ytravel,
            "simulated_mean": mean_y,
            "mobility_table": ana.mobility_y,
            "measured_mobility": measured,
            "table_says": "zero" if ana.mobility_y == "zero" else "nonzero",
            "agrees": measured == ("zero" if ana.mobility_y == "zero" else "nonzero"),
            "response_after_release": responses,
        }
    return out


def _angle(d, qadr: int, axis: int) -> float:
    """The object's rotation (rad) about world axis ``axis`` (rotation-vector component)."""
    rv = np.zeros(3)
    mujoco.mju_quat2Vel(rv, d.qpos[qadr + 3 : qadr + 7], 1.0)
    return float(rv[axis])


def _patch_half_width(tip: ft.FingertipSpec) -> float:
    from fingertips.patch import designed_patch

    (_, _), (v0, v1) = designed_patch(tip).extent()
    return float(min(abs(v0), abs(v1)))


class _muted:
    def __enter__(self):
        from .runner import muted_warnings

        self._cm = muted_warnings()
        self._cm.__enter__()

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)


def probe_many(
    specs, objects=(("cylinder", 0.028), ("sphere", 0.025)), settings: ProbeSettings = ProbeSettings(), on_done=None
) -> list[dict]:
    """:func:`probe` for every fingertip x object (name, radius m)."""
    out = []
    for tip in specs:
        for name, radius in objects:
            out.append(probe(tip, name, radius, settings))
            if on_done:
                on_done(out[-1])
    return out


def markdown(results: list[dict]) -> str:
    """The probe's results as a Markdown table: analytic vs simulated travel along X_c, and the Y_c response."""
    lines = [
        "| fingertip | object | s_f analytic (mm) | s_f simulated (mm) | error | within 15 % | Y_c table | "
        "Y_c simulated | agrees | after release |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        x, y = r["x"], r["y"]
        f = lambda v: "-" if v is None else f"{v * 1e3:.2f}"  # noqa: E731
        err = "-" if x["relative_error"] is None else f"{100 * x['relative_error']:+.0f}%"
        lines.append(
            f"| {r['fingertip']} | {r['object']} | {f(x['analytic_travel'])} | {f(x['simulated_mean'])} | "
            f"{err} | {'yes' if x['within_tolerance'] else 'no'} | {y['mobility_table']} | "
            f"{y['measured_mobility']} ({f(y['simulated_mean'])} mm) | {'yes' if y['agrees'] else 'no'} | "
            f"{'/'.join(y['response_after_release'])} |"
        )
    return "\n".join(lines) + "\n"


def probe_scene(tip: ft.FingertipSpec, obj_name: str, radius: float, s: ProbeSettings = ProbeSettings()):
    """The probe's model for fingertip ``tip`` and object ``obj_name`` (``cylinder`` or ``sphere``) of ``radius`` (m):
    the fingertip welded to the world with its patch up, the contact frame on the world axes (X_c = x, Y_c = y,
    Z_c = z, from the tip into the object), the object free on the middle of the patch, gravity off. Returns
    (MjModel, object radius m). The contact-level perturbation ramps (:mod:`eval.perturb.contact`) use it."""
    return _scene(tip, ObjectSurface.named(obj_name, radius), s)


def load_direction(m: mujoco.MjModel, d: mujoco.MjData, oid: int) -> np.ndarray:
    """Unit direction (world) from the object into the fingertip along the current contact normal (-z before
    contact): the probe's normal load follows it."""
    return _load_direction(m, d, oid)

"""The contact-level press with a compliant skin: the fingertip's pad as a MuJoCo flex, pressed by the object.

The same frame as :mod:`eval.sim.probe`: the fingertip fixed with its designed patch up, the contact frame on
the world axes (X_c = x, Y_c = y, Z_c = z), the nominal contact point at the origin, gravity off. The object
(the can with its axis along Y_c, or the ball) sits on a slide joint along Z_c over the patch's centre and is
pressed by a normal load ramped to each of ``loads`` in turn (default 0.5, 1, 2 N) and held; at the end of each
hold the contact set is read: the patch (:mod:`eval.sim.contact_patch`), the force balance, and the approach
delta (m, the object's travel past first touch of the undeformed surface), from which the normal stiffness is the
secant dF/d(delta) between consecutive loads.

``skin="flex"``: the pad region as a flex (:mod:`hand_models.flex_skin`), integrator ``discrete``;
``skin="rigid"``: the fingertip's collision hulls with the silicone contact parameters of every hand variant
(friction 1, solref 0.004, solimp 0.95/0.99), the same load sequence. Both read side by side with the analytic
Hertz / line-contact patch (:func:`fingertips.analysis.hertz`) and two normal-stiffness estimates: the Hertz
half-space stiffness (point contacts: the secant between consecutive loads of the Hertz approach delta_H,
equivalent sphere R_e = 1 / sqrt(K_xx K_yy)) and a pressed block (E A_H / t: the Hertz patch
area A_H pressed through the skin thickness t under the contact point).

Frames and units: SI (m, N, N/m); patch coordinates along X_c, Y_c from the nominal contact point.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

import fingertips as ft
from fingertips.analysis import ObjectSurface, analyze
from hand_models.flex_skin import POISSON, YOUNG, FlexSkinSpec, add_flex_skin

from ..errors import EvalError
from . import contact_patch

SKINS = ("rigid", "flex")
_SOLIMP = [0.95, 0.99, 0.0001, 0.5, 2.0]


@dataclass(frozen=True)
class PressSettings:
    """The press: normal ``loads`` (N, increasing), ramp time to each ``ramp_s`` (s), hold ``hold_s`` (s),
    physics ``timestep`` (s), the flex ``skin`` (:class:`FlexSkinSpec`) and the object's mass (kg)."""

    loads: tuple[float, ...] = (0.5, 1.0, 2.0)
    ramp_s: float = 0.1
    hold_s: float = 0.25
    timestep: float = 0.001
    skin: FlexSkinSpec = field(default_factory=FlexSkinSpec)
    object_mass: float = 0.02

    def __post_init__(self):
        if not self.loads or any(not (0.01 <= f <= 20.0) for f in self.loads) or list(self.loads) != sorted(self.loads):
            raise EvalError(f"--load-n = {self.loads}; valid: increasing loads from 0.01 to 20 N")


def _object(spec: mujoco.MjSpec, obj: ObjectSurface, s: PressSettings, solref) -> None:
    r = obj.radius
    ob = spec.worldbody.add_body(name="object", pos=[0.0, 0.0, r])
    ob.add_joint(name="object_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, 1.0], damping=0.2)
    kw = dict(name="object_geom", mass=s.object_mass, condim=3, solref=list(solref), solimp=_SOLIMP)
    if obj.name == "cylinder":  # axis along Y_c = world y
        ob.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[r, 0.06, 0.0], quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0], **kw
        )
    else:
        ob.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0.0, 0.0], **kw)


def press_scene(tip: ft.FingertipSpec, obj: ObjectSurface, skin: str, s: PressSettings = PressSettings()):
    """The press model: (MjModel, skin mesh or None). ``skin``: ``flex`` or ``rigid`` (see the module docstring)."""
    from hand_models.physics import SimOptions
    from hand_models.splice import tip_mesh_files
    from hand_models.tips import tip_geometry

    from .frames import mat_to_quat

    if skin not in SKINS:
        raise EvalError(f"--skin = {skin!r}; valid: {', '.join(SKINS)}")
    if tip.kind != "cast":
        raise EvalError(f"--skin {skin}: fingertip {tip.name!r} is not cast; valid: a cast fingertip")
    spec = mujoco.MjSpec()
    SimOptions(timestep=s.timestep).apply(spec)
    spec.option.gravity = [0.0, 0.0, 0.0]
    world_R_tip = tip.mapping.tip_R_contact().T
    body = spec.worldbody.add_body(
        name="tip", pos=list(-(world_R_tip @ tip.contact_point())), quat=list(mat_to_quat(world_R_tip))
    )
    mesh = None
    if skin == "flex":
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE  # see hand_models.flex_skin
        spec.option.solver = mujoco.mjtSolver.mjSOL_CG  # Newton factorises an nv x nv Hessian: 3x slower here
        mesh = add_flex_skin(spec, body, tip, s.skin)
        solref = s.skin.solref
    else:
        files = tip_mesh_files(tip_geometry(tip))
        spec.assets = dict(files)
        solref = (0.004, 1.0)
        for i, name in enumerate(list(files)[1:]):
            spec.add_mesh(name=f"hull{i}", file=name)
            body.add_geom(
                name=f"tip_collision_{i}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"hull{i}",
                condim=3,
                solref=list(solref),
                solimp=_SOLIMP,
            )
    _object(spec, obj, s, solref)
    return spec.compile(), mesh


def _contacts(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, float]:
    """Contact points (n, 2: x, y world = X_c, Y_c; m), their normal forces (n, N) and the net force on the
    object along +z (N)."""
    pts, fn, fz = [], [], 0.0
    og = m.geom("object_geom").id
    f = np.zeros(6)
    for k in range(d.ncon):
        c = d.contact[k]
        mujoco.mj_contactForce(m, d, k, f)
        world = c.frame.reshape(3, 3).T @ f[:3]  # normal and friction, from geom[0] to geom[1]
        fz += world[2] if c.geom[1] == og else -world[2]  # on the object
        pts.append(c.pos[:2].copy())
        fn.append(f[0])
    return np.array(pts).reshape(-1, 2), np.array(fn), fz


def press(tip: ft.FingertipSpec, obj_name: str, radius: float, skin: str, s: PressSettings = PressSettings()) -> dict:
    """Press ``obj_name`` (``cylinder`` or ``sphere`` of ``radius`` m) on ``tip`` with ``skin`` at each load;
    returns per load the measured patch, force balance and approach, the secant stiffnesses (N/m), the cost."""
    obj = ObjectSurface.named(obj_name, radius)
    t0 = time.perf_counter()
    m, mesh = press_scene(tip, obj, skin, s)
    d = mujoco.MjData(m)
    oid = m.body("object").id
    jz = m.joint("object_z")
    qz, vz = int(jz.qposadr[0]), int(jz.dofadr[0])
    kind = analyze(tip, obj, load=1.0).hertz.kind
    rows, steps, prev = [], 0, 0.0
    from .probe import _muted

    with _muted():
        for load in s.loads:
            n_ramp, n_hold = int(round(s.ramp_s / s.timestep)), int(round(s.hold_s / s.timestep))
            for i in range(n_ramp + n_hold):
                d.xfrc_applied[oid, 2] = -(prev + (load - prev) * min(1.0, (i + 1) / n_ramp))
                mujoco.mj_step(m, d)
            steps += n_ramp + n_hold
            prev = load
            finite = bool(np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all())
            pts, fn, fz = _contacts(m, d) if finite else (np.zeros((0, 2)), np.zeros(0), float("nan"))
            patch = contact_patch.measure(pts, fn, kind) if finite else None
            rows.append(
                {
                    "load_n": load,
                    "finite": finite,
                    "net_normal_force": fz,
                    "balance_error": (fz - load) / load if finite else None,
                    "approach": float(-d.qpos[qz] + (s.skin.radius if skin == "flex" else 0.0)) if finite else None,
                    "object_speed": float(abs(d.qvel[vz])) if finite else None,
                    "patch": None if patch is None else patch.to_dict(),
                }
            )
    for a, b in zip(rows, rows[1:], strict=False):
        ok = a["approach"] is not None and b["approach"] is not None and b["approach"] > a["approach"]
        b["stiffness"] = (b["load_n"] - a["load_n"]) / (b["approach"] - a["approach"]) if ok else None
    rows[0]["stiffness"] = None
    cost = time.perf_counter() - t0
    return {
        "fingertip": tip.name,
        "object": obj_name,
        "object_radius": radius,
        "skin": skin,
        "kind": kind,
        "loads": rows,
        "nv": int(m.nv),
        "vertices": None if mesh is None else int(len(mesh.vertices)),
        "spacing_min": None if mesh is None else s.skin.fine,
        "steps": steps,
        "seconds": cost,
    }


def analytic(
    tip: ft.FingertipSpec,
    obj_name: str,
    radius: float,
    s: PressSettings = PressSettings(),
    modulus: float = YOUNG,
    poisson: float = POISSON,
) -> list[dict]:
    """Per load: the Hertz / line-contact patch (m, m^2) and the stiffness estimates (N/m) for the material
    (``modulus`` Pa, ``poisson``; default Dragon Skin 30's, not the flex's numerical Poisson ratio)."""
    obj = ObjectSurface.named(obj_name, radius)
    E, nu = modulus, poisson
    e_star = E / (1.0 - nu**2)
    t = skin_thickness(tip)
    out, prev = [], None
    for load in s.loads:
        ana = analyze(tip, obj, load=load, modulus=E, poisson=nu)
        h = ana.hertz
        row = {"load_n": load, "kind": h.kind, "a_x": h.a_x, "a_y": h.a_y, "area": None, "stiffness_hertz": None}
        delta = None
        if h.kind == "point":
            row["area"] = math.pi * h.a_x * h.a_y
            # equivalent sphere R_e = 1 / sqrt(kx ky) (Johnson 4.2): delta = (9 P^2 / (16 E*^2 R_e))^(1/3)
            r_e = 1.0 / math.sqrt(float(ana.K[0, 0]) * float(ana.K[1, 1]))
            delta = (9.0 * load**2 / (16.0 * e_star**2 * r_e)) ** (1.0 / 3.0)
            if prev is not None:  # the secant between consecutive loads, as the simulated stiffness is measured
                row["stiffness_hertz"] = (load - prev[0]) / (delta - prev[1])
        elif h.kind == "line":
            row["area"] = 4.0 * h.a_x * h.a_y
            row["line_length"] = 2.0 * h.a_y
        row["hertz_approach"] = delta
        row["stiffness_block"] = None if row["area"] is None else E * row["area"] / t
        prev = None if delta is None else (load, delta)
        out.append(row)
    return out


def skin_thickness(tip: ft.FingertipSpec) -> float:
    """Skin thickness (m) under the nominal contact point: palmar surface to the core's palmar face."""
    return float(tip.contact_point()[0] - tip.core.x_max)


def compare(
    specs,
    objects=(("cylinder", 0.028), ("sphere", 0.025)),
    s: PressSettings = PressSettings(),
    on_done=None,
    modulus: float = YOUNG,
    poisson: float = POISSON,
) -> list[dict]:
    """For every cast fingertip x object: analytic, flex and rigid press side by side. The material's Young's
    ``modulus`` (Pa) sets the flex's and the analytic one; its ``poisson`` the analytic one (the flex keeps its
    numerical Poisson ratio, ``s.skin.poisson``)."""
    from dataclasses import replace

    s = replace(s, skin=replace(s.skin, young=modulus))
    out = []
    for tip in specs:
        if tip.kind != "cast":
            continue
        for name, radius in objects:
            out.append(
                {
                    "fingertip": tip.name,
                    "object": name,
                    "object_radius": radius,
                    "analytic": analytic(tip, name, radius, s, modulus, poisson),
                    "flex": press(tip, name, radius, "flex", s),
                    "rigid": press(tip, name, radius, "rigid", s),
                }
            )
            if on_done:
                on_done(out[-1])
    return out


def _resolved(value: float | None, spacing: float) -> bool:
    """A patch length (m) is measured credibly when it spans at least two vertex spacings of the flex."""
    return value is not None and value >= 2.0 * spacing


def markdown(results: list[dict]) -> str:
    """Analytic / flex / rigid side by side per fingertip x object x load (mm, mm^2, N/mm). A flex length whose
    analytic value is under two vertex spacings is printed ``unres.`` (not resolved by the mesh)."""
    head = (
        "| fingertip | object | F (N) | kind | a_x ana / flex / rigid (mm) | a_y ana / flex / rigid (mm) | "
        "area ana / flex hull / rigid (mm²) | line ana / flex (mm) | k Hertz / block / flex / rigid (N/mm) | "
        "flex balance |"
    )
    lines = [head, "|" + "---|" * 10]
    mm = lambda v: "-" if v is None else f"{v * 1e3:.2f}"  # noqa: E731
    mm2 = lambda v: "-" if v is None else f"{v * 1e6:.1f}"  # noqa: E731
    kn = lambda v: "-" if v is None else f"{v / 1e3:.2f}"  # noqa: E731
    for r in results:
        h = r["flex"]["spacing_min"]
        for ana, fx, rg in zip(r["analytic"], r["flex"]["loads"], r["rigid"]["loads"], strict=True):
            fp, rp = fx["patch"] or {}, rg["patch"] or {}

            def flex_len(key, ana_value, fp=fp, h=h):
                if not fp:
                    return "-"
                return mm(fp[key]) if _resolved(ana_value, h) else "unres."

            rigid_area = "-" if not rp else ("1 pt" if rp["n"] == 1 else mm2(rp["area"]))
            line = "-"
            if ana["kind"] == "line":
                line = f"{mm(ana.get('line_length'))} / {mm(fp.get('line_length')) if fp else '-'}"
            bal = "-" if fx["balance_error"] is None else f"{100 * fx['balance_error']:+.1f} %"
            lines.append(
                f"| {r['fingertip']} | {r['object']} | {ana['load_n']:g} | {ana['kind']} | "
                f"{mm(ana['a_x'])} / {flex_len('a_x', ana['a_x'])} / {mm(rp.get('a_x'))} | "
                f"{mm(ana['a_y'])} / {flex_len('a_y', ana['a_y'])} / {mm(rp.get('a_y'))} | "
                f"{mm2(ana['area'])} / {mm2(fp.get('area'))} / {rigid_area} | {line} | "
                f"{kn(ana['stiffness_hertz'])} / {kn(ana['stiffness_block'])} / {kn(fx.get('stiffness'))} / "
                f"{kn(rg.get('stiffness'))} | {bal} |"
            )
    return "\n".join(lines) + "\n"

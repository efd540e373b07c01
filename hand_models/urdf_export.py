"""URDF of a compiled MJCF hand (for MJCF bases such as Menagerie's ``right_hand.xml``).

Generic for a tree of hinge joints: one link per body (names kept), a revolute joint per hinge
(fixed joint for a body without joints), inertials from the compiled model, mesh geoms written as
STL files in their compiled mesh frame (so each geom's URDF origin is simply its compiled pose),
boxes/spheres/cylinders as primitives, capsules as a cylinder plus two spheres. Collision geoms
(contype or conaffinity set) become ``<collision name=geom name>``; the others ``<visual>``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import trimesh
from lxml import etree

from fingertips.common import mesh_bytes

from .errors import HandModelError

_G = mujoco.mjtGeom


def _f(v) -> str:
    return " ".join(f"{float(x) + 0.0:.9g}" for x in np.atleast_1d(v))


def _rpy(quat) -> str:
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(quat, dtype=float))
    r = r.reshape(3, 3)
    pitch = float(np.arcsin(-np.clip(r[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(r[2, 1], r[2, 2]))
    yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    return _f([roll, pitch, yaw])


def _origin(parent, pos, quat) -> None:
    etree.SubElement(parent, "origin", xyz=_f(pos), rpy=_rpy(quat))


def mjcf_to_urdf(model: mujoco.MjModel, mesh_prefix: str = "meshes/urdf") -> tuple[str, dict[str, bytes]]:
    """URDF text of ``model`` and the mesh files it references (relative name -> binary STL bytes, m)."""
    files: dict[str, bytes] = {}
    root = etree.Element("robot", name=model.names[: model.names.index(b"\0")].decode() or "robot")
    mat = etree.SubElement(root, "material", name="grey")
    etree.SubElement(mat, "color", rgba="0.5 0.5 0.5 1")
    for b in range(1, model.nbody):
        name = model.body(b).name
        link = etree.SubElement(root, "link", name=name)
        for g in np.flatnonzero(model.geom_bodyid == b):
            _geom(model, int(g), link, files, mesh_prefix)
        if model.body_mass[b] > 0:
            ine = etree.SubElement(link, "inertial")
            _origin(ine, model.body_ipos[b], model.body_iquat[b])
            etree.SubElement(ine, "mass", value=f"{model.body_mass[b]:.9g}")
            i = model.body_inertia[b]
            etree.SubElement(
                ine, "inertia", ixx=f"{i[0]:.9g}", iyy=f"{i[1]:.9g}", izz=f"{i[2]:.9g}", ixy="0", ixz="0", iyz="0"
            )
    for b in range(1, model.nbody):
        parent = int(model.body_parentid[b])
        if parent == 0:
            continue  # a root link
        name, nj = model.body(b).name, int(model.body_jntnum[b])
        if nj > 1 or (nj == 1 and model.jnt_type[model.body_jntadr[b]] != mujoco.mjtJoint.mjJNT_HINGE):
            raise HandModelError(
                f"body {name!r} has {nj} joint(s) that are not one hinge; valid: hinge joints only for URDF export"
            )
        j = int(model.body_jntadr[b])
        joint = etree.SubElement(
            root, "joint", name=model.joint(j).name if nj else f"{name}_joint", type="revolute" if nj else "fixed"
        )
        etree.SubElement(joint, "parent", link=model.body(parent).name)
        etree.SubElement(joint, "child", link=name)
        _origin(joint, model.body_pos[b], model.body_quat[b])
        if nj:
            if np.linalg.norm(model.jnt_pos[j]) > 1e-12:
                raise HandModelError(f"joint {model.joint(j).name!r} is off its body origin; valid: jnt pos 0")
            etree.SubElement(joint, "axis", xyz=_f(model.jnt_axis[j]))
            lo, hi = model.jnt_range[j]
            effort = _effort(model, j)
            etree.SubElement(
                joint, "limit", lower=f"{lo:.9g}", upper=f"{hi:.9g}", effort=f"{effort:.9g}", velocity="6.283"
            )
            etree.SubElement(joint, "dynamics", damping=f"{model.dof_damping[model.jnt_dofadr[j]]:.9g}")
    ext = etree.SubElement(root, "mujoco")
    etree.SubElement(ext, "compiler", balanceinertia="true", discardvisual="false", fusestatic="false")
    text = etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="utf-8").decode()
    return text, files


def _effort(model: mujoco.MjModel, j: int) -> float:
    for a in range(model.nu):
        if model.actuator_trnid[a, 0] == j and model.actuator_forcelimited[a]:
            return float(np.max(np.abs(model.actuator_forcerange[a])))
    return 0.5


def _geom(model: mujoco.MjModel, g: int, link, files: dict, prefix: str) -> None:
    collision = bool(model.geom_contype[g] or model.geom_conaffinity[g])
    kind = int(model.geom_type[g])
    size = model.geom_size[g]
    name = model.geom(g).name
    pos, quat = model.geom_pos[g], model.geom_quat[g]
    shapes: list[tuple[str, dict, np.ndarray]] = []
    if kind == _G.mjGEOM_BOX:
        shapes.append(("box", {"size": _f(2 * size)}, pos))
    elif kind == _G.mjGEOM_SPHERE:
        shapes.append(("sphere", {"radius": f"{size[0]:.9g}"}, pos))
    elif kind == _G.mjGEOM_CYLINDER:
        shapes.append(("cylinder", {"radius": f"{size[0]:.9g}", "length": f"{2 * size[1]:.9g}"}, pos))
    elif kind == _G.mjGEOM_CAPSULE:
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, quat)
        axis = r.reshape(3, 3)[:, 2] * size[1]
        shapes.append(("cylinder", {"radius": f"{size[0]:.9g}", "length": f"{2 * size[1]:.9g}"}, pos))
        shapes += [
            ("sphere", {"radius": f"{size[0]:.9g}"}, pos + axis),
            ("sphere", {"radius": f"{size[0]:.9g}"}, pos - axis),
        ]
    elif kind == _G.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        mname = model.mesh(m).name
        rel = f"{prefix}/{mname}.stl"
        if rel not in files:
            v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
            f0, nf = model.mesh_faceadr[m], model.mesh_facenum[m]
            mesh = trimesh.Trimesh(
                model.mesh_vert[v0 : v0 + nv].astype(float), model.mesh_face[f0 : f0 + nf], process=False
            )
            files[rel] = mesh_bytes(mesh, "stl", 1.0)
        shapes.append(("mesh", {"filename": rel}, pos))
    else:
        return  # planes, ellipsoids, hfields: not part of an Allegro hand
    for i, (shape, attrs, p) in enumerate(shapes):
        el = etree.SubElement(link, "collision" if collision else "visual")
        if collision and name:
            el.set("name", name if len(shapes) == 1 else f"{name}_{i}")
        _origin(el, p, quat)
        etree.SubElement(etree.SubElement(el, "geometry"), shape, **attrs)
        if not collision:
            etree.SubElement(el, "material", name="grey")

"""Splice a fingertip into the four tip bodies of an Allegro MjSpec (any base with Menagerie names).

Only the tip bodies change: their geoms and sites are replaced by the fingertip's visual mesh
(class ``tip_visual``), its collision hulls ``{f}_tip_collision_<i>`` (class ``tip_collision``,
silicone contact parameters) and the site ``{f}_tip_site``, all placed in the Allegro tip frame
(distal frame + 26.7 mm / thumb 42.3 mm along z) whatever the tip body's own frame is; the tip
body gets the fingertip's mass and inertia as an explicit inertial.
"""

from __future__ import annotations

import re

import mujoco
import numpy as np

from fingertips.common import mesh_bytes

from . import kinematics as kin
from .builtin import TipContact, add_tip_collision_default
from .errors import HandModelError
from .tips import TipGeometry

MESH_PREFIX = "tipcast"
SILICONE_RGBA = (0.85, 0.55, 0.35, 1.0)


def tip_mesh_files(tip: TipGeometry) -> dict[str, bytes]:
    """Mesh file name -> binary STL bytes (m, tip frame) of the visual mesh and the hulls of ``tip``
    (visual first, then hulls in order). Memoised per fingertip spec and decomposition."""
    key = (tip.spec, tip.decomposition.report["key"])
    if key not in _FILES:
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", tip.spec.name)
        files = {f"{MESH_PREFIX}_{name}_visual.stl": mesh_bytes(tip.visual, "stl", 1.0)}
        for i, h in enumerate(tip.hulls):
            files[f"{MESH_PREFIX}_{name}_hull_{i}.stl"] = mesh_bytes(h, "stl", 1.0)
        if len(_FILES) > 64:
            _FILES.clear()
        _FILES[key] = files
    return dict(_FILES[key])


_FILES: dict = {}


def _pose(pos, quat) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = kin.quat_to_matrix(quat)
    t[:3, 3] = pos
    return t


def _matrix_to_quat(r: np.ndarray) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, dtype=float).reshape(9))
    return [float(v) for v in (q if q[0] >= 0 else -q)]


def check_tip_bodies(spec: mujoco.MjSpec, where: str) -> None:
    """Raise HandModelError unless ``spec`` has the four Allegro tip bodies (Menagerie names)."""
    missing = [b for b in kin.TIP_BODIES if spec.body(b) is None]
    if missing:
        raise HandModelError(
            f"base = {where} has no Allegro tip bodies {', '.join(missing)}; valid: an Allegro "
            "hand model with bodies ff_tip, mf_tip, rf_tip, th_tip (MJCF) or links "
            "link_3.0_tip, link_7.0_tip, link_11.0_tip, link_15.0_tip (URDF)"
        )


def body_T_tip(model: mujoco.MjModel, finger: kin.Finger) -> np.ndarray:
    """4x4 pose of the Allegro tip frame in the tip body's frame, from the compiled ``model``:
    inv(distal_T_body) @ distal_T_tip, where the tip body's parent is the distal body."""
    b = model.body(finger.tip_body)
    distal_T_body = _pose(b.pos, b.quat)
    distal_T_tip = np.eye(4)
    distal_T_tip[2, 3] = finger.tip_offset
    return np.linalg.inv(distal_T_body) @ distal_T_tip


def splice(spec: mujoco.MjSpec, tip: TipGeometry, contact: TipContact = TipContact(), where: str = "base") -> None:
    """Replace the four tip bodies' geoms, sites and inertials in ``spec`` (in place) with ``tip``."""
    check_tip_bodies(spec, where)
    model = spec.compile()
    for f in kin.HAND:
        if model.body(f.tip_body).parentid[0] != model.body(f.distal_body).id:
            raise HandModelError(
                f"base = {where}: body {f.tip_body} is not a child of {f.distal_body}; "
                "valid: Menagerie wonik_allegro body tree"
            )
    _ensure_classes(spec, contact)
    files = tip_mesh_files(tip)
    assets = dict(spec.assets)
    assets.update(files)
    spec.assets = assets
    names = list(files)
    for n in names:
        spec.add_mesh(name=n[:-4], file=n)
    vis_cls, col_cls = spec.find_default("tip_visual"), spec.find_default("tip_collision")
    for f in kin.HAND:
        body = spec.body(f.tip_body)
        t = body_T_tip(model, f)
        for el in list(body.geoms) + list(body.sites):
            spec.delete(el)
        pos, quat = [float(v) for v in t[:3, 3]], _matrix_to_quat(t[:3, :3])
        body.add_geom(
            vis_cls,
            name=f"{f.name}_tip_visual",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=names[0][:-4],
            pos=pos,
            quat=quat,
        )
        for i, n in enumerate(names[1:]):
            body.add_geom(
                col_cls,
                name=f"{f.name}_tip_collision_{i}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=n[:-4],
                pos=pos,
                quat=quat,
            )
        body.add_site(name=f"{f.name}_tip_site", pos=pos, quat=quat, size=[0.002, 0.0, 0.0], group=4)
        r = t[:3, :3]
        inertia = r @ np.asarray(tip.inertial.inertia) @ r.T
        body.explicitinertial = True
        body.mass = float(tip.inertial.mass)
        body.ipos = [float(v) for v in t[:3, :3] @ np.asarray(tip.inertial.com) + t[:3, 3]]
        body.iquat = [1.0, 0.0, 0.0, 0.0]
        body.fullinertia = [
            float(inertia[0, 0]),
            float(inertia[1, 1]),
            float(inertia[2, 2]),
            float(inertia[0, 1]),
            float(inertia[0, 2]),
            float(inertia[1, 2]),
        ]


def _ensure_classes(spec: mujoco.MjSpec, contact: TipContact) -> None:
    """Give ``spec`` the classes ``tip_visual`` and ``tip_collision`` (silicone contact) and the silicone material."""
    if spec.material("tipcast_silicone") is None:
        spec.add_material(name="tipcast_silicone", rgba=list(SILICONE_RGBA))
    vis = spec.find_default("tip_visual")
    if vis is None:
        vis = spec.add_default("tip_visual", spec.default)
        vis.geom.contype = 0
        vis.geom.conaffinity = 0
        vis.geom.group = 2
    vis.geom.material = "tipcast_silicone"
    vis.geom.type = mujoco.mjtGeom.mjGEOM_MESH
    col = spec.find_default("tip_collision")
    if col is None:
        add_tip_collision_default(spec, spec.default, contact)
    else:
        col.geom.type = mujoco.mjtGeom.mjGEOM_MESH
        col.geom.condim = int(contact.condim)
        col.geom.friction = [float(v) for v in contact.friction]
        col.geom.solref = [float(v) for v in contact.solref]
        col.geom.solimp = [*(float(v) for v in contact.solimp), 0.5, 2.0]

"""Splice a fingertip into a user's Allegro URDF (SimLab / HORA link names): the four tip links get the
fingertip's visual mesh, its hulls as separate ``<collision name="{f}_tip_collision_<i>">`` elements
and its inertial, placed in the Allegro tip frame; everything else is kept as it is, except that
mesh filenames are rewritten to the variant folder's relative copies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lxml import etree

from . import kinematics as kin
from .bases import URDF_TIP_LINKS
from .errors import HandModelError


def _rpy_xyz(t: np.ndarray) -> tuple[str, str]:
    r = t[:3, :3]
    pitch = float(np.arcsin(-np.clip(r[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(r[2, 1], r[2, 2]))
    yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    fmt = lambda v: " ".join(f"{float(x) + 0.0:.12g}" for x in v)  # noqa: E731 (no "-0")
    return fmt([roll, pitch, yaw]), fmt(t[:3, 3])


def _link_T(joint: etree._Element) -> np.ndarray:
    origin = joint.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0").split() if origin is not None else [0, 0, 0])]
    rpy = [float(v) for v in (origin.get("rpy", "0 0 0").split() if origin is not None else [0, 0, 0])]
    t = np.eye(4)
    t[:3, :3] = kin.quat_to_matrix(kin.rpy_to_quat(tuple(rpy)))
    t[:3, 3] = xyz
    return t


def splice_urdf(
    urdf_text: bytes, mesh_map: dict[str, str], visual: str, hulls: list[str], inertial, source: str = "base"
) -> str:
    """Return the URDF ``urdf_text`` with its tip links replaced (see the module docstring).

    ``mesh_map`` maps the base's mesh filenames to their new relative paths; ``visual``/``hulls``
    are the fingertip mesh paths relative to the URDF; ``inertial`` (tip frame, SI).
    """
    root = etree.fromstring(urdf_text, etree.XMLParser(remove_blank_text=True))
    for el in root.iter("mesh"):
        if el.get("filename") in mesh_map:
            el.set("filename", mesh_map[el.get("filename")])
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.find("child").get("link"): el for el in root.findall("joint") if el.find("child") is not None}
    for f in kin.HAND:
        name = URDF_TIP_LINKS[f.name]
        link, joint = links.get(name), joints.get(name)
        if link is None or joint is None:
            raise HandModelError(f"base = {source!r} has no tip link {name} on a fixed joint; valid: an Allegro URDF")
        distal_T_tip = np.eye(4)
        distal_T_tip[2, 3] = f.tip_offset
        link_T_tip = np.linalg.inv(_link_T(joint)) @ distal_T_tip
        rpy, xyz = _rpy_xyz(link_T_tip)
        for child in list(link):
            link.remove(child)
        vis = etree.SubElement(link, "visual")
        etree.SubElement(vis, "origin", xyz=xyz, rpy=rpy)
        etree.SubElement(etree.SubElement(vis, "geometry"), "mesh", filename=visual)
        etree.SubElement(etree.SubElement(vis, "material", name="tipcast_silicone"), "color", rgba="0.85 0.55 0.35 1")
        for i, h in enumerate(hulls):
            col = etree.SubElement(link, "collision", name=f"{f.name}_tip_collision_{i}")
            etree.SubElement(col, "origin", xyz=xyz, rpy=rpy)
            etree.SubElement(etree.SubElement(col, "geometry"), "mesh", filename=h)
        r = link_T_tip[:3, :3]
        inertia = r @ np.asarray(inertial.inertia) @ r.T
        com = r @ np.asarray(inertial.com) + link_T_tip[:3, 3]
        ine = etree.SubElement(link, "inertial")
        etree.SubElement(ine, "origin", xyz=" ".join(f"{v:.12g}" for v in com), rpy="0 0 0")
        etree.SubElement(ine, "mass", value=f"{inertial.mass:.12g}")
        etree.SubElement(
            ine,
            "inertia",
            ixx=f"{inertia[0, 0]:.12g}",
            ixy=f"{inertia[0, 1]:.12g}",
            ixz=f"{inertia[0, 2]:.12g}",
            iyy=f"{inertia[1, 1]:.12g}",
            iyz=f"{inertia[1, 2]:.12g}",
            izz=f"{inertia[2, 2]:.12g}",
        )
    if root.find("mujoco") is None:
        ext = etree.SubElement(root, "mujoco")
        etree.SubElement(ext, "compiler", balanceinertia="true", discardvisual="false", fusestatic="false")
    return etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="utf-8").decode()


def unique_mesh_names(paths: dict[str, str], prefix: str = "base") -> dict[str, str]:
    """Base mesh filename -> relative destination ``{prefix}/<file name>`` (deduplicated, stable)."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for name in sorted(paths):
        stem = Path(paths[name]).name
        cand, k = stem, 1
        while cand in used:
            cand = f"{Path(stem).stem}_{k}{Path(stem).suffix}"
            k += 1
        used.add(cand)
        out[name] = f"{prefix}/{cand}"
    return out

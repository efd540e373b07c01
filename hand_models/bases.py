"""Base hand models: the embedded one, a user's MJCF (Menagerie ``wonik_allegro``) or URDF (SimLab
``allegro_hand_description``, HORA ``allegro.urdf``), or Menagerie by name via ``robot_descriptions``.

Every base comes back as an ``MjSpec`` with Menagerie names (URDF bases are converted: links and
joints renamed, the palm posed palm-up as in Menagerie, position actuators ``ffa0..tha3`` added,
kp 3, force limit 0.5 N m), plus a :class:`BaseInfo` saying where it came from.
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
from lxml import etree

from . import kinematics as kin
from .builtin import TipContact, builtin_spec
from .errors import HandModelError

BUILTIN = "builtin"
MENAGERIE = "menagerie"

#: Upstream URDF link / joint names -> Menagerie names (SimLab and HORA share them).
URDF_LINKS = {"palm_link": "palm", "base_link": "palm"}
URDF_JOINTS: dict[str, str] = {}
for _fi, _f in enumerate(kin.HAND):
    for _li, _link in enumerate(_f.links):
        URDF_LINKS[f"link_{4 * _fi + _li}.0"] = _link.name
        URDF_JOINTS[f"joint_{4 * _fi + _li}.0"] = _link.joint
    URDF_LINKS[f"link_{4 * _fi + 3}.0_tip"] = _f.tip_body
URDF_TIP_LINKS = {f.name: f"link_{4 * i + 3}.0_tip" for i, f in enumerate(kin.HAND)}


@dataclass(frozen=True)
class BaseInfo:
    """Where a base came from: ``kind`` (builtin | mjcf | urdf), ``name``, source ``path`` (None for
    builtin), its sha256, and for URDF bases the resolved mesh files (URDF filename -> absolute path)."""

    kind: str
    name: str
    path: str | None = None
    sha256: str | None = None
    urdf_meshes: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "name": self.name, "path": self.path, "sha256": self.sha256}


def resolve_base(base: str | os.PathLike) -> BaseInfo:
    """Check ``base`` (``builtin``, ``menagerie``, or a path to an .xml MJCF / .urdf file) and describe it."""
    if str(base) == BUILTIN:
        return BaseInfo(BUILTIN, BUILTIN)
    if str(base) == MENAGERIE:
        try:
            from robot_descriptions import allegro_hand_mj_description as desc  # type: ignore
        except Exception as exc:  # not installed or offline
            raise HandModelError(
                f"base = menagerie needs the robot_descriptions package online ({exc.__class__.__name__}); "
                "valid: builtin, or a path to Menagerie's wonik_allegro/right_hand.xml"
            ) from None
        base = desc.MJCF_PATH
    from fingertips.common import shown

    path = Path(base).expanduser()
    if not os.path.isfile(path):
        raise HandModelError(
            f"base = {shown(str(base))} is not a file; valid: builtin, menagerie, or a path to an "
            "Allegro MJCF (.xml) or URDF (.urdf)"
        )
    suffix = path.suffix.lower()
    if suffix not in (".xml", ".mjcf", ".urdf"):
        raise HandModelError(f"base = {shown(str(base))} has suffix {suffix!r}; valid: .xml (MJCF) or .urdf")
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise HandModelError(
            f"base = {shown(str(base))} cannot be read ({exc.strerror}); valid: a readable MJCF or URDF file"
        ) from None
    kind = "urdf" if suffix == ".urdf" else "mjcf"
    info = BaseInfo(kind, path.stem, str(path.resolve()), digest)
    if kind == "urdf":
        info = BaseInfo(kind, path.stem, info.path, digest, urdf_mesh_paths(path))
    return info


def base_spec(info: BaseInfo, contact: TipContact = TipContact()) -> mujoco.MjSpec:
    """A fresh MjSpec of the base ``info`` (Menagerie names; see the module docstring)."""
    if info.kind == BUILTIN:
        return builtin_spec(contact)
    if info.kind == "mjcf":
        try:
            spec = mujoco.MjSpec.from_file(info.path)
            spec.compile()
        except Exception as exc:
            raise HandModelError(f"base = {info.path!r} does not load in MuJoCo: {_one_line(exc)}") from None
        return spec
    return urdf_to_spec(Path(info.path), info.urdf_meshes)


def urdf_mesh_paths(urdf: Path) -> dict[str, str]:
    """URDF mesh filename -> absolute path: ``package://PKG/rest`` and relative names are looked up
    against the URDF's folder and its parents (and a folder named PKG among them)."""
    root = _parse(urdf)
    out: dict[str, str] = {}
    for el in root.iter("mesh"):
        name = el.get("filename", "")
        if name and name not in out:
            out[name] = str(_find_mesh(urdf, name))
    return out


def _find_mesh(urdf: Path, name: str) -> Path:
    rel = name
    pkg = None
    if name.startswith("package://"):
        pkg, _, rel = name[len("package://") :].partition("/")
    elif name.startswith("file://"):
        rel = name[len("file://") :]
    if os.path.isabs(rel) and Path(rel).is_file():
        return Path(rel)
    folders = [urdf.resolve().parent, *list(urdf.resolve().parents)[:3]]
    for folder in folders:
        for cand in [folder / rel] + ([folder / pkg / rel] if pkg else []):
            if cand.is_file():
                return cand.resolve()
    raise HandModelError(
        f"base = {str(urdf)!r}: mesh {name!r} not found next to the URDF or in its parent folders; "
        "valid: package:// or relative paths whose files exist"
    )


def _parse(path: Path) -> etree._Element:
    try:
        return etree.parse(str(path), etree.XMLParser(remove_blank_text=False)).getroot()
    except (etree.XMLSyntaxError, OSError) as exc:
        raise HandModelError(f"base = {str(path)!r} is not valid XML: {_one_line(exc)}") from None


def urdf_to_spec(urdf: Path, meshes: dict[str, str]) -> mujoco.MjSpec:
    """Convert an Allegro URDF into an MjSpec with Menagerie names, palm-up palm pose, contact
    excludes and position actuators (MuJoCo's URDF import gives none)."""
    root = _parse(urdf)
    links = {el.get("name") for el in root.iter("link")}
    missing = [t for t in URDF_TIP_LINKS.values() if t not in links]
    if missing:
        raise HandModelError(
            f"base = {str(urdf)!r} has no Allegro tip links {', '.join(missing)}; valid: an Allegro "
            "URDF with links link_3.0_tip, link_7.0_tip, link_11.0_tip, link_15.0_tip"
        )
    for el in root.iter("mesh"):
        el.set("filename", meshes[el.get("filename")])
    for el in root.findall("mujoco"):
        root.remove(el)
    ext = etree.SubElement(root, "mujoco")
    etree.SubElement(
        ext, "compiler", balanceinertia="true", discardvisual="false", fusestatic="false", strippath="false"
    )
    try:
        spec = mujoco.MjSpec.from_string(etree.tostring(root).decode())
        spec.compile()
    except Exception as exc:
        raise HandModelError(f"base = {str(urdf)!r} does not compile in MuJoCo: {_one_line(exc)}") from None
    spec.modelname = "allegro_right"
    for body in spec.bodies:
        if body.name in URDF_LINKS:
            body.name = URDF_LINKS[body.name]
    for joint in spec.joints:
        if joint.name in URDF_JOINTS:
            joint.name = URDF_JOINTS[joint.name]
    palm = spec.body("palm")
    if palm is None:
        raise HandModelError(f"base = {str(urdf)!r} has no palm link (palm_link or base_link); valid: an Allegro URDF")
    palm.quat = list(kin.WORLD_QUAT_PALM)
    for a, b in kin.CONTACT_EXCLUDES:
        if spec.body(a) is not None and spec.body(b) is not None:
            spec.add_exclude(bodyname1=a, bodyname2=b)
    for name in kin.JOINT_NAMES:
        joint = spec.joint(name)
        if joint is None:
            raise HandModelError(
                f"base = {str(urdf)!r} lacks the Allegro joint for {name}; valid: an Allegro URDF "
                "with joints joint_0.0 .. joint_15.0"
            )
        act = spec.add_actuator(name=name.replace("j", "a"), target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kin.KP)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(joint.range)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-kin.FORCE_LIMIT, kin.FORCE_LIMIT]
    return spec


def _one_line(exc: BaseException) -> str:
    return re.sub(r"\s+", " ", str(exc)).strip()[:300]

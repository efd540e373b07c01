"""URDF of the embedded hand through ``allegro.urdf.xacro`` (the project's own xacro, with a
``fingertip`` macro), fed from :mod:`hand_models.kinematics` via a generated properties include (one ``kin`` dict)."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import fingertips as ft

from . import kinematics as kin
from .errors import HandModelError
from .inertia import tip_inertial

XACRO = Path(__file__).with_name("allegro.urdf.xacro")
JOINT_VELOCITY = 6.283  # rad/s (HORA's URDF)


def _num(v: float) -> float:
    return float(f"{float(v):.12g}")


def _vec(v) -> str:
    return " ".join(f"{float(x) + 0.0:.12g}" for x in v)


def kinematics_data(visual: str | None = None, hulls: list[str] | tuple[str, ...] = (), inertial=None) -> dict:
    """The xacro's input (SI; vectors as space-separated strings): links, joints, tip offsets and the
    tip (``visual`` mesh filename and ``hulls`` collision filenames, relative to the URDF; None ->
    the stock tip as primitives)."""

    def box(b: kin.Box, mass: float) -> dict:
        return {
            "mass": mass,
            "box_size": _vec(2 * h for h in b.half),
            "box_xyz": _vec(b.pos),
            "inertia": _vec(b.inertia(mass)),
        }

    links = {"palm": box(kin.PALM.box, kin.PALM.mass)}
    for f in kin.HAND:
        for link in f.links:
            links[link.name] = {
                "joint": link.joint,
                "xyz": _vec(link.pos),
                "rpy": _vec(link.rpy),
                "axis": _vec(link.axis),
                "lower": link.range[0],
                "upper": link.range[1],
                **box(link.box, link.mass),
            }
    if inertial is None:
        inertial = tip_inertial(ft.preset("stock"))
    i = inertial.full()
    tip = {
        "visual": visual or "",
        "hulls": list(hulls),
        "mass": inertial.mass,
        "com": _vec(inertial.com),
        "ixx": i[0],
        "iyy": i[1],
        "izz": i[2],
        "ixy": i[3],
        "ixz": i[4],
        "iyz": i[5],
        "stock_radius": kin.STOCK_TIP_RADIUS,
        "stock_length": 2 * kin.STOCK_TIP_HALF,
        "stock_z": kin.STOCK_TIP_Z,
    }
    return {
        "links": links,
        "tip": tip,
        "tip_offsets": {f.name: f.tip_offset for f in kin.HAND},
        "damping": kin.DAMPING,
        "effort": kin.FORCE_LIMIT,
        "velocity": JOINT_VELOCITY,
    }


def _expr(o) -> str:
    """``o`` as a Python expression xacro can evaluate (dict(...) for dicts, sorted keys)."""
    if isinstance(o, dict):
        return "dict(" + ", ".join(f"{k}={_expr(o[k])}" for k in sorted(o)) + ")"
    if isinstance(o, (list, tuple)):
        return "[" + ", ".join(_expr(v) for v in o) + "]"
    if isinstance(o, bool) or o is None:
        return repr(o)
    if isinstance(o, (int, float)):
        return repr(_num(o))
    return repr(str(o))


def properties_text(data: dict) -> str:
    """The xacro include that defines the property ``kin`` (= ``data``)."""
    from xml.sax.saxutils import quoteattr

    return (
        '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        f'  <xacro:property name="kin" value={quoteattr("${" + _expr(data) + "}")}/>\n</robot>\n'
    )


def builtin_urdf(visual: str | None = None, hulls: list[str] | tuple[str, ...] = (), inertial=None) -> str:
    """URDF text of the embedded hand (Menagerie names), tips as in :func:`kinematics_data`."""
    import xacro

    with tempfile.TemporaryDirectory(prefix="tipcast_xacro_") as tmp:
        props = Path(tmp) / "allegro_kinematics.xacro"
        props.write_text(properties_text(kinematics_data(visual, hulls, inertial)))
        try:
            doc = xacro.process_file(str(XACRO), mappings={"kinematics": str(props)})
        except Exception as exc:  # xacro raises its own XacroException and others
            raise HandModelError(f"xacro failed on {XACRO.name}: {exc}") from None
    text = doc.toprettyxml(indent="  ")
    # drop xacro's banner (it names the source path) for byte-identical output everywhere
    text = re.sub(r"<!-- =+ -->\n<!-- \|.*?-->\n<!-- \|.*?-->\n<!-- =+ -->\n", "", text, flags=re.S)
    return text

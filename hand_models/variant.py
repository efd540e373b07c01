"""Hand-model variants: a fingertip spliced into a base, in memory (:func:`variant_spec`) or as a
self-contained folder (:func:`write_variant`: MJCF, URDF, meshes in metres, manifest.json)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import mujoco

import fingertips as ft
from fingertips.common import atomic_dir, check_out_dir, check_replaceable, json_bytes, sha256_json
from fingertips.design import check_targets

from .bases import BUILTIN, BaseInfo, base_spec, resolve_base
from .builtin import TipContact
from .decompose import CoacdParams
from .errors import HandModelError
from .physics import SimOptions
from .splice import splice, tip_mesh_files
from .tips import TipGeometry, tip_geometry

MJCF_NAME = "hand.xml"
URDF_NAME = "hand.urdf"
MANIFEST_NAME = "manifest.json"
MESH_DIR = "meshes"
#: Kind of folder (ownership marker, see :mod:`fingertips.common`).
KIND = "hand variant"


def variant_spec(
    fingertip_spec: ft.FingertipSpec,
    base: str | os.PathLike = BUILTIN,
    coacd: CoacdParams | None = None,
    contact: TipContact | None = None,
    cache: str | os.PathLike | None = None,
) -> mujoco.MjSpec:
    """A fresh MjSpec of ``base`` with ``fingertip_spec`` spliced into its four tip bodies.

    Tip geoms/sites sit in the Allegro tip frame (m); the fingertip meshes are held in
    ``spec.assets`` (no files needed to compile). Heavy work (fingertip build, CoACD) is cached
    underneath; ``coacd`` sets the decomposition (default :class:`CoacdParams`), ``contact`` the tip
    contact parameters (default :class:`TipContact`), ``cache`` the CoACD cache folder.
    """
    spec, _info, _tip = _variant(fingertip_spec, base, coacd, contact, cache)
    return spec


def _variant(fingertip_spec, base, coacd, contact, cache) -> tuple[mujoco.MjSpec, BaseInfo, TipGeometry]:
    if not isinstance(fingertip_spec, ft.FingertipSpec):
        raise HandModelError(
            f"fingertip_spec = {fingertip_spec!r} is not a FingertipSpec; valid: fingertips.preset(...)"
        )
    contact = contact or TipContact()
    info = resolve_base(base)
    tip = tip_geometry(fingertip_spec, coacd, cache)
    spec = base_spec(info, contact)
    splice(spec, tip, contact, where=str(base))
    SimOptions().apply(spec)  # every variant pins the contact options, whatever its base had
    return spec, info, tip


def write_variant(
    fingertip_spec: ft.FingertipSpec,
    out_dir: str | os.PathLike,
    base: str | os.PathLike = BUILTIN,
    coacd: CoacdParams | None = None,
    contact: TipContact | None = None,
    cache: str | os.PathLike | None = None,
    render: bool = False,
    what: str = "--out",
) -> Path:
    """Write the variant folder ``out_dir`` (replaced atomically, and only if it is an unchanged variant
    folder tipcast wrote; nothing half-written on error):
    ``hand.xml`` (MJCF), ``hand.urdf`` (builtin: xacro; URDF base: the user's URDF with new tips;
    MJCF base: exported from the compiled variant), ``meshes/`` (binary STL in m,
    relative paths), ``manifest.json`` (spec, input hashes, tool versions, decomposition fidelity,
    tip inertial, contact), and ``hand.png`` when ``render``. Returns ``out_dir``."""
    contact = contact or TipContact()
    out_dir = Path(out_dir)
    check_out_dir(out_dir.parent, what)
    check_replaceable(out_dir, KIND, what)
    if cache is not None:
        check_out_dir(cache, "--cache-dir")
    return _write(
        _variant(fingertip_spec, base, coacd, contact, cache),
        fingertip_spec,
        out_dir,
        coacd or CoacdParams(),
        contact,
        render,
        what,
    )


def _write(
    built,
    fingertip_spec,
    out_dir,
    coacd: CoacdParams,
    contact: TipContact,
    render: bool,
    what: str = "--out",
    on_render=None,
) -> Path:
    spec, info, tip = built
    out_dir = Path(out_dir)
    with atomic_dir(out_dir, kind=KIND, what=what) as tmp:
        meshes = tmp / MESH_DIR
        meshes.mkdir()
        tip_files = tip_mesh_files(tip)
        for name, data in tip_files.items():
            (meshes / name).write_bytes(data)
        _relocate_base_meshes(spec, info, meshes)
        spec.meshdir = MESH_DIR
        spec.modelfiledir = str(tmp)
        spec.assets = {}
        (tmp / MJCF_NAME).write_text(spec.to_xml())
        names = list(tip_files)
        urdf_note = None
        if info.kind == BUILTIN:
            from .urdf import builtin_urdf

            (tmp / URDF_NAME).write_text(
                builtin_urdf(f"{MESH_DIR}/{names[0]}", [f"{MESH_DIR}/{n}" for n in names[1:]], tip.inertial)
            )
        elif info.kind == "urdf":
            from .urdf_splice import splice_urdf, unique_mesh_names

            rel = unique_mesh_names(info.urdf_meshes)
            text = splice_urdf(
                Path(info.path).read_bytes(),
                {k: f"{MESH_DIR}/{v}" for k, v in rel.items()},
                f"{MESH_DIR}/{names[0]}",
                [f"{MESH_DIR}/{n}" for n in names[1:]],
                tip.inertial,
                source=info.path,
            )
            (tmp / URDF_NAME).write_text(text)
        else:  # MJCF base: export the compiled variant
            from .urdf_export import mjcf_to_urdf

            text, files = mjcf_to_urdf(mujoco.MjModel.from_xml_path(str(tmp / MJCF_NAME)), f"{MESH_DIR}/urdf")
            for rel, data in files.items():
                (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
                (tmp / rel).write_bytes(data)
            (tmp / URDF_NAME).write_text(text)
            urdf_note = "exported from the compiled MJCF (meshes in their compiled frames under meshes/urdf/)"
        _check_written(tmp)
        if render:
            from .render import render_png

            info_png = render_png(tmp / MJCF_NAME, tmp / "hand.png", tip=fingertip_spec)
            if on_render:
                on_render({**info_png, "path": str(out_dir / "hand.png")})
        manifest = _manifest(tmp, fingertip_spec, info, tip, coacd, contact, urdf_note)
        (tmp / MANIFEST_NAME).write_bytes(json_bytes(manifest))
    return out_dir


def write_variants(
    specs,
    out: str | os.PathLike,
    base: str | os.PathLike = BUILTIN,
    coacd: CoacdParams | None = None,
    contact: TipContact | None = None,
    cache: str | os.PathLike | None = None,
    render: bool = False,
    on_done=None,
    what: str = "--out",
    on_render=None,
) -> list[Path]:
    """Write one variant folder ``out/<spec.name>/`` per fingertip spec (SI units, meshes in m). The output
    paths and the cache folder are checked, then every variant is built and checked in memory, so a bad
    path, base or fingertip stops before anything is written. ``on_render(info)`` after each ``hand.png``
    (``render``: see :func:`hand_models.render.render_png`; info holds its size and rendering time)."""
    specs = list(specs)
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise HandModelError(f"fingertip names = {names} repeat; valid: distinct names (one folder each)")
    out = check_targets(names, out, KIND, what)
    if cache is not None:
        check_out_dir(cache, "--cache-dir")
    contact = contact or TipContact()
    built = []
    for s in specs:
        built.append(_variant(s, base, coacd, contact, cache))  # splice compiles the base; _write the variant
    paths = []
    for s, b in zip(specs, built):
        paths.append(_write(b, s, out / s.name, coacd or CoacdParams(), contact, render, what, on_render))
        if on_done:
            on_done(s.name)
    return paths


def _relocate_base_meshes(spec: mujoco.MjSpec, info: BaseInfo, meshes: Path) -> None:
    """Copy the base's mesh files into ``meshes/base/`` and point the spec's meshes at the copies."""
    assets = spec.assets
    root = Path(spec.modelfiledir or ".")
    meshdir = Path(spec.meshdir or "")
    used: dict[str, str] = {}
    for m in spec.meshes:
        if not m.file or m.file in assets:
            continue
        src = Path(m.file)
        if not src.is_absolute():
            src = (meshdir if meshdir.is_absolute() else root / meshdir) / src
        if not src.is_file():
            raise HandModelError(f"base = {info.path!r}: mesh file {m.file!r} not found at {src}")
        name = src.name
        k = 1
        while name in used and used[name] != str(src):
            name = f"{src.stem}_{k}{src.suffix}"
            k += 1
        used[name] = str(src)
        dst = meshes / "base" / name
        dst.parent.mkdir(exist_ok=True)
        if not dst.exists():
            shutil.copyfile(src, dst)
        m.file = f"base/{name}"


def _check_written(folder: Path) -> None:
    """The written MJCF must compile from the folder alone (the URDFs are checked in the tests)."""
    try:
        mujoco.MjModel.from_xml_path(str(folder / MJCF_NAME))
    except Exception as exc:
        raise HandModelError(f"the written variant does not load in MuJoCo: {exc}") from None


def tool_versions() -> dict[str, str]:
    """Versions of the tools that shape a variant's content."""
    from fingertips.common import tool_versions as versions

    return versions("tipcast", "mujoco", "coacd", "manifold3d", "trimesh", "numpy", "xacro", "yourdfpy", "lxml")


def _manifest(
    folder: Path,
    fspec: ft.FingertipSpec,
    info: BaseInfo,
    tip: TipGeometry,
    coacd: CoacdParams,
    contact: TipContact,
    urdf_note,
) -> dict:
    from fingertips.common import sha256_file

    files = {p.relative_to(folder).as_posix(): sha256_file(p) for p in sorted(folder.rglob("*")) if p.is_file()}
    report = dict(tip.decomposition.report)
    return {
        "variant": fspec.name,
        "fingertip": fspec.to_dict(),
        "base": info.to_dict(),
        "inputs": {
            "fingertip_spec_sha256": sha256_json(fspec.to_dict()),
            "base_sha256": info.sha256,
            "coacd_params_sha256": sha256_json(coacd.to_dict()),
        },
        "mjcf": MJCF_NAME,
        "urdf": URDF_NAME if (folder / URDF_NAME).exists() else None,
        "urdf_note": urdf_note,
        "files": files,
        "decomposition": report,
        "tip_inertial": tip.inertial.to_dict(),
        "sim_options": SimOptions().to_dict(),
        "contact": {
            "friction": list(contact.friction),
            "condim": contact.condim,
            "solref": list(contact.solref),
            "solimp": list(contact.solimp),
        },
        "names": {
            "tip_bodies": [f"{f}_tip" for f in ("ff", "mf", "rf", "th")],
            "tip_sites": [f"{f}_tip_site" for f in ("ff", "mf", "rf", "th")],
            "tip_collision_prefix": "{finger}_tip_collision_",
        },
        "tools": tool_versions(),
        "units": "SI (m, kg, s, rad); meshes in m",
    }

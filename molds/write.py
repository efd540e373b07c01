"""Write mold sets to disk: four STL (mm), exploded-view PNG, fabrication.md and mold.json.

Every mold of a request is built and checked before anything is written, and each design's
folder is written atomically, so a refused design leaves no file behind.
"""

from __future__ import annotations

import platform
from collections.abc import Callable, Iterable
from pathlib import Path

import fingertips as ft
from fingertips.common import atomic_dir, json_bytes, sha256_file, tool_versions, write_mesh
from fingertips.design import check_targets
from fingertips.solid import to_trimesh

from .assembly import PART_NAMES, MoldSet
from .bom import bill_of_materials, fabrication_md
from .errors import MoldError
from .layout import shared_fields
from .make import make_mold
from .params import MoldParams
from .render import exploded_view

SCHEMA = "tipcast.mold/1"
#: Kind of folder (ownership marker, see :mod:`fingertips.common`).
KIND = "mold set"


def mold_record(ms: MoldSet, bom: dict, files: dict[str, str]) -> dict:
    """Everything about a written mold set (SI units, tip frame): spec, params, layout, parting
    plane, channels, part volumes and masses, check results, bill of materials, file sha256."""
    L = ms.layout
    return {
        "schema": SCHEMA,
        "spec": ms.spec.to_dict(),
        "params": ms.params.to_dict(),
        "shared_fields": shared_fields(ms.spec),
        "frames": {
            "geometry": "Allegro tip frame (m); casting orientation: mount face down, +z up",
            "mesh_files": "mm, assembly position",
        },
        "layout": {
            "block_lo": L.block_lo,
            "block_hi": L.block_hi,
            "base_thickness": L.base_thickness,
            "bolt_y": L.bolt_y,
            "bolt_z": L.bolt_z,
            "core_pins": L.core_pins,
        },
        "parting_plane": {"normal": [1.0, 0.0, 0.0], "x": ms.parting_x, "undercut_free_range": ms.parting_range},
        "channels": [
            {"kind": c.kind, "x": c.x, "y": c.y, "z_start": c.z_start, "radius": c.radius} for c in ms.channels
        ],
        "volumes": {name: float(part.volume()) for name, part in ms.parts.items()},
        "checks": ms.checks,
        "bill_of_materials": bom,
        "files": files,
        "tools": {**tool_versions("tipcast", "manifold3d", "trimesh", "numpy"), "python": platform.python_version()},
    }


def write_mold(ms: MoldSet, out_dir: str | Path, picture: bool = True, what: str = "--out") -> dict:
    """Write ``ms`` into ``out_dir`` atomically (STL in mm, mold.json in SI); returns the mold record. An
    existing ``out_dir`` is replaced only if it is an unchanged mold set tipcast wrote."""
    bom = bill_of_materials(ms)
    with atomic_dir(out_dir, kind=KIND, what=what) as tmp:
        files = {}
        for name in PART_NAMES:
            files[f"{name}.stl"] = write_mesh(tmp / f"{name}.stl", to_trimesh(ms.parts[name]))
        (tmp / "fabrication.md").write_text(fabrication_md(ms, bom))
        files["fabrication.md"] = sha256_file(tmp / "fabrication.md")
        if picture:
            exploded_view(ms, tmp / "exploded.png")  # PNG bytes may vary across matplotlib versions: no sha
        rec = mold_record(ms, bom, files)
        (tmp / "mold.json").write_bytes(json_bytes(rec))
    return rec


def mold_specs(specs: Iterable[ft.FingertipSpec]) -> tuple[list[ft.FingertipSpec], list[str]]:
    """The castable specs and a note per skipped stock tip; MoldError if none is castable."""
    specs = list(specs)
    cast = [s for s in specs if s.kind == "cast"]
    notes = [f"{s.name}: the Allegro's own stock tip is not cast; no mold" for s in specs if s.kind != "cast"]
    if not cast:
        names = ", ".join(s.name for s in specs) or "none"
        raise MoldError(
            f"preset = {names} has no mold (the stock tip is not cast); valid: "
            f"{', '.join(ft.CAST_PRESETS)} or --kx/--ky"
        )
    return cast, notes


def write_molds(
    specs: Iterable[ft.FingertipSpec],
    out: str | Path,
    params: MoldParams | None = None,
    on_done: Callable[[str], None] | None = None,
    picture: bool = True,
    what: str = "--out",
) -> tuple[list[dict], list[str]]:
    """Check the output paths, build and check the molds of ``specs`` (stock skipped with a note), then
    write each into ``out/<name>/``. Returns (records, notes). Nothing is written if any design is refused."""
    cast, notes = mold_specs(specs)
    names = [s.name for s in cast]
    if len(set(names)) != len(names):
        raise MoldError(f"names = {names} repeat; valid: one mold per design name")
    out = check_targets(names, out, KIND, what)
    sets = [make_mold(s, params) for s in cast]
    records = []
    for ms in sets:
        records.append(write_mold(ms, out / ms.spec.name, picture=picture, what=what))
        if on_done:
            on_done(ms.spec.name)
    return records, notes

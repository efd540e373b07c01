"""Write fingertip designs to disk: meshes (STL + OBJ, mm) and a design JSON per design."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

from . import analysis
from .common import (
    FILE_SCALE_MM,
    atomic_dir,
    check_name,
    check_out_dir,
    check_replaceable,
    tool_versions,
    write_json,
    write_mesh,
)
from .measure import fit_curvature
from .patch import designed_patch
from .solid import FingertipSolid, build, insert_positions
from .spec import FingertipSpec

SCHEMA = "tipcast.fingertip/1"
#: Kind of folder (ownership marker, see :mod:`fingertips.common`).
KIND = "fingertip design"


def design_record(solid: FingertipSolid) -> dict:
    """Everything about one built design (SI units, tip frame): spec, volumes (m^3), masses (kg),
    bounding box (m), measured curvature (1/m) and the contact-geometry analysis."""
    spec = solid.spec
    meshes = solid.meshes()
    outer = meshes["outer"]
    vol = {name: float(m.volume) for name, m in meshes.items()}
    if spec.kind == "stock":
        masses = {"skin": vol["outer"] * spec.skin_density, "total": vol["outer"] * spec.skin_density}
    else:
        masses = {"skin": vol["skin"] * spec.skin_density, "core": vol["core"] * spec.core_density}
        masses["total"] = masses["skin"] + masses["core"]
    objects = [
        analysis.ObjectSurface.named("cylinder", 0.028),
        analysis.ObjectSurface.named("sphere", 0.025),
        analysis.ObjectSurface.named("cuboid"),
    ]
    rec = {
        "schema": SCHEMA,
        "spec": spec.to_dict(),
        "frames": {
            "geometry": "Allegro tip frame: z along the finger, x palmar, y lateral; origin = stock tip centre",
            "tip_R_contact": spec.mapping.tip_R_contact(),
            "contact_point": spec.contact_point(),
            "mount_face_z": spec.mount_z,
        },
        "units": {"json": "SI (m, m^3, kg, 1/m)", "mesh_files": "mm", "mesh_scale_from_m": FILE_SCALE_MM},
        "volumes": vol,
        "masses": masses,
        "bounding_box": outer.bounds,
        "measured_curvature": fit_curvature(spec, outer).to_dict(),
        "patch": designed_patch(spec).to_dict(),
        "min_skin_thickness": solid.min_skin,
        "watertight": {name: bool(m.is_watertight and m.is_winding_consistent) for name, m in meshes.items()},
        "inserts": insert_positions(spec) if spec.kind == "cast" else [],
        "analysis": {o.name: analysis.analyze(spec, o).to_dict() for o in objects},
        "tools": tool_versions("tipcast", "manifold3d", "trimesh", "numpy"),
    }
    return rec


def write_design(solid: FingertipSolid, out_dir: str | Path, what: str = "--out") -> dict:
    """Write ``out_dir`` atomically: outer/skin/core .stl and .obj (mm, tip frame) + design.json (SI).
    An existing ``out_dir`` is replaced only if it is an unchanged design folder tipcast wrote (else
    :class:`fingertips.common.PathError`, naming ``what``)."""
    rec = design_record(solid)
    files = {}
    with atomic_dir(out_dir, kind=KIND, what=what) as tmp:
        for name, mesh in solid.meshes().items():
            for ext in ("stl", "obj"):
                files[f"{name}.{ext}"] = write_mesh(tmp / f"{name}.{ext}", mesh)
        rec["files"] = files
        write_json(tmp / "design.json", rec)
    return rec


def check_targets(names: Iterable[str], out: str | Path, kind: str, what: str = "--out") -> Path:
    """Check, before any work, that ``out`` can be an output folder and every ``out/<name>/`` a ``kind``
    folder tipcast may (re)write: names are safe and unique, targets new or tipcast's own. Returns ``out``."""
    from .errors import FingertipError

    names = list(names)
    for n in names:
        check_name(n, "name")
    if len(set(names)) != len(names):
        raise FingertipError(f"names = {names} must be unique within one output folder")
    out = check_out_dir(out, what)
    for n in names:
        check_replaceable(out / n, kind, what)
    return out


def write_designs(
    specs: Iterable[FingertipSpec], out: str | Path, on_done: Callable[[str], None] | None = None, what: str = "--out"
) -> list[dict]:
    """Check the output paths, build every spec (so a bad one fails before anything is written), then
    write ``out/<name>/`` for each (meshes in mm, design.json in SI). Returns the design records."""
    specs = list(specs)
    out = check_targets([s.name for s in specs], out, KIND, what)
    solids = [build(s) for s in specs]
    records = []
    for sol in solids:
        records.append(write_design(sol, out / sol.spec.name, what))
        if on_done:
            on_done(sol.spec.name)
    return records

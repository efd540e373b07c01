"""Objects to rotate: the paper's real-world set plus custom primitives and meshes (SI: m, kg).

Each object's own z axis is its long / symmetry axis; scenes align it with the task axis (cylinder axis along
the task axis). Spec strings for the CLI: a preset name (``cylinder``, ``cuboid``, ``ball``) or
``cylinder:DxH_mm:MASS_g``, ``box:XxYxZ_mm:MASS_g``, ``sphere:D_mm:MASS_g``, ``mesh:PATH:MASS_g`` (mesh file in
metres), each optionally followed by ``:FRICTION``.
"""

from __future__ import annotations

import functools
import math
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import EvalError

SHAPES = ("cylinder", "box", "sphere", "mesh")
#: Mesh files MuJoCo reads (binary STL, OBJ).
MESH_SUFFIXES = (".stl", ".obj")
#: Largest extent of a mesh object (m): 0.002 to 1, as the primitives (half sizes 0.001 to 0.5 m).
MESH_EXTENT = (0.002, 1.0)


@dataclass(frozen=True)
class ObjectSpec:
    """One rigid object. ``size``: cylinder (radius, half_height); box (half_x, half_y, half_z); sphere (radius,)
    (all m); ``mass`` (kg); ``friction`` (sliding coefficient); ``mesh``: path of a mesh file in metres."""

    name: str
    shape: str
    size: tuple[float, ...] = ()
    mass: float = 0.02
    friction: float = 1.0
    mesh: str | None = None

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise EvalError(f"object {self.name!r}: shape = {self.shape!r}; valid: {', '.join(SHAPES)}")
        need = {"cylinder": 2, "box": 3, "sphere": 1, "mesh": 0}[self.shape]
        if len(self.size) != need or any(not (0.001 <= s <= 0.5) for s in self.size):
            raise EvalError(f"object {self.name!r}: size = {self.size} (m) needs {need} values in [0.001, 0.5]")
        if not (0.001 <= self.mass <= 5.0):
            raise EvalError(f"object {self.name!r}: mass = {self.mass} kg; valid: [0.001, 5]")
        if not (0.01 <= self.friction <= 10.0):
            raise EvalError(f"object {self.name!r}: friction = {self.friction}; valid: [0.01, 10]")
        if self.shape == "mesh":
            if self.mesh is None or not os.path.isfile(self.mesh):
                raise EvalError(f"object {self.name!r}: mesh file {self.mesh!r} does not exist")
            check_mesh_file(self.mesh, self.name)

    @property
    def half_height(self) -> float:
        """Half extent along the object's z axis (m); for meshes from the mesh bounds."""
        if self.shape == "cylinder":
            return self.size[1]
        if self.shape == "box":
            return self.size[2]
        if self.shape == "sphere":
            return self.size[0]
        import trimesh

        b = trimesh.load(self.mesh, force="mesh").bounds
        return float(max(abs(b[0][2]), abs(b[1][2])))

    @property
    def lateral_radius(self) -> float:
        """Smallest distance from the z axis to the side surface (m); meshes: from the mesh bounds."""
        if self.shape in ("cylinder", "sphere"):
            return self.size[0]
        if self.shape == "box":
            return min(self.size[0], self.size[1])
        import trimesh

        b = trimesh.load(self.mesh, force="mesh").bounds
        return float(min(abs(b[0][0]), abs(b[1][0]), abs(b[0][1]), abs(b[1][1])))

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "shape": self.shape,
            "size": list(self.size),
            "mass": self.mass,
            "friction": self.friction,
            "mesh": self.mesh,
        }

    def with_(self, **kw) -> ObjectSpec:
        return replace(self, **kw)


# The paper's real-world objects (Appendix "Experimental Details").
PRESET_OBJECTS = {
    "cylinder": ObjectSpec("cylinder", "cylinder", (0.028, 0.065), 0.017),  # can, 56 mm x 130 mm, 17 g
    "cuboid": ObjectSpec("cuboid", "box", (0.030, 0.030, 0.060), 0.047),  # PLA, 60 x 60 x 120 mm, 47 g
    "ball": ObjectSpec("ball", "sphere", (0.025,), 0.018),  # foam ball, 50 mm, 18 g
}
OBJECT_NAMES = tuple(PRESET_OBJECTS)


def check_mesh_file(path, name: str = "mesh") -> None:
    """Refuse (EvalError, one line) a mesh file MuJoCo cannot use as an object, before any scene or journal
    is made: not a binary STL or OBJ, empty, garbage or text, fewer than 4 vertices, or not in metres (its
    largest extent outside :data:`MESH_EXTENT`, e.g. a can given in mm)."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise EvalError(f"object {name!r}: mesh file {str(path)!r} cannot be read ({exc.strerror})") from None
    problem = _mesh_problem(os.path.abspath(path), st.st_size, st.st_mtime_ns)
    if problem:
        raise EvalError(f"object {name!r}: mesh file {str(path)!r} {problem}")


@functools.lru_cache(maxsize=64)
def _mesh_problem(path: str, size: int, mtime_ns: int) -> str | None:
    suffix = Path(path).suffix.lower()
    if suffix not in MESH_SUFFIXES:
        return f"has suffix {suffix!r}; valid: a binary STL (.stl) or OBJ (.obj) mesh in metres"
    if size == 0:
        return "is empty; valid: a binary STL or OBJ mesh in metres"
    import mujoco
    import numpy as np

    spec = mujoco.MjSpec()
    spec.add_mesh(name="object_mesh", file=path)
    body = spec.worldbody.add_body(name="object")
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="object_mesh", mass=0.02)
    try:
        model = spec.compile()
    except Exception as exc:  # noqa: BLE001 - MuJoCo reports a bad file as ValueError; any failure is one line
        msg = re.sub(r"\s+", " ", str(exc)).replace("Error: ", "").strip()
        msg = re.sub(r"\s*Element name.*$", "", msg)[:160]
        return f"does not load in MuJoCo ({msg}); valid: a binary STL or OBJ mesh in metres"
    vert = np.asarray(model.mesh_vert, dtype=float)
    if len(vert) < 4 or not np.isfinite(vert).all():
        return "has no usable vertices; valid: a closed binary STL or OBJ mesh in metres"
    ext = vert.max(axis=0) - vert.min(axis=0)
    lo, hi = MESH_EXTENT
    if not (lo <= float(ext.max()) <= hi):
        shown = " x ".join(f"{e:.4g}" for e in sorted(ext, reverse=True))
        hint = " (is it in mm? scale it by 0.001)" if ext.max() > hi else ""
        return f"spans {shown} m{hint}; valid: a mesh in metres whose largest extent is {lo:g} to {hi:g} m"
    return None


def _dims(text: str, n: int, what: str) -> tuple[float, ...]:
    """``n`` dimensions (mm) from ``"AxB"``; checked in mm (2 to 1000 mm each), returned in m."""
    try:
        vals = tuple(float(v) for v in text.lower().split("x"))
    except ValueError:
        raise EvalError(f"object {what!r}: dimensions {text!r} are not numbers in mm") from None
    if len(vals) != n:
        raise EvalError(f"object {what!r}: dimensions {text!r} need {n} values in mm")
    if not all(math.isfinite(v) and 2.0 <= v <= 1000.0 for v in vals):
        raise EvalError(f"object {what!r}: size = {text} mm is out of range; valid: {n} value(s), each 2 to 1000 mm")
    return tuple(v * 1e-3 for v in vals)


def _mesh_name(path: str) -> str:
    """A safe object name (journal key, file names) from a mesh file's stem."""
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", Path(path).stem)[:64]
    return name if name and name[0] not in ".-" else f"_{name}"[:64]


def parse_object(text: str) -> ObjectSpec:
    """ObjectSpec from a preset name or a ``shape:dims_mm:mass_g[:friction]`` string (see module doc); sizes
    are checked in mm, masses in g, before conversion to SI."""
    text = text.strip()
    if text in PRESET_OBJECTS:
        return PRESET_OBJECTS[text]
    parts = text.split(":")
    if len(parts) not in (3, 4) or parts[0] not in SHAPES:
        raise EvalError(
            f"object = {text!r}; valid: {', '.join(OBJECT_NAMES)} or shape:dims_mm:mass_g[:friction] "
            f"with shape in {', '.join(SHAPES)}"
        )
    shape, dims, mass = parts[0], parts[1], parts[2]
    try:
        mass_g = float(mass)
        fric = float(parts[3]) if len(parts) == 4 else 1.0
    except ValueError:
        raise EvalError(f"object {text!r}: mass (g) and friction must be numbers") from None
    if not (math.isfinite(mass_g) and 1.0 <= mass_g <= 5000.0):
        raise EvalError(f"object {text!r}: mass = {mass} g is out of range; valid: 1 to 5000 g")
    if not (math.isfinite(fric) and 0.01 <= fric <= 10.0):
        raise EvalError(f"object {text!r}: friction = {parts[3]} is out of range; valid: 0.01 to 10")
    mass_kg = mass_g * 1e-3
    if shape == "cylinder":
        d, h = _dims(dims, 2, text)
        size = (d / 2, h / 2)
    elif shape == "box":
        size = tuple(v / 2 for v in _dims(dims, 3, text))
    elif shape == "sphere":
        size = (_dims(dims, 1, text)[0] / 2,)
    else:
        from fingertips.common import PathError, check_in_file

        try:
            check_in_file(dims, f"object {text!r}: mesh file", MESH_SUFFIXES)
        except PathError as exc:
            raise EvalError(str(exc)) from None
        return ObjectSpec(_mesh_name(dims), "mesh", (), mass_kg, fric, dims)
    return ObjectSpec(text.replace(":", "_"), shape, size, mass_kg, fric)

"""Objects to rotate: the paper's real-world set plus custom primitives and meshes (SI: m, kg).

Each object's own z axis is its long / symmetry axis; scenes align it with the task axis (cylinder axis along
the task axis). Spec strings for the CLI: a preset name (``cylinder``, ``cuboid``, ``ball``) or
``cylinder:DxH_mm:MASS_g``, ``box:XxYxZ_mm:MASS_g``, ``sphere:D_mm:MASS_g``, ``mesh:PATH:MASS_g`` (mesh file in
metres), each optionally followed by ``:FRICTION``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from . import EvalError

SHAPES = ("cylinder", "box", "sphere", "mesh")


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
        if self.shape == "mesh" and (self.mesh is None or not Path(self.mesh).is_file()):
            raise EvalError(f"object {self.name!r}: mesh file {self.mesh!r} does not exist")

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
        return {"name": self.name, "shape": self.shape, "size": list(self.size), "mass": self.mass,
                "friction": self.friction, "mesh": self.mesh}

    def with_(self, **kw) -> "ObjectSpec":
        return replace(self, **kw)


# The paper's real-world objects (Appendix "Experimental Details").
PRESET_OBJECTS = {
    "cylinder": ObjectSpec("cylinder", "cylinder", (0.028, 0.065), 0.017),   # can, 56 mm x 130 mm, 17 g
    "cuboid": ObjectSpec("cuboid", "box", (0.030, 0.030, 0.060), 0.047),     # PLA, 60 x 60 x 120 mm, 47 g
    "ball": ObjectSpec("ball", "sphere", (0.025,), 0.018),                   # foam ball, 50 mm, 18 g
}
OBJECT_NAMES = tuple(PRESET_OBJECTS)


def _dims(text: str, n: int, what: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) * 1e-3 for v in text.lower().split("x"))
    except ValueError:
        raise EvalError(f"object {what!r}: dimensions {text!r} are not numbers in mm") from None
    if len(vals) != n:
        raise EvalError(f"object {what!r}: dimensions {text!r} need {n} values in mm")
    return vals


def parse_object(text: str) -> ObjectSpec:
    """ObjectSpec from a preset name or a ``shape:dims_mm:mass_g[:friction]`` string (see module doc)."""
    text = text.strip()
    if text in PRESET_OBJECTS:
        return PRESET_OBJECTS[text]
    parts = text.split(":")
    if len(parts) not in (3, 4) or parts[0] not in SHAPES:
        raise EvalError(f"object = {text!r}; valid: {', '.join(OBJECT_NAMES)} or shape:dims_mm:mass_g[:friction] "
                        f"with shape in {', '.join(SHAPES)}")
    shape, dims, mass = parts[0], parts[1], parts[2]
    try:
        mass_kg = float(mass) * 1e-3
        fric = float(parts[3]) if len(parts) == 4 else 1.0
    except ValueError:
        raise EvalError(f"object {text!r}: mass (g) and friction must be numbers") from None
    if shape == "cylinder":
        d, h = _dims(dims, 2, text)
        size = (d / 2, h / 2)
    elif shape == "box":
        size = tuple(v / 2 for v in _dims(dims, 3, text))
    elif shape == "sphere":
        size = (_dims(dims, 1, text)[0] / 2,)
    else:
        return ObjectSpec(Path(dims).stem, "mesh", (), mass_kg, fric, dims)
    return ObjectSpec(text.replace(":", "_"), shape, size, mass_kg, fric)

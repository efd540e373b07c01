"""The frozen fingertip specification (all lengths in m, curvatures in 1/m, densities in kg/m^3).

Geometry is given in the Allegro tip frame (see :mod:`fingertips.frames`). A ``cast`` fingertip
is a silicone skin over a rigid printed core; its outer shape lies inside the *envelope* box

    x in [dorsal_x, dorsal_x + depth],  y in [-width/2, width/2],  z in [MOUNT_Z, MOUNT_Z + length]

and its palmar face is the biconic surface of principal curvatures (kx, ky) along the contact
frame axes (X_c, Y_c), placed so that its highest point touches the envelope's palmar face.
Positive curvature is convex (bulging toward the object), negative is concave.
A ``stock`` fingertip is the Allegro's own 12 mm hemispherical tip (simulation only).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field

import numpy as np

from .errors import FingertipError
from .frames import MOUNT_Z, tip_R_contact

KINDS = ("cast", "stock")


def _mm(v: float) -> str:
    return f"{v * 1e3:g} mm"


@dataclass(frozen=True)
class InsertSpec:
    """Heat-set threaded inserts in the core's mounting face (m).

    Holes open on the mount face (tip-frame z = MOUNT_Z), spaced along the tip y axis,
    centred in x on the core. Default: two M2 brass heat-set inserts (3.2 mm hole, 5 mm deep).
    """

    count: int = 2
    spacing: float = 0.010
    hole_diameter: float = 0.0032
    hole_depth: float = 0.005


@dataclass(frozen=True)
class CoreSpec:
    """The rigid inner core (PLA insert) as a box in the tip frame (m); its base is the mount face."""

    x_min: float = -0.0068
    x_max: float = 0.0040
    width: float = 0.0209
    length: float = 0.016
    fillet: float = 0.001
    inserts: InsertSpec = field(default_factory=InsertSpec)


#: Off-axis direction Y_c that makes a right-handed contact frame with each supported rolling axis X_c
#: (Z_c = +x, the palmar normal).
OFFAXIS_FOR = {"+z": "-y", "-z": "+y", "+y": "+z", "-y": "-z"}


@dataclass(frozen=True)
class ContactMapping:
    """Which tip-frame axes are the contact frame's X_c (rolling), Y_c (off-axis), Z_c (normal). The default
    (X_c = +z_tip, rolling along the finger) is the evaluation task's: see :mod:`fingertips.frames`."""

    rolling_axis: str = "+z"
    offaxis_axis: str = "-y"
    normal_axis: str = "+x"

    def tip_R_contact(self) -> np.ndarray:
        """3x3 rotation, columns X_c, Y_c, Z_c expressed in the tip frame."""
        return tip_R_contact(self.rolling_axis, self.offaxis_axis, self.normal_axis)

    @classmethod
    def for_rolling_axis(cls, axis: str) -> ContactMapping:
        """The mapping whose X_c is the tip axis ``axis`` (+z, -z, +y, -y; Y_c follows, right-handed)."""
        key = axis if axis[:1] in "+-" else "+" + axis
        if key not in OFFAXIS_FOR:
            raise FingertipError(f"rolling_axis = {axis!r} is not supported; valid: {', '.join(OFFAXIS_FOR)}")
        return cls(rolling_axis=key, offaxis_axis=OFFAXIS_FOR[key])


@dataclass(frozen=True)
class FingertipSpec:
    """A fingertip design. Curvatures ``kx`` (along X_c) and ``ky`` (along Y_c) in 1/m.

    Envelope, fillets and skin limits in m (tip frame); densities in kg/m^3
    (Dragon Skin 30: 1080; PLA: 1240). ``resolution`` is the target mesh edge length (m).
    """

    name: str = "custom"
    kind: str = "cast"
    kx: float = 0.0
    ky: float = 0.0
    width: float = 0.0269
    depth: float = 0.0218
    length: float = 0.023
    dorsal_x: float = -0.0098
    contact_z: float = 0.0
    edge_fillet: float = 0.003
    tip_fillet: float = 0.0025
    skin_min: float = 0.002
    core: CoreSpec = field(default_factory=CoreSpec)
    mapping: ContactMapping = field(default_factory=ContactMapping)
    skin_density: float = 1080.0
    core_density: float = 1240.0
    stock_radius: float = 0.012
    stock_length: float = 0.011
    resolution: float = 0.001

    def __post_init__(self) -> None:
        validate(self)

    # ---- derived geometry (tip frame, m) ----
    @property
    def mount_z(self) -> float:
        """Tip-frame z of the mounting face (the distal link's end face)."""
        return MOUNT_Z

    @property
    def palmar_x(self) -> float:
        """Tip-frame x of the envelope's palmar face (the highest point of the contact surface)."""
        return self.dorsal_x + self.depth

    @property
    def distal_z(self) -> float:
        """Tip-frame z of the envelope's distal end."""
        return MOUNT_Z + self.length

    def contact_point(self) -> np.ndarray:
        """Nominal contact point (tip frame, m). Stock: the palmar point of the hemisphere's equator."""
        if self.kind == "stock":
            return np.array([self.stock_radius, 0.0, 0.0])
        return np.array([self.palmar_x, 0.0, self.contact_z])

    def envelope_bounds(self) -> np.ndarray:
        """[[xmin, ymin, zmin], [xmax, ymax, zmax]] of the shared envelope (tip frame, m)."""
        if self.kind == "stock":
            r = self.stock_radius
            return np.array([[-r, -r, -self.stock_length], [r, r, r]])
        return np.array([[self.dorsal_x, -self.width / 2, MOUNT_Z], [self.palmar_x, self.width / 2, self.distal_z]])

    def curvature_matrix(self) -> np.ndarray:
        """K_f = diag(kx, ky) in the contact frame (1/m)."""
        return np.diag([self.kx, self.ky])

    def with_(self, **changes) -> FingertipSpec:
        """A copy with fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-ready dict (SI units)."""
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(d: dict) -> FingertipSpec:
        """Inverse of :meth:`to_dict`. Read from a file, so every field's JSON type is checked first (a number
        for a float field, an integer for an int, a string for a str; unknown fields refused): FingertipError
        naming the field (``spec.kx``, ``spec.core.inserts.count``)."""
        d = _typed(FingertipSpec, d, "spec")
        core = _typed(CoreSpec, d.pop("core", {}), "spec.core")
        inserts = InsertSpec(**_typed(InsertSpec, core.pop("inserts", {}), "spec.core.inserts"))
        mapping = ContactMapping(**_typed(ContactMapping, d.pop("mapping", {}), "spec.mapping"))
        return FingertipSpec(core=CoreSpec(inserts=inserts, **core), mapping=mapping, **d)


#: JSON types of the spec fields' annotations (the nested specs are checked on their own).
_JSON_TYPES = {
    "float": ("a number", lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)),
    "int": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "str": ("a string", lambda v: isinstance(v, str)),
    "CoreSpec": ("an object", lambda v: isinstance(v, dict)),
    "InsertSpec": ("an object", lambda v: isinstance(v, dict)),
    "ContactMapping": ("an object", lambda v: isinstance(v, dict)),
}


def _typed(cls, d, where: str) -> dict:
    """A copy of ``d`` (a spec's dict read from a file) whose keys are fields of ``cls`` with values of their JSON
    type; FingertipError naming the first field that is not."""
    if not isinstance(d, dict):
        raise FingertipError(f"{where} = {str(d)[:40]!r} is not an object; valid: the fields of {cls.__name__}")
    fields = {f.name: str(f.type) for f in dataclasses.fields(cls)}
    for k, v in d.items():
        if k not in fields:
            raise FingertipError(f"{where}.{str(k)[:40]} is not a field; valid: {', '.join(fields)}")
        what, ok = _JSON_TYPES[fields[k]]
        if not ok(v):
            raise FingertipError(f"{where}.{k} = {json.dumps(v)[:40]} is not {what}; valid: {what} ({fields[k]})")
    return dict(d)


def _finite(name: str, value, unit: str = "m") -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FingertipError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise FingertipError(f"{name} = {value} is not finite; give a real number in {unit}")
    return v


def _length(name: str, value: float, lo: float, hi: float) -> None:
    v = _finite(name, value)
    if not lo <= v <= hi:
        raise FingertipError(f"{name} = {_mm(v)} is out of range; valid: {lo * 1e3:g} to {hi * 1e3:g} mm")


def max_curvature(spec: FingertipSpec) -> tuple[float, float]:
    """Largest |kx|, |ky| (1/m) the envelope admits: the biconic must stay single-valued over
    the palmar face, |k| * (largest distance from the contact point along that axis) < 1."""
    u_ext, v_ext = face_extents(spec)
    return 1.0 / u_ext, 1.0 / v_ext


def face_extents(spec: FingertipSpec) -> tuple[float, float]:
    """Largest distance (m) from the contact point to the envelope edge along X_c and Y_c."""
    R = spec.mapping.tip_R_contact()
    lo, hi = spec.envelope_bounds()
    c = spec.contact_point()
    ext = np.maximum(np.abs(hi - c), np.abs(c - lo))
    return float(np.abs(R[:, 0]) @ ext), float(np.abs(R[:, 1]) @ ext)


def validate(spec: FingertipSpec) -> None:
    """Raise :class:`FingertipError` (one line: parameter, value, valid range) if ``spec`` is invalid."""
    if spec.kind not in KINDS:
        raise FingertipError(f"kind = {spec.kind!r} is not known; valid: {', '.join(KINDS)}")
    if not isinstance(spec.name, str) or not spec.name or any(ch in spec.name for ch in "/\\ "):
        raise FingertipError(f"name = {spec.name!r} must be a non-empty word without spaces or slashes")
    kx = _finite("kx", spec.kx, "1/m")
    ky = _finite("ky", spec.ky, "1/m")
    _finite("skin_density", spec.skin_density, "kg/m^3")
    _finite("core_density", spec.core_density, "kg/m^3")
    for name in ("skin_density", "core_density"):
        v = getattr(spec, name)
        if not 100.0 <= v <= 20000.0:
            raise FingertipError(f"{name} = {v:g} kg/m^3 is out of range; valid: 100 to 20000 kg/m^3")
    _length("resolution", spec.resolution, 0.0003, 0.003)
    spec.mapping.tip_R_contact()
    if spec.kind == "stock":
        _length("stock_radius", spec.stock_radius, 0.004, 0.03)
        _length("stock_length", spec.stock_length, 0.0, 0.05)
        return
    _length("width", spec.width, 0.008, 0.08)
    _length("depth", spec.depth, 0.008, 0.08)
    _length("length", spec.length, 0.008, 0.1)
    _length("dorsal_x", spec.dorsal_x, -0.05, 0.0)
    _length("skin_min", spec.skin_min, 0.0008, 0.01)
    _length("edge_fillet", spec.edge_fillet, 0.0, min(spec.width, spec.depth) / 2 - 1e-4)
    _length("tip_fillet", spec.tip_fillet, 0.0, min(spec.width, spec.depth, spec.length) / 2 - 1e-4)
    _length("contact_z", spec.contact_z, MOUNT_Z + spec.tip_fillet, spec.distal_z - spec.tip_fillet)
    if spec.palmar_x <= 0.0:
        raise FingertipError(
            f"depth = {_mm(spec.depth)} leaves the palmar face at x = {_mm(spec.palmar_x)}; "
            f"valid: depth > {_mm(-spec.dorsal_x)} (palmar face on the +x side)"
        )
    c = spec.core
    _length("core.length", c.length, 0.003, spec.length - spec.skin_min)
    _length("core.width", c.width, 0.003, spec.width - 2 * spec.skin_min)
    _length("core.x_min", c.x_min, spec.dorsal_x + spec.skin_min, spec.palmar_x - spec.skin_min - 0.003)
    _length("core.x_max", c.x_max, c.x_min + 0.003, spec.palmar_x - spec.skin_min)
    _length("core.fillet", c.fillet, 0.0, min(c.width, c.x_max - c.x_min) / 2 - 1e-4)
    ins = c.inserts
    if not isinstance(ins.count, int) or not 0 <= ins.count <= 4:
        raise FingertipError(f"core.inserts.count = {ins.count!r} is out of range; valid: 0 to 4")
    _length("core.inserts.hole_diameter", ins.hole_diameter, 0.001, min(c.width, c.x_max - c.x_min) - 0.002)
    _length("core.inserts.hole_depth", ins.hole_depth, 0.001, c.length - 0.001)
    span = ins.spacing * max(ins.count - 1, 0) + ins.hole_diameter
    _length("core.inserts.spacing", ins.spacing, 0.0 if ins.count <= 1 else ins.hole_diameter + 0.0005, 0.08)
    if span > c.width - 0.002:
        raise FingertipError(
            f"core.inserts.spacing = {_mm(ins.spacing)} puts the holes outside the core; "
            f"valid: up to {_mm((c.width - 0.002 - ins.hole_diameter) / max(ins.count - 1, 1))}"
        )
    kx_max, ky_max = max_curvature(spec)
    if abs(kx) >= kx_max:
        raise FingertipError(f"kx = {kx:g} 1/m is too curved for the envelope; valid: |kx| < {kx_max:.1f} 1/m")
    if abs(ky) >= ky_max:
        raise FingertipError(f"ky = {ky:g} 1/m is too curved for the envelope; valid: |ky| < {ky_max:.1f} 1/m")
    u, v = face_extents(spec)
    if (kx * u) ** 2 + (ky * v) ** 2 >= 0.95:
        raise FingertipError(
            f"kx, ky = {kx:g}, {ky:g} 1/m are together too curved for the envelope; "
            f"valid: (kx*{u * 1e3:.2f} mm)^2 + (ky*{v * 1e3:.2f} mm)^2 < 0.95"
        )

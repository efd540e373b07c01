"""Mold parameters (frozen, SI units: m, kg/m^3, fractions) and their validation.

Every field that shapes the *shared* parts (base plate, core) lives here or in the fingertip's
envelope/core fields; none of them depends on the curvatures (kx, ky).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import MoldError


@dataclass(frozen=True)
class BoltSpec:
    """A metric clamping bolt with a hex nut (m). Default M3: 3.4 mm through-hole, 5.5 mm nut."""

    name: str = "M3"
    diameter: float = 0.003
    hole_diameter: float = 0.0034
    nut_width: float = 0.0055  # across flats
    nut_thickness: float = 0.0024


BOLTS = {
    "M2": BoltSpec("M2", 0.002, 0.0024, 0.004, 0.0016),
    "M2.5": BoltSpec("M2.5", 0.0025, 0.0029, 0.005, 0.002),
    "M3": BoltSpec(),
    "M4": BoltSpec("M4", 0.004, 0.0045, 0.007, 0.0032),
}
#: Standard metric bolt lengths (m) for the bill of materials.
BOLT_LENGTHS = tuple(v / 1000 for v in (6, 8, 10, 12, 16, 20, 25, 30, 35, 40, 45, 50, 60, 70, 80))


@dataclass(frozen=True)
class MoldParams:
    """Settings of a mold set (m, fractions, kg/m^3).

    clearance: printing clearance between pins and sockets (radial) and around the core pins.
    wall: cavity wall thickness around the fingertip envelope (also the base plate thickness).
    min_wall: the smallest wall the geometric check accepts anywhere in a printed part.
    shrinkage: linear shrinkage of the silicone (fraction); the cavity is enlarged by 1/(1 - s).
    bed: printer build volume (x, y, z). waste: extra silicone mixed (fraction).
    contact_patch_radius: radius of the nominal contact patch the parting line must avoid.
    """

    clearance: float = 0.0002
    wall: float = 0.003
    min_wall: float = 0.0012
    shrinkage: float = 0.0
    bed: tuple[float, float, float] = (0.18, 0.18, 0.18)
    waste: float = 0.10
    bolt: BoltSpec = field(default_factory=BoltSpec)
    pin_diameter: float = 0.003
    pin_length: float = 0.003
    sprue_diameter: float = 0.004
    funnel_diameter: float = 0.010
    funnel_height: float = 0.005
    vent_diameter: float = 0.0015
    contact_patch_radius: float = 0.004
    pla_density: float = 1240.0
    voxel: float = 0.0005  # pitch of the trapped-air flood test

    def __post_init__(self) -> None:
        validate(self)

    @property
    def shrink_scale(self) -> float:
        """Factor the cavity is scaled by so the cured part comes out at nominal size."""
        return 1.0 / (1.0 - self.shrinkage)

    def to_dict(self) -> dict:
        import dataclasses

        return dataclasses.asdict(self)


def _num(name: str, v, lo: float, hi: float, unit: str = "mm", scale: float = 1e3) -> None:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise MoldError(f"{name} = {v!r} is not a number") from None
    if not math.isfinite(x) or not lo <= x <= hi:
        shown = f"{x * scale:g} {unit}".strip() if math.isfinite(x) else str(x)
        raise MoldError(f"{name} = {shown} is out of range; valid: {lo * scale:g} to {hi * scale:g} {unit}".strip())


def validate(p: MoldParams) -> None:
    """Raise :class:`MoldError` (one line: parameter, value, valid range) for bad settings."""
    _num("clearance", p.clearance, 0.0, 0.001)
    _num("min_wall", p.min_wall, 0.0004, 0.005)
    _num("wall", p.wall, max(p.min_wall, 0.0015), 0.02)
    _num("shrinkage", p.shrinkage, 0.0, 0.05, "", 1.0)
    _num("waste", p.waste, 0.0, 1.0, "", 1.0)
    if not isinstance(p.bed, tuple) or len(p.bed) != 3:
        raise MoldError(f"bed = {p.bed!r} must be three lengths (x, y, z)")
    for axis, v in zip("xyz", p.bed):
        _num(f"bed {axis}", v, 0.01, 2.0)
    _num("pin_diameter", p.pin_diameter, 0.0015, 0.008)
    _num("pin_length", p.pin_length, 0.001, 0.01)
    _num("sprue_diameter", p.sprue_diameter, 0.002, 0.01)
    _num("funnel_diameter", p.funnel_diameter, p.sprue_diameter, 0.03)
    _num("funnel_height", p.funnel_height, 0.002, 0.02)
    _num("vent_diameter", p.vent_diameter, 0.0008, 0.004)
    _num("contact_patch_radius", p.contact_patch_radius, 0.0, 0.01)
    _num("pla_density", p.pla_density, 100.0, 20000.0, "kg/m^3", 1.0)
    _num("voxel", p.voxel, 0.0002, 0.002)
    b = p.bolt
    if not isinstance(b, BoltSpec):
        raise MoldError(f"bolt = {b!r} is not a BoltSpec; valid: {', '.join(BOLTS)}")
    _num("bolt.hole_diameter", b.hole_diameter, b.diameter, b.diameter * 1.5)


def parse_bed_mm(text: str) -> tuple[float, float, float]:
    """'180' or '200,200,180' (also 'x' or spaces between) in mm -> (x, y, z) in m. An empty item
    ('180,,180', '200,') is refused, never dropped."""
    t = str(text).strip().lower()
    parts = [p.strip() for p in t.replace("x", ",").split(",")] if ("," in t or "x" in t) else t.split()
    if not parts or not all(parts):
        raise MoldError(f"bed_mm = {text!r} has an empty item; valid: e.g. 180 or 200,200,180 (mm)")
    try:
        vals = [float(t) for t in parts]
    except ValueError:
        raise MoldError(f"bed_mm = {text!r} is not one or three numbers; valid: e.g. 180 or 200,200,180") from None
    if len(vals) == 1:
        vals = vals * 3
    if len(vals) != 3:
        raise MoldError(f"bed_mm = {text!r} has {len(vals)} numbers; valid: one (cube) or three (x,y,z)")
    return tuple(v * 1e-3 for v in vals)


def params_from_cli(
    clearance_mm: float = 0.2,
    wall_mm: float = 3.0,
    min_wall_mm: float = 1.2,
    shrinkage: float = 0.0,
    bed_mm: str = "180",
    waste: float = 0.10,
    bolt_name: str = "M3",
) -> MoldParams:
    """MoldParams from CLI units (mm, fractions); MoldError names the flag's parameter on bad input."""
    return MoldParams(
        clearance=clearance_mm * 1e-3,
        wall=wall_mm * 1e-3,
        min_wall=min_wall_mm * 1e-3,
        shrinkage=shrinkage,
        bed=parse_bed_mm(bed_mm),
        waste=waste,
        bolt=bolt(bolt_name),
    )


def bolt(name: str) -> BoltSpec:
    """The clamping bolt called ``name`` (M2, M2.5, M3, M4)."""
    if name not in BOLTS:
        raise MoldError(f"bolt = {name!r} is not known; valid: {', '.join(BOLTS)}")
    return BOLTS[name]

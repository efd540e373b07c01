"""Build a mold set for one fingertip: base plate, core, two cavity halves (tip frame, m).

Casting orientation: mount face down (+z up). The core stands on the base plate, located by
pins that enter its heat-set insert holes; the cavity halves meet on the parting plane x = x_p,
register to each other and to the base with pins, clamp with bolts along x and leave a sprue
(pour funnel) and vents at the top of the cavity.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import manifold3d as m3d
import numpy as np

import fingertips as ft

from .errors import MoldError
from .geometry import EPS, box, cyl_x, cyl_z, drop_slivers, hex_x, union
from .layout import Layout, layout_for
from .params import MoldParams
from .parting import choose_parting_x

PART_NAMES = ("base", "core", "cavity_a", "cavity_b")
#: Pull (release) direction of each part relative to the cast fingertip, in the tip frame.
PULL = {"base": (0.0, 0.0, -1.0), "core": (0.0, 0.0, 0.0), "cavity_a": (1.0, 0.0, 0.0), "cavity_b": (-1.0, 0.0, 0.0)}


@dataclass(frozen=True)
class Channel:
    """A vertical pour or vent channel leaving the cavity ceiling at (x, y, z_start) (m)."""

    kind: str  # "sprue" | "vent"
    x: float
    y: float
    z_start: float
    radius: float


@dataclass
class MoldSet:
    """All solids of one mold (tip frame, m) and what the checks need to know about them."""

    spec: ft.FingertipSpec
    params: MoldParams
    layout: Layout
    parting_x: float
    parting_range: tuple[float, float]
    parts: dict[str, m3d.Manifold]
    cavity_shape: m3d.Manifold  # the (shrink-scaled) outer shape the halves are cut around
    core_blank: m3d.Manifold
    channels: tuple[Channel, ...]
    designed_empty: m3d.Manifold  # openings that stay empty by design (channels, holes, gaps)
    channel_volume: float  # sprue + vents inside the block (m^3): silicone poured but cut off
    designed_volume: float  # volume of designed_empty (m^3)
    checks: dict = field(default_factory=dict)


def _ceiling_z(shape: m3d.Manifold, x: float, y: float, z_top: float, z_bot: float) -> float | None:
    hits = shape.ray_cast([x, y, z_top], [x, y, z_bot])
    return None if not hits else float(hits[0].position[2])


def _cut_sockets(layout: Layout, x_p: float) -> tuple[list, list, list, list]:
    """Base-pin and half-to-half pins and sockets: (base_pins, base_sockets, x_pins, x_sockets)."""
    p, L = layout.params, layout
    r_pin, r_sock = p.pin_diameter / 2, p.pin_diameter / 2 + p.clearance
    z0 = L.mount_z
    base_pins, base_socks, x_pins, x_socks = [], [], [], []
    for x in L.base_pin_x:
        for y in (-L.bolt_y, L.bolt_y):
            base_pins.append(cyl_z(x, y, z0 - L.base_thickness / 2, z0 + p.pin_length, r_pin))
            base_socks.append(cyl_z(x, y, z0 - EPS, z0 + p.pin_length + p.clearance, r_sock))
    for y in (-L.bolt_y, L.bolt_y):
        x_pins.append(cyl_x(y, L.xpin_z, x_p - p.pin_length / 2, x_p + p.pin_length, r_pin))
        x_socks.append(cyl_x(y, L.xpin_z, x_p - EPS, x_p + p.pin_length + p.clearance, r_sock))
    return base_pins, base_socks, x_pins, x_socks


@functools.lru_cache(maxsize=16)
def build_base(layout: Layout) -> m3d.Manifold:
    """The base plate (shared): slab under the mount plane, registration pins, core pins."""
    L = layout
    z0 = L.mount_z
    slab = box([L.block_lo[0], L.block_lo[1], z0 - L.base_thickness], [L.block_hi[0], L.block_hi[1], z0])
    base_pins, _, _, _ = _cut_sockets(layout, 0.5 * (L.base_pin_x[0] + L.base_pin_x[1]))
    core_pins = [
        cyl_z(x, y, z0 - L.base_thickness / 2, z0 + L.core_pin_height, L.core_pin_radius) for x, y in L.core_pins
    ]
    return union([slab, *base_pins, *core_pins])


def _bolt_cuts(layout: Layout) -> tuple[list, list]:
    p, L = layout.params, layout
    x0, x1 = L.block_lo[0], L.block_hi[0]
    trap_depth = p.bolt.nut_thickness + p.clearance + 0.0002
    holes, traps = [], []
    for y in (-L.bolt_y, L.bolt_y):
        for z in L.bolt_z:
            holes.append(cyl_x(y, z, x0 - EPS, x1 + EPS, p.bolt.hole_diameter / 2))
            traps.append(hex_x(y, z, x1 - trap_depth, x1 + EPS, p.bolt.nut_width + 2 * p.clearance))
    return holes, traps


def _channels(
    layout: Layout, shape: m3d.Manifold, x_p: float, extra: tuple[tuple[float, float], ...] = ()
) -> list[Channel]:
    """Sprue at the top of the cavity on the parting plane, two vents at the ends of the top
    plateau, and one vent per extra (x, y) (pockets found by the trapped-air test)."""
    p, L = layout.params, layout
    z_top, z_bot = L.block_hi[2] + 0.001, L.mount_z - 0.001
    zc = _ceiling_z(shape, x_p, 0.0, z_top, z_bot)
    if zc is None:
        raise MoldError(f"parting plane x = {x_p * 1e3:.2f} mm misses the fingertip; cannot place the sprue")
    ys = np.linspace(0.0, L.envelope[1][1], 81)
    zs = np.array([_ceiling_z(shape, x_p, float(y), z_top, z_bot) or -np.inf for y in ys])
    plateau = float(ys[zs >= zs.max() - 1e-7].max())
    r_v = p.vent_diameter / 2
    y_v = max(0.8 * plateau, p.funnel_diameter / 2 + p.min_wall + r_v + 0.0002)
    y_v = min(y_v, L.envelope[1][1] - r_v - 0.001)
    chans = [Channel("sprue", x_p, 0.0, zc, p.sprue_diameter / 2)]
    for y in (-y_v, y_v):
        z = _ceiling_z(shape, x_p, y, z_top, z_bot)
        chans.append(Channel("vent", x_p, float(y), float(z), r_v))
    for x, y in extra:
        z = _ceiling_z(shape, x, y, z_top, z_bot)
        if z is not None:
            chans.append(Channel("vent", float(x), float(y), z, r_v))
    return chans


def channel_solids(layout: Layout, chans: list[Channel]) -> list[m3d.Manifold]:
    """Solids of the sprue (cylinder + funnel cone) and vents, from 0.3 mm inside the cavity to above the top."""
    p, L = layout.params, layout
    top = L.block_hi[2]
    out = []
    for c in chans:
        z0 = c.z_start - 0.0003
        if c.kind == "sprue":
            z_f = top - p.funnel_height
            out.append(cyl_z(c.x, c.y, z0, z_f + EPS, c.radius))
            out.append(cyl_z(c.x, c.y, z_f, top + EPS, c.radius, p.funnel_diameter / 2))
        else:
            out.append(cyl_z(c.x, c.y, z0, top + EPS, c.radius))
    return out


def cavity_shape(spec: ft.FingertipSpec, layout: Layout) -> m3d.Manifold:
    """The fingertip's outer shape scaled about the core's mount-face centre by the shrinkage factor."""
    # Merge the refinement's coplanar/near-coplanar triangles (deviation <= 10 nm): half the
    # triangles, so the booleans and checks below run faster; the shape is unchanged for printing.
    outer = ft.build(spec).outer.simplify(1e-8)
    S = layout.params.shrink_scale
    if S == 1.0:
        return outer
    c = np.array(layout.pivot)
    return outer.translate(list(-c)).scale([S, S, S]).translate(list(c))


def build_mold(
    spec: ft.FingertipSpec, params: MoldParams | None = None, extra_vents: tuple[tuple[float, float], ...] = ()
) -> MoldSet:
    """Build the four parts of ``spec``'s mold (tip frame, m) without running the checks.

    Raises MoldError for the stock tip, a design that cannot be demolded with two halves, or a
    layout that does not fit the settings."""
    params = params or MoldParams()
    layout = layout_for(spec, params)
    try:
        sol = ft.build(spec)
    except ft.FingertipError as exc:
        raise MoldError(str(exc)) from None
    shape = cavity_shape(spec, layout)
    x_p, x_range = choose_parting_x(spec.name, shape)
    L, p = layout, params
    margin = p.pin_diameter / 2 + p.clearance + p.min_wall
    if not L.base_pin_x[0] + margin <= x_p <= L.base_pin_x[1] - margin:
        raise MoldError(
            f"parting plane x = {x_p * 1e3:.2f} mm falls on a base registration pin; valid: "
            f"{(L.base_pin_x[0] + margin) * 1e3:.2f} to {(L.base_pin_x[1] - margin) * 1e3:.2f} mm"
        )
    chans = _channels(layout, shape, x_p, extra_vents)
    chan_solids = channel_solids(layout, chans)
    holes, traps = _bolt_cuts(layout)
    base_pins, base_socks, x_pins, x_socks = _cut_sockets(layout, x_p)

    block = box(L.block_lo, L.block_hi)
    body = block - union([shape, *chan_solids, *holes, *traps, *base_socks])
    cavity_a = drop_slivers(body.trim_by_plane([1.0, 0.0, 0.0], x_p) - union(x_socks))
    cavity_b = drop_slivers(body.trim_by_plane([-1.0, 0.0, 0.0], -x_p) + union(x_pins))
    base = build_base(layout)
    blank = sol.outer - sol.skin
    core = sol.core
    halves_box = box(L.block_lo, L.block_hi)
    in_cavity = (union(chan_solids) ^ halves_box) - shape  # sprue and vents above the cavity ceiling
    chan_vol = in_cavity.volume()
    x_sock_a = union(x_socks).trim_by_plane([1.0, 0.0, 0.0], x_p)
    features = (union([*holes, *traps, *base_socks, x_sock_a]) ^ halves_box) - union([*x_pins, *base_pins])
    core_gaps = (blank - core) - base  # insert holes around the core pins
    designed = union([in_cavity, features, core_gaps])  # disjoint pieces (lazy; for inspection)
    designed_vol = chan_vol + features.volume() + core_gaps.volume()
    parts = {"base": base, "core": core, "cavity_a": cavity_a, "cavity_b": cavity_b}
    return MoldSet(
        spec,
        params,
        layout,
        x_p,
        x_range,
        parts,
        shape,
        blank,
        tuple(chans),
        designed,
        float(chan_vol),
        float(designed_vol),
    )

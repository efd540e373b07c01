"""The shared layout of a mold set (tip frame, m): block, base plate, bolts, pins.

A :class:`Layout` is computed only from the fields every design of a family shares (envelope,
core, inserts, resolution) and the mold parameters, never from the curvatures, so the base
plate and core built from it are byte-identical across designs. The casting orientation is
mount face down: +z (tip frame) points up, the base plate lies below the mount plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import fingertips as ft

from .errors import MoldError
from .params import MoldParams


@dataclass(frozen=True)
class Layout:
    """Positions and sizes shared by every design with the same envelope, core and params (m)."""

    params: MoldParams
    envelope: tuple[tuple[float, float, float], tuple[float, float, float]]  # cavity envelope (shrink-scaled)
    pivot: tuple[float, float, float]  # shrinkage scaling centre: core axis on the mount face
    block_lo: tuple[float, float, float]  # cavity block (both halves), z from the mount plane
    block_hi: tuple[float, float, float]
    base_thickness: float
    bolt_y: float  # clamping bolts along x at y = +-bolt_y
    bolt_z: tuple[float, float]
    xpin_z: float  # half-to-half pins along x at (+-bolt_y, xpin_z)
    base_pin_x: tuple[float, float]  # base-to-half pins (dorsal, palmar) at y = +-bolt_y
    core_pins: tuple[tuple[float, float], ...]  # (x, y) of the pins entering the insert holes
    core_pin_radius: float
    core_pin_height: float
    insert_hole_depth: float
    mount_z: float

    @property
    def full_lo(self) -> np.ndarray:
        """Lower corner of the whole assembled mold (base plate included)."""
        lo = np.array(self.block_lo)
        lo[2] -= self.base_thickness
        return lo

    @property
    def full_hi(self) -> np.ndarray:
        return np.array(self.block_hi)


def shared_fields(spec: ft.FingertipSpec) -> dict:
    """The spec fields the shared parts may depend on (JSON-ready, SI)."""
    return {
        "dorsal_x": spec.dorsal_x,
        "depth": spec.depth,
        "width": spec.width,
        "length": spec.length,
        "mount_z": spec.mount_z,
        "core": spec.core.__dict__ | {"inserts": spec.core.inserts.__dict__},
        "resolution": spec.resolution,
    }


def layout_for(spec: ft.FingertipSpec, params: MoldParams) -> Layout:
    """The shared layout of ``spec``'s family (uses only :func:`shared_fields`)."""
    if spec.kind != "cast":
        raise MoldError(
            f"preset = {spec.name!r} is the Allegro's own stock tip and is not cast; "
            f"valid: {', '.join(ft.CAST_PRESETS)} or --kx/--ky"
        )
    ins = spec.core.inserts
    if ins.count < 2:
        raise MoldError(
            f"core.inserts.count = {ins.count} cannot locate the core on the base plate; valid: 2 to 4 insert holes"
        )
    p = params
    S = p.shrink_scale
    z0 = spec.mount_z
    pivot = np.array([0.5 * (spec.core.x_min + spec.core.x_max), 0.0, z0])
    env_lo = np.array([spec.dorsal_x, -spec.width / 2, z0])
    env_hi = np.array([spec.palmar_x, spec.width / 2, spec.distal_z])
    env_lo = pivot + (env_lo - pivot) * S
    env_hi = pivot + (env_hi - pivot) * S

    nut_r = (p.bolt.nut_width + 2 * p.clearance) / math.sqrt(3.0)  # circumradius of the nut trap
    bolt_y = env_hi[1] + p.wall + nut_r
    half_y = bolt_y + nut_r + p.wall
    top = env_hi[2] + max(p.wall, p.funnel_height)
    block_lo = (env_lo[0] - p.wall, -half_y, z0)
    block_hi = (env_hi[0] + p.wall, half_y, top)

    sock_r = p.pin_diameter / 2 + p.clearance
    hole_r = p.bolt.hole_diameter / 2
    gap = p.min_wall + 0.0005  # designed spacing between features: the min wall plus a margin
    z_lo = z0 + p.pin_length + p.clearance + gap + nut_r
    z_hi = top - gap - nut_r
    z_pin = 0.5 * (z_lo + z_hi)
    if z_hi - z_lo < 2 * (hole_r + sock_r + gap):
        need = (2 * (hole_r + sock_r + gap) + (z_lo - z0) + (top - z_hi)) * 1e3
        raise MoldError(
            f"length = {spec.length * 1e3:g} mm leaves no room for two {p.bolt.name} bolts and the "
            f"registration pins; valid: a mold block at least {need:.1f} mm tall (longer envelope "
            f"or smaller --bolt)"
        )
    core_r = ins.hole_diameter / 2 - p.clearance
    if core_r < 0.0005:
        raise MoldError(
            f"clearance = {p.clearance * 1e3:g} mm leaves no core pin in a {ins.hole_diameter * 1e3:g} "
            f"mm insert hole; valid: up to {(ins.hole_diameter / 2 - 0.0005) * 1e3:.2f} mm"
        )
    pins = tuple((float(x), float(y)) for x, y, _ in ft.insert_positions(spec))
    return Layout(
        params=p,
        envelope=(tuple(map(float, env_lo)), tuple(map(float, env_hi))),
        pivot=tuple(map(float, pivot)),
        block_lo=tuple(map(float, block_lo)),
        block_hi=tuple(map(float, block_hi)),
        base_thickness=float(p.wall),
        bolt_y=float(bolt_y),
        bolt_z=(float(z_lo), float(z_hi)),
        xpin_z=float(z_pin),
        base_pin_x=(float(block_lo[0] + sock_r + gap), float(block_hi[0] - sock_r - gap)),
        core_pins=pins,
        core_pin_radius=float(core_r),
        core_pin_height=float(ins.hole_depth - p.clearance),
        insert_hole_depth=float(ins.hole_depth),
        mount_z=float(z0),
    )


def check_bed_floor(spec: ft.FingertipSpec, params: MoldParams) -> None:
    """Refuse a print bed (``params.bed``, m) too small for **every** design of ``spec``'s family, before any mold
    is made: the base plate (printed flat: the mold block's x-y extent, at least the plate thick) and each cavity
    half (printed on its parting face: the block's y-z face) are at least that large whatever the curvatures.
    Raises MoldError naming the bed and the smallest footprint it must hold."""
    L = layout_for(spec, params)
    ext = np.array(L.block_hi) - np.array(L.block_lo)
    bed_foot = sorted(params.bed[:2])
    for name, foot, height in (
        ("the base plate", sorted((float(ext[0]), float(ext[1]))), L.base_thickness),
        ("a cavity half", sorted((float(ext[1]), float(ext[2]))), 0.0),
    ):
        if foot[0] > bed_foot[0] or foot[1] > bed_foot[1] or height > params.bed[2]:
            raise MoldError(
                f"bed = {' x '.join(f'{v * 1e3:g}' for v in params.bed)} mm is too small for {name} of any "
                f"design on this envelope (at least {foot[1] * 1e3:.1f} x {foot[0] * 1e3:.1f} mm as printed); "
                "valid: a bed at least that size (--bed-mm)"
            )

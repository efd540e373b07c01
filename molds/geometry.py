"""Small manifold3d primitives for mold features (tip frame, m)."""

from __future__ import annotations

import math

import manifold3d as m3d
import numpy as np

#: Target edge length (m) of circular features.
ARC_RES = 0.0005
#: Overlap (m) used so that unions and cuts never leave coplanar skins.
EPS = 1e-4

# Maps an extrusion along +z to one along +x: (x, y, z) -> (z, y, -x)... as a proper rotation.
_Z_TO_X = np.array([[0.0, 0, 1, 0], [0, 1.0, 0, 0], [-1.0, 0, 0, 0]])
# (u, v, w) -> (y, z, x): maps the x axis onto the z axis so that slice/project work along x.
X_TO_Z = np.array([[0.0, 1, 0, 0], [0, 0, 1.0, 0], [1.0, 0, 0, 0]])


def segments(radius: float) -> int:
    """Segments per full circle for edges of about ARC_RES (a multiple of 4)."""
    return 4 * max(3, math.ceil(0.5 * math.pi * radius / ARC_RES))


def box(lo, hi) -> m3d.Manifold:
    """Axis-aligned box between corners ``lo`` and ``hi`` (m)."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    return m3d.Manifold.cube(list(hi - lo)).translate(list(lo))


def cyl_z(x: float, y: float, z0: float, z1: float, r0: float, r1: float | None = None) -> m3d.Manifold:
    """Cylinder (or cone frustum r0 -> r1) along +z from z0 to z1 at (x, y)."""
    r1 = r0 if r1 is None else r1
    n = segments(max(r0, r1))
    return m3d.Manifold.cylinder(z1 - z0, r0, r1, n).translate([x, y, z0])


def cyl_x(y: float, z: float, x0: float, x1: float, r: float) -> m3d.Manifold:
    """Cylinder along +x from x0 to x1 through (y, z)."""
    c = m3d.Manifold.cylinder(x1 - x0, r, r, segments(r)).transform(_Z_TO_X)
    return c.translate([x0, y, z])


def hex_x(y: float, z: float, x0: float, x1: float, across_flats: float) -> m3d.Manifold:
    """Hexagonal prism (nut trap) along +x from x0 to x1 through (y, z), flats parallel to x-y."""
    r = across_flats / math.sqrt(3.0)
    pts = [(r * math.cos(math.pi / 3 * i), r * math.sin(math.pi / 3 * i)) for i in range(6)]
    prism = m3d.Manifold.extrude(m3d.CrossSection([pts]), x1 - x0).transform(_Z_TO_X)
    return prism.translate([x0, y, z])


def union(parts) -> m3d.Manifold:
    """Union of a list of manifolds (empty manifold for an empty list)."""
    parts = [p for p in parts if p is not None]
    if not parts:
        return m3d.Manifold()
    return m3d.Manifold.batch_boolean(parts, m3d.OpType.Add)


def drop_slivers(solid: m3d.Manifold, min_volume: float = 1e-12) -> m3d.Manifold:
    """``solid`` without the zero-volume pieces that booleans on coplanar faces can leave
    (e.g. where the fingertip's mount face lies in the block's bottom plane)."""
    pieces = solid.decompose()
    if len(pieces) <= 1:
        return solid
    return m3d.Manifold.compose([p for p in pieces if p.volume() > min_volume])

"""Build a fingertip's solids with manifold3d: outer shape, silicone skin and rigid core.

All solids are in the Allegro tip frame, in metres. The cast outer shape is one code path for
any (kx, ky): a filleted envelope block is refined to ``spec.resolution`` edges and warped so
that its palmar face becomes the biconic contact surface (see :mod:`fingertips.surface`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import manifold3d as m3d
import numpy as np
import trimesh

from .errors import FingertipError
from .spec import FingertipSpec
from .surface import biconic_sag, contact_coords

# y = -w, z = v: extrusion (u, v, w) of an x-z profile along -y (det +1).
_XZ_TO_TIP = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0]])
# x = w, y = u, z = v: extrusion of a y-z profile along +x (det +1).
_YZ_TO_TIP = np.array([[0, 0, 1.0, 0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]])


@dataclass(frozen=True)
class FingertipSolid:
    """The solids of one fingertip (tip frame, m). ``skin`` and ``core`` are None for stock."""

    spec: FingertipSpec
    outer: m3d.Manifold
    skin: m3d.Manifold | None
    core: m3d.Manifold | None
    min_skin: float | None  # smallest skin thickness over the core (m)

    def meshes(self) -> dict[str, trimesh.Trimesh]:
        """Trimesh meshes (m, tip frame) by part name: outer, and skin/core for cast tips."""
        parts = {"outer": self.outer, "skin": self.skin, "core": self.core}
        return {k: to_trimesh(v) for k, v in parts.items() if v is not None}


def to_trimesh(solid: m3d.Manifold) -> trimesh.Trimesh:
    """A manifold as a trimesh without re-processing (keeps vertex order, so exports are stable)."""
    mesh = solid.to_mesh()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64)
    return trimesh.Trimesh(verts, faces, process=False)


def _segments(radius: float, resolution: float) -> int:
    """Segments per full circle so that arc edges are about ``resolution`` long (multiple of 4)."""
    return 4 * max(2, math.ceil(0.5 * math.pi * radius / resolution))


def _rounded_rect(u0: float, u1: float, v0: float, v1: float, r: float, res: float) -> m3d.CrossSection:
    if r <= 0.0:
        return m3d.CrossSection.square([u1 - u0, v1 - v0]).translate([u0, v0])
    inner = m3d.CrossSection.square([u1 - u0 - 2 * r, v1 - v0 - 2 * r]).translate([u0 + r, v0 + r])
    # miter limit and segment count positional: manifold3d 3.x names the count circular_segments, 4.x quality
    return inner.offset(r, m3d.JoinType.Round, 2.0, _segments(r, res))


def _distal_rounded(u0: float, u1: float, v0: float, v1: float, r: float, res: float) -> m3d.CrossSection:
    """A u-v rectangle rounded (radius r) only at its two high-v corners."""
    if r <= 0.0:
        return _rounded_rect(u0, u1, v0, v1, 0.0, res)
    low = m3d.CrossSection.square([u1 - u0, (v1 - v0) - r]).translate([u0, v0])
    return low + _rounded_rect(u0, u1, v0 - r, v1, r, res)


def _envelope_block(spec: FingertipSpec) -> m3d.Manifold:
    """The flat-faced, filleted envelope (palmar face planar at x = palmar_x)."""
    res = spec.resolution
    x0, x1 = spec.dorsal_x, spec.palmar_x
    y0, y1 = -spec.width / 2, spec.width / 2
    z0, z1 = spec.mount_z, spec.distal_z
    along_z = m3d.Manifold.extrude(_rounded_rect(x0, x1, y0, y1, spec.edge_fillet, res), z1 - z0).translate([0, 0, z0])
    along_y = m3d.Manifold.extrude(_distal_rounded(x0, x1, z0, z1, spec.tip_fillet, res), y1 - y0)
    along_y = along_y.transform(_XZ_TO_TIP).translate([0, y1, 0])
    along_x = m3d.Manifold.extrude(_distal_rounded(y0, y1, z0, z1, spec.tip_fillet, res), x1 - x0)
    along_x = along_x.transform(_YZ_TO_TIP).translate([x0, 0, 0])
    block = m3d.Manifold.batch_boolean([along_z, along_y, along_x], m3d.OpType.Intersect)
    return weld(block)


def weld(solid: m3d.Manifold, tol: float = 1e-9) -> m3d.Manifold:
    """Collapse edges shorter than ``tol`` (m) and drop the triangles they flatten.

    Where three tangent fillets meet, the intersection leaves zero-length edges; they are
    harmless in memory but make exported (float32) STL files non-manifold once welded."""
    mesh = to_trimesh(solid)
    key = np.round(mesh.vertices / tol).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    faces = inverse.reshape(-1)[mesh.faces]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    if keep.all() and len(first) == len(mesh.vertices):
        return solid
    out = m3d.Manifold(
        m3d.Mesh64(
            vert_properties=np.ascontiguousarray(mesh.vertices[first]),
            tri_verts=np.ascontiguousarray(faces[keep].astype(np.uint64)),
        )
    )
    if out.status() != m3d.Error.NoError:
        raise FingertipError(f"welding short edges broke the solid ({out.status()})")
    return out


def _warp_to_surface(spec: FingertipSpec, block: m3d.Manifold) -> m3d.Manifold:
    """Warp the refined block so its palmar face is the biconic surface, highest point at palmar_x.


    x' = x - w(x) (s(u, v) - c), w = (x - dorsal_x) / depth in [0, 1]: the dorsal face stays put,
    side faces stay in their planes, so y and z extents never change."""
    kx, ky = spec.kx, spec.ky

    def warp(pts: np.ndarray) -> np.ndarray:
        pts = np.array(pts, dtype=np.float64)
        uvh = contact_coords(spec, pts)
        s = biconic_sag(kx, ky, uvh[:, 0], uvh[:, 1])
        w = np.clip((pts[:, 0] - spec.dorsal_x) / spec.depth, 0.0, 1.0)
        # Largest c with x' <= palmar_x everywhere: the highest warped vertex lands exactly on it.
        lift = w > 1e-9
        c = float(np.min(s[lift] + (spec.palmar_x - pts[lift, 0]) / w[lift]))
        pts[:, 0] -= w * (s - c)
        return pts

    return block.refine_to_length(spec.resolution).warp_batch(warp)


def _core_blank(spec: FingertipSpec, below: float = 0.0) -> m3d.Manifold:
    """The core's outer envelope (no holes): the volume the silicone may not fill; ``below`` (m)
    extends it through the mount plane (for clean cuts)."""
    c = spec.core
    sec = _rounded_rect(c.x_min, c.x_max, -c.width / 2, c.width / 2, c.fillet, spec.resolution)
    return m3d.Manifold.extrude(sec, c.length + below).translate([0, 0, spec.mount_z - below])


def core_blank(spec: FingertipSpec) -> m3d.Manifold:
    """The core's outer envelope without insert holes (tip frame, m): the volume silicone may not fill."""
    return _core_blank(spec)


def _insert_holes(spec: FingertipSpec) -> m3d.Manifold | None:
    ins = spec.core.inserts
    if ins.count == 0:
        return None
    x = 0.5 * (spec.core.x_min + spec.core.x_max)
    r = ins.hole_diameter / 2
    eps = 1e-4
    holes = []
    for i in range(ins.count):
        y = (i - (ins.count - 1) / 2) * ins.spacing
        cyl = m3d.Manifold.cylinder(ins.hole_depth + eps, r, r, _segments(r, spec.resolution / 2))
        holes.append(cyl.translate([x, y, spec.mount_z - eps]))
    return m3d.Manifold.batch_boolean(holes, m3d.OpType.Add)


def insert_positions(spec: FingertipSpec) -> np.ndarray:
    """Centres (n, 3) of the insert holes on the mount face (tip frame, m)."""
    ins = spec.core.inserts
    x = 0.5 * (spec.core.x_min + spec.core.x_max)
    return np.array([[x, (i - (ins.count - 1) / 2) * ins.spacing, spec.mount_z] for i in range(ins.count)])


def _box_distance(spec: FingertipSpec, pts: np.ndarray) -> np.ndarray:
    """Distance (m) from points to the core's box (zero inside); a lower bound for the filleted core."""
    c = spec.core
    lo = np.array([c.x_min, -c.width / 2, spec.mount_z])
    hi = np.array([c.x_max, c.width / 2, spec.mount_z + c.length])
    d = np.maximum(np.maximum(lo - pts, pts - hi), 0.0)
    return np.linalg.norm(d, axis=1)


def skin_thickness(spec: FingertipSpec, outer: m3d.Manifold) -> float:
    """Smallest distance (m) from the outer surface (mount face excluded) to the core."""
    verts = np.asarray(outer.to_mesh().vert_properties, dtype=np.float64)[:, :3]
    verts = verts[verts[:, 2] > spec.mount_z + 1e-7]
    return float(_box_distance(spec, verts).min())


@functools.lru_cache(maxsize=64)
def build(spec: FingertipSpec) -> FingertipSolid:
    """Build the solids of ``spec`` (tip frame, m); raises FingertipError if the skin over the
    core is thinner than ``spec.skin_min``. Results are cached per (hashable, frozen) spec."""
    if spec.kind == "stock":
        return FingertipSolid(spec, _stock(spec), None, None, None)
    outer = _warp_to_surface(spec, _envelope_block(spec))
    thickness = skin_thickness(spec, outer)
    if thickness < spec.skin_min * (1 - 1e-6):
        raise FingertipError(
            f"kx, ky = {spec.kx:g}, {spec.ky:g} 1/m leave {thickness * 1e3:.2f} mm of skin over the core; "
            f"valid: skin_min = {spec.skin_min * 1e3:g} mm or more (flatten the surface or shrink the core)"
        )
    blank = _core_blank(spec)
    holes = _insert_holes(spec)
    core = blank - holes if holes is not None else blank
    # cut the skin with the blank pushed slightly through the mount plane (no coplanar slivers)
    skin = outer - _core_blank(spec, below=1e-4)
    for name, part in (("outer", outer), ("skin", skin), ("core", core)):
        if part.status() != m3d.Error.NoError or part.is_empty():
            raise FingertipError(f"{name} solid of {spec.name!r} failed to build ({part.status()})")
    return FingertipSolid(spec, outer, skin, core, thickness)


def _stock(spec: FingertipSpec) -> m3d.Manifold:
    """The Allegro stock tip: cylinder R from z = -stock_length to 0 plus a hemisphere R at the
    origin, as one solid of revolution about the tip z axis (no internal faces)."""
    r, length = spec.stock_radius, spec.stock_length
    n = _segments(r, spec.resolution)
    arc = [(r * math.cos(t), r * math.sin(t)) for t in np.linspace(0.0, 0.5 * math.pi, n // 4 + 1)[:-1]]
    profile = [(0.0, -length), (r, -length)] if length > 0 else [(0.0, 0.0)]
    profile += arc + [(0.0, r)]
    return m3d.Manifold.revolve(m3d.CrossSection([profile]), n)

"""The designed contact patch of a fingertip and the regions of its surface (tip frame, m).

The *designed patch* is the part of the outer surface that follows the spec's biconic (kx, ky): the
palmar face of the envelope inside its edge and tip fillets. Everything else is fillet or envelope
wall: the distal *end* (tip fillet and end face), the lateral *sides* (edge fillets and side walls)
and the *back* (dorsal wall and mount edge). Every region is a box in the tip frame, so a contact
point measured in the simulator (tip frame) is classified by position alone.

The stock tip has no designed patch; its "patch" is the cap of its hemisphere in the directions (seen
from the tip-frame origin, its centre) in which a cast tip of the shared envelope touches its patch when
the object's surface is :data:`REFERENCE_DISTANCE` from that origin (the stock radius plus the can's):
pitch (toward +z) and yaw (toward +y) within the angles of the face rectangle at that distance. Beyond the
pitch window distally is the end, beyond the yaw window the sides, proximally of it or behind the palmar
half the back (where a cast tip meets its mount edge). So
landing compares like with like across every fingertip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import FingertipSpec
from .surface import biconic_sag

#: Region names, in the order of :func:`classify`'s codes.
REGIONS = ("patch", "end", "side", "back")


@dataclass(frozen=True)
class DesignedPatch:
    """The designed patch of ``spec`` (tip frame, m): ``centre`` (the nominal contact point),
    ``normal`` (Z_c), ``x_axis`` (X_c, rolling) and ``y_axis`` (Y_c, off-axis); its extent as the
    tip-frame rectangle ``y_range`` x ``z_range`` of the palmar face, and ``depth`` (m): the
    largest sag of the surface below the palmar plane over that rectangle (negative for concave)."""

    centre: np.ndarray
    normal: np.ndarray
    x_axis: np.ndarray
    y_axis: np.ndarray
    y_range: tuple[float, float]
    z_range: tuple[float, float]
    depth: float
    palmar_x: float
    stock: bool = False

    def extent(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Patch extent along X_c and Y_c as (min, max) offsets (m) from the centre."""
        corners = np.array([[self.palmar_x, y, z] for y in self.y_range for z in self.z_range]) - self.centre
        u, v = corners @ self.x_axis, corners @ self.y_axis
        return (float(u.min()), float(u.max())), (float(v.min()), float(v.max()))

    def to_dict(self) -> dict:
        """JSON-ready description (SI, tip frame)."""
        (u0, u1), (v0, v1) = self.extent()
        return {
            "frame": "tip",
            "centre": self.centre,
            "normal": self.normal,
            "x_axis": self.x_axis,
            "y_axis": self.y_axis,
            "y_range": list(self.y_range),
            "z_range": list(self.z_range),
            "extent_x": [u0, u1],
            "extent_y": [v0, v1],
            "depth": self.depth,
            "regions": "patch: |y| and z inside the face rectangle, x >= palmar_x - depth - 1.5 mm; "
            "end: z beyond the face rectangle distally; side: |y| beyond it; back: the rest",
        }


#: Tolerance (m) below the patch surface within which a contact point still counts as on the patch
#: (contact points lie halfway through the penetration; silicone-like contacts penetrate < 1 mm).
DEPTH_TOL = 0.0015
#: Stock-tip footprint: the cast presets' face rectangle (m, the default envelope's) seen from
#: REFERENCE_DISTANCE (m).
_CAST = FingertipSpec()
_STOCK_Y = _CAST.width / 2 - _CAST.edge_fillet
_STOCK_Z = (_CAST.mount_z, _CAST.distal_z - _CAST.tip_fillet)
REFERENCE_DISTANCE = 0.012 + 0.028


def designed_patch(spec: FingertipSpec) -> DesignedPatch:
    """The designed patch of ``spec`` (see the module docstring)."""
    R = spec.mapping.tip_R_contact()
    if spec.kind == "stock":
        r = spec.stock_radius
        return DesignedPatch(
            np.array([r, 0.0, 0.0]),
            R[:, 2].copy(),
            R[:, 0].copy(),
            R[:, 1].copy(),
            (-_STOCK_Y, _STOCK_Y),
            _STOCK_Z,
            r,
            r,
            stock=True,
        )
    y_half = spec.width / 2 - spec.edge_fillet
    z_range = (spec.mount_z, spec.distal_z - spec.tip_fillet)
    ys, zs = np.linspace(-y_half, y_half, 9), np.linspace(*z_range, 9)
    pts = np.array([[spec.palmar_x, y, z] for y in ys for z in zs]) - spec.contact_point()
    sag = biconic_sag(spec.kx, spec.ky, pts @ R[:, 0], pts @ R[:, 1])
    return DesignedPatch(
        spec.contact_point(),
        R[:, 2].copy(),
        R[:, 0].copy(),
        R[:, 1].copy(),
        (-y_half, y_half),
        z_range,
        float(sag.max() - min(sag.min(), 0.0)),
        spec.palmar_x,
    )


def classify(patch: DesignedPatch, points_tip: np.ndarray) -> np.ndarray:
    """Region code per point (n,) for contact points (n, 3) in the tip frame (m): 0 patch, 1 end,
    2 side, 3 back (see :data:`REGIONS`). Points are assumed to lie on (or within ~1 mm of) the
    fingertip surface."""
    p = np.asarray(points_tip, dtype=float).reshape(-1, 3)
    if patch.stock:
        return _classify_stock(patch, p)
    y_lo, y_hi = patch.y_range
    z_lo, z_hi = patch.z_range
    end = p[:, 2] > z_hi
    side = ~end & ((p[:, 1] < y_lo) | (p[:, 1] > y_hi))
    face = ~end & ~side & (p[:, 0] >= patch.palmar_x - patch.depth - DEPTH_TOL) & (p[:, 2] >= z_lo - DEPTH_TOL)
    code = np.full(len(p), 3, dtype=np.int64)
    code[face] = 0
    code[end] = 1
    code[side] = 2
    return code


def _classify_stock(patch: DesignedPatch, p: np.ndarray) -> np.ndarray:
    """Stock regions by direction from the tip-frame origin (see the module docstring)."""
    d = REFERENCE_DISTANCE
    pitch = np.arctan2(p[:, 2], np.maximum(p[:, 0], 1e-12))
    yaw = np.arctan2(p[:, 1], np.maximum(p[:, 0], 1e-12))
    back = (p[:, 0] <= 0.0) | (pitch < np.arctan2(patch.z_range[0], d))  # behind, or toward the mount
    end = ~back & (pitch > np.arctan2(patch.z_range[1], d))
    side = ~back & ~end & ((yaw < np.arctan2(patch.y_range[0], d)) | (yaw > np.arctan2(patch.y_range[1], d)))
    code = np.zeros(len(p), dtype=np.int64)
    code[end] = 1
    code[side] = 2
    code[back] = 3
    return code


def patch_region_points(spec: FingertipSpec, mesh, max_edge: float = 0.0006) -> np.ndarray:
    """Points (n, 3) of the outer surface ``mesh`` (a trimesh in the tip frame, m) that :func:`classify` puts on
    ``spec``'s own patch (the cast tips' designed patch, the stock tip's cap that its patch fraction counts),
    after subdividing the mesh to edges of at most ``max_edge`` (m) so that the region is densely sampled."""
    if len(mesh.vertices) < 20000:
        mesh = mesh.subdivide_to_size(max_edge=max_edge, max_iter=6)
    v = np.asarray(mesh.vertices, float)
    return v[classify(designed_patch(spec), v) == 0]

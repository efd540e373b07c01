"""Trapped-air test of a casting void in its pour orientation (+z up, tip frame, m).

The void is voxelized from horizontal slices. Liquid fills from the bottom; air in a voxel p at
height z escapes exactly when p connects, through void voxels at heights >= z, to an opening (the
top void voxel under the sprue or a vent). Otherwise the rising liquid seals it off: a pocket.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d as m3d
import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class AirResult:
    """Result of :func:`trapped_air`: voxel pitch (m), counts and the trapped pockets' top points (m)."""

    pitch: float
    void_voxels: int
    trapped_voxels: int
    pockets: tuple[tuple[float, float, float], ...]  # highest voxel centre of each trapped pocket

    @property
    def ok(self) -> bool:
        return self.trapped_voxels == 0

    def to_dict(self) -> dict:
        return {
            "pitch": self.pitch,
            "void_voxels": self.void_voxels,
            "trapped_voxels": self.trapped_voxels,
            "trapped_volume": self.trapped_voxels * self.pitch**3,
            "pockets": [list(p) for p in self.pockets],
        }


def voxelize(solid: m3d.Manifold, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Occupancy grid (nx, ny, nz) of voxel centres inside ``solid`` and the centre coordinates (m).

    One vertical ray per (x, y) column; its entry/exit hits (sign of the hit normal) bound the
    inside intervals. The grid is offset by a tiny amount so no column runs along a face
    and no layer of centres lies in a horizontal face."""
    b = solid.bounding_box()
    lo, hi = np.array(b[:3]), np.array(b[3:])
    n = np.maximum(1, np.ceil((hi - lo) / pitch).astype(int))
    start = 0.5 * (lo + hi) - 0.5 * (n - 1) * pitch + np.array([1.37e-7, 2.11e-7, -3.07e-7])
    xs, ys, zs = (start[i] + pitch * np.arange(n[i]) for i in range(3))
    occ = np.zeros((len(xs), len(ys), len(zs)), dtype=bool)
    z_lo, z_hi = lo[2] - pitch, hi[2] + pitch
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            hits = solid.ray_cast([float(x), float(y), z_lo], [float(x), float(y), z_hi])
            if not hits:
                continue
            depth, entering = 0, None
            for h in hits:
                z = float(h.position[2])
                if h.normal[2] < 0:  # entering the solid going up
                    if depth == 0:
                        entering = z
                    depth += 1
                elif depth > 0:
                    depth -= 1
                    if depth == 0:
                        occ[i, j, (zs > entering) & (zs < z)] = True
    return occ, xs, ys, zs


def trapped_air(void: m3d.Manifold, openings: list[tuple[float, float, float]], pitch: float) -> AirResult:
    """Flood test of ``void`` (m) with ``openings`` = (x, y, radius) of vertical channels leaving
    its ceiling (sprue, vents). Returns the trapped voxels and one top point per pocket."""
    occ, xs, ys, zs = voxelize(void, pitch)
    nx, ny, nz = occ.shape
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    opening = np.zeros_like(occ)
    col_top = np.where(occ.any(axis=2), nz - 1 - np.argmax(occ[:, :, ::-1], axis=2), -1)
    for x, y, r in openings:
        disk = (gx - x) ** 2 + (gy - y) ** 2 <= r * r
        disk[int(np.argmin(np.abs(xs - x))), int(np.argmin(np.abs(ys - y)))] = True
        for i, j in zip(*np.nonzero(disk & (col_top >= 0))):
            opening[i, j, col_top[i, j]] = True
    escaped = np.zeros_like(occ)
    struct = ndimage.generate_binary_structure(3, 1)
    for k in range(nz - 1, -1, -1):
        region = occ[:, :, k:]
        labels, _ = ndimage.label(region, structure=struct)
        good = np.unique(labels[opening[:, :, k:]])
        layer = labels[:, :, 0]
        escaped[:, :, k] = np.isin(layer, good[good > 0]) & occ[:, :, k]
    trapped = occ & ~escaped
    pockets = []
    if trapped.any():
        lab, n = ndimage.label(trapped, structure=struct)
        for c in range(1, n + 1):
            ii, jj, kk = np.nonzero(lab == c)
            top = int(np.argmax(kk))
            pockets.append((float(xs[ii[top]]), float(ys[jj[top]]), float(zs[kk[top]])))
    pockets.sort(key=lambda p: (-p[2], p[0], p[1]))
    return AirResult(float(pitch), int(occ.sum()), int(trapped.sum()), tuple(pockets))

"""Parting plane x = x_p and the demolding checks (tip frame, m).

The two cavity halves split the mold block on a plane x = const: the palmar half (``cavity_a``)
is pulled along +x, the dorsal half (``cavity_b``) along -x. Both release without undercut
exactly when every line parallel to x that meets the fingertip also crosses the plane, i.e.
when the fingertip's cross-section at x_p equals its projection on the y-z plane (the widest
section). The plane is put in the middle of the range of such x.
"""

from __future__ import annotations

import manifold3d as m3d
import numpy as np

from .errors import MoldError
from .geometry import X_TO_Z

#: Largest projected undercut area (m^2) accepted as numerical noise (1e-3 mm^2).
UNDERCUT_TOL = 1e-9
#: Largest normal component against the pull direction accepted on a cavity face (sin 0.5 deg).
NORMAL_TOL = 0.0088
SCAN_STEP = 0.00025


def undercut_areas(outer: m3d.Manifold, xs: np.ndarray) -> np.ndarray:
    """Projected undercut (m^2) of a split at each x: projection area minus section area."""
    rot = outer.transform(X_TO_Z)
    proj = rot.project().area()
    return np.array([proj - rot.slice(float(x)).area() for x in xs])


def choose_parting_x(name: str, outer: m3d.Manifold) -> tuple[float, tuple[float, float]]:
    """The parting plane x_p (m) and the range of undercut-free planes; MoldError if none."""
    lo, hi = outer.bounding_box()[0], outer.bounding_box()[3]
    n = max(8, int(np.ceil((hi - lo) / SCAN_STEP)))
    xs = lo + (hi - lo) * (np.arange(1, n) / n)
    deficit = undercut_areas(outer, xs)
    ok = deficit <= UNDERCUT_TOL
    if not ok.any():
        best = float(deficit.min())
        raise MoldError(
            f"design {name!r} cannot be demolded with two halves: every parting plane x = const leaves an "
            f"undercut of at least {best * 1e6:.2f} mm^2 (projected); valid: a shape whose widest section "
            f"spans its y-z outline (flatten kx/ky or reduce tip_fillet/edge_fillet)"
        )
    # Longest run of undercut-free planes; its middle is the parting plane.
    idx = np.flatnonzero(ok)
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    run = max(runs, key=len)
    a, b = float(xs[run[0]]), float(xs[run[-1]])
    x_p = round(0.5 * (a + b), 5)  # 0.01 mm grid: readable and stable
    return x_p, (a, b)


def face_normal_check(mesh_verts: np.ndarray, tris: np.ndarray, pull: np.ndarray) -> float:
    """Largest component along ``pull`` of the unit normals of the given cavity triangles.

    The normals point out of the mold part (into the cavity); a positive component means the
    part would have to move through the casting to release: an undercut."""
    v = mesh_verts[tris]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    area2 = np.linalg.norm(n, axis=1)
    keep = area2 > 1e-14  # ignore degenerate slivers (< 5e-3 mm^2)
    if not keep.any():
        return -1.0
    n = n[keep] / area2[keep, None]
    return float((n @ pull).max())


def contact_patch_clearance(outer_verts: np.ndarray, contact: np.ndarray, radius: float, x_p: float) -> float:
    """Smallest x - x_p (m) over the outer-surface vertices within ``radius`` of the contact point:
    positive means the parting line stays off the nominal contact patch."""
    d = np.linalg.norm(outer_verts - contact, axis=1)
    near = outer_verts[d <= max(radius, 1e-9)]
    if len(near) == 0:
        near = outer_verts[[int(np.argmin(d))]]
    return float(near[:, 0].min() - x_p)

"""The contact patch measured from a simulated contact set: area, semi-axes and line length.

A flex contact set is a cloud of contact points (one per colliding surface element) with normal forces. From
it, in the contact plane (X_c, Y_c; m, N):

- **area**: the area of the convex hull of the points that carry force (m^2). The points sit on the mesh, so the
  hull lies up to one vertex spacing inside the true patch edge: a lower bound, resolved to the spacing.
- **semi-axes** from the force-weighted second moments about the force centroid, scaled by the moment of the
  Hertz pressure of the same kind: an elliptical Hertz patch p ~ sqrt(1 - x^2/a^2 - y^2/b^2) has
  <x^2> = a^2 / 5, so a = sqrt(5 <x^2>); a line contact's cross-section p ~ sqrt(1 - x^2/b^2) has
  <x^2> = b^2 / 4, so b = 2 sqrt(<x^2>).
- **line length** (line contacts, along the line): the extent of the force-carrying points along it (m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

#: Points carrying less than this fraction of the largest normal force are not part of the patch.
FORCE_FLOOR = 0.01


@dataclass(frozen=True)
class MeasuredPatch:
    """A patch measured from contacts (contact plane, m, m^2, N): ``n`` points, total normal ``force``, hull
    ``area``, moment-based semi-axes ``a_x``, ``a_y`` (along X_c, Y_c), ``extent_x``, ``extent_y`` (ptp of the
    points), and for a line contact ``line_length`` along its line axis (None otherwise)."""

    n: int
    force: float
    area: float
    a_x: float
    a_y: float
    extent_x: float
    extent_y: float
    line_length: float | None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def measure(points: np.ndarray, forces: np.ndarray, kind: str = "point", line_axis: int = 1) -> MeasuredPatch | None:
    """Measure the patch of contact ``points`` (n, 2: X_c, Y_c in m) with normal ``forces`` (n, N). ``kind``:
    ``point`` (elliptical Hertz scaling on both axes) or ``line`` (the line along ``line_axis``, 0 = X_c,
    1 = Y_c: the cross axis by the 2-D Hertz scaling, the line axis reported as its extent). None: no force."""
    p = np.asarray(points, float).reshape(-1, 2)
    f = np.asarray(forces, float).reshape(-1)
    if not len(f) or f.max() <= 0:
        return None
    keep = f >= FORCE_FLOOR * f.max()
    p, f = p[keep], f[keep]
    w = f / f.sum()
    mu = w @ p
    var = w @ (p - mu) ** 2
    ext = np.ptp(p, axis=0) if len(p) else np.zeros(2)
    try:
        area = float(ConvexHull(p).volume) if len(p) >= 3 else 0.0
    except QhullError:  # collinear points: no 2-D hull
        area = 0.0
    if kind == "line":
        cross = 1 - line_axis
        semi = [0.0, 0.0]
        semi[cross] = 2.0 * float(np.sqrt(var[cross]))
        semi[line_axis] = 0.5 * float(ext[line_axis])
        length = float(ext[line_axis])
    else:
        semi = [float(np.sqrt(5.0 * v)) for v in var]
        length = None
    return MeasuredPatch(int(len(p)), float(f.sum()), area, semi[0], semi[1], float(ext[0]), float(ext[1]), length)

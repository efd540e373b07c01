"""Measure the contact-surface curvature back from a generated mesh."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from .errors import FingertipError
from .spec import FingertipSpec
from .surface import contact_coords


@dataclass(frozen=True)
class MeasuredCurvature:
    """Principal curvatures (1/m) along X_c and Y_c fitted on mesh vertices near the contact point."""

    kx: float
    ky: float
    twist: float  # mixed term d^2h/(du dv) (1/m); ~0 when the principal axes are X_c, Y_c
    radius: float  # fit radius around the contact point (m)
    points: int
    rms_residual: float  # m

    def to_dict(self) -> dict:
        return {
            "kx": self.kx,
            "ky": self.ky,
            "twist": self.twist,
            "radius": self.radius,
            "points": self.points,
            "rms_residual": self.rms_residual,
        }


def fit_curvature(spec: FingertipSpec, outer: trimesh.Trimesh, radius: float | None = None) -> MeasuredCurvature:
    """Fit h = a + b u + c v + (A u^2 + 2 B u v + C v^2)/2 to outer-surface vertices within
    ``radius`` (m, in the tangent plane; default min(4 mm, 0.2/max|k|)) of the nominal contact point, in contact
    coordinates (u along X_c, v along Y_c, h along Z_c toward the object). Curvature is positive for a
    convex surface: kx = -A, ky = -C. For the stock tip only the hemisphere (z >= 0) is used."""
    if radius is None:  # small enough that the quartic term of the sag biases the fit < 1 %
        radius = min(0.004, 0.2 / max(abs(spec.kx), abs(spec.ky), 1e-9))
    uvh = contact_coords(spec, outer.vertices)
    near = (uvh[:, 0] ** 2 + uvh[:, 1] ** 2 <= radius**2) & (uvh[:, 2] > -radius)
    if spec.kind == "stock":
        near &= outer.vertices[:, 2] >= -1e-9
    u, v, h = uvh[near].T
    if len(u) < 6:
        raise FingertipError(
            f"mesh has only {len(u)} vertices within {radius * 1e3:g} mm of the contact point; "
            "valid: at least 6 (a finer resolution)"
        )
    X = np.column_stack([np.ones_like(u), u, v, 0.5 * u * u, u * v, 0.5 * v * v])
    coef, *_ = np.linalg.lstsq(X, h, rcond=None)
    rms = float(np.sqrt(np.mean((X @ coef - h) ** 2)))
    return MeasuredCurvature(
        kx=float(-coef[3]),
        ky=float(-coef[5]),
        twist=float(-coef[4]),
        radius=radius,
        points=int(len(u)),
        rms_residual=rms,
    )

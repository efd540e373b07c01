"""The contact surface: a biconic of principal curvatures (kx, ky) along the contact frame axes."""

from __future__ import annotations

import numpy as np

from .spec import FingertipSpec


def contact_coords(spec: FingertipSpec, p_tip: np.ndarray) -> np.ndarray:
    """Points (n, 3) in the tip frame (m) -> contact-frame coordinates (u, v, h) (m) about the
    nominal contact point: u along X_c, v along Y_c, h along Z_c (toward the object)."""
    R = spec.mapping.tip_R_contact()
    return (np.asarray(p_tip, dtype=float) - spec.contact_point()) @ R


def biconic_sag(kx: float, ky: float, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Depth (m) of the biconic surface below its tangent plane at (u, v) (m), for curvatures
    kx, ky (1/m): s = (kx u^2 + ky v^2) / (1 + sqrt(1 - kx^2 u^2 - ky^2 v^2)).

    Exactly a sphere for kx = ky, a circular cylinder when one is zero, and a plane for both
    zero; negative curvature gives negative sag (concave). Arguments outside the single-valued
    region are clipped (the spec validation keeps the envelope inside it)."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    arg = np.clip(1.0 - (kx * u) ** 2 - (ky * v) ** 2, 0.0, None)
    return (kx * u * u + ky * v * v) / (1.0 + np.sqrt(arg))

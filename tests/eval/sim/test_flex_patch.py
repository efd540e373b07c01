"""The patch measurement of eval.sim.contact_patch on known pressure distributions."""

import math

import numpy as np

from eval.sim import contact_patch


def _grid(h: float, half: float) -> np.ndarray:
    g = np.arange(-half, half + h / 2, h)
    X, Y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel()])


def test_elliptical_hertz_patch_is_recovered():
    a, b, h = 0.003, 0.002, 0.0001
    p = _grid(h, 0.004)
    q = 1.0 - (p[:, 0] / a) ** 2 - (p[:, 1] / b) ** 2
    f = np.sqrt(np.clip(q, 0.0, None)) * h * h  # Hertz pressure x cell area
    m = contact_patch.measure(p, f, "point")
    assert m is not None
    assert abs(m.a_x - a) / a < 0.02 and abs(m.a_y - b) / b < 0.02
    assert abs(m.area - math.pi * a * b) / (math.pi * a * b) < 0.08  # hull of grid points: inside by < h
    assert m.area < math.pi * a * b


def test_line_contact_cross_width_and_length():
    b, half_len, h = 0.001, 0.01, 0.00005
    xs = np.arange(-0.002, 0.002 + h / 2, h)
    ys = np.arange(-half_len, half_len + 1e-9, 0.001)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    p = np.column_stack([X.ravel(), Y.ravel()])
    f = np.sqrt(np.clip(1.0 - (p[:, 0] / b) ** 2, 0.0, None))
    m = contact_patch.measure(p, f, "line", line_axis=1)
    assert abs(m.a_x - b) / b < 0.02
    assert abs(m.line_length - 2 * half_len) < 1e-9


def test_shift_invariant_and_force_floor():
    p = _grid(0.0002, 0.002)
    f = np.exp(-(p**2).sum(1) / 1e-6)
    base = contact_patch.measure(p, f)
    moved = contact_patch.measure(p + [0.01, -0.02], f)
    assert abs(base.a_x - moved.a_x) < 1e-12 and abs(base.area - moved.area) < 1e-12
    assert contact_patch.measure(p, np.zeros(len(p))) is None
    one = contact_patch.measure(np.zeros((1, 2)), np.ones(1))
    assert one.n == 1 and one.area == 0.0 and one.a_x == 0.0

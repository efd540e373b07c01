"""Contact-geometry prior: the paper's mobility table, arc length, Hertz patches."""

import math

import numpy as np
import pytest

import fingertips as ft
from fingertips import analysis

# Paper, appendix table "Relative curvature and rolling mobility of four morphologies on a cylindrical object".
PAPER = {
    "flat": ("kappa_o", "0", "moderate", "zero"),
    "sphere": ("kappa_o+kappa_f", "kappa_f", "high", "nonzero"),
    "aligned": ("kappa_o+kappa_f", "0", "high", "zero"),
    "orth": ("kappa_o", "kappa_f", "moderate", "nonzero"),
}


@pytest.mark.parametrize("name", list(PAPER))
def test_mobility_table_for_a_cylinder(name):
    r = 0.028
    cyl = analysis.ObjectSurface.named("cylinder", r)
    res = analysis.analyze(ft.preset(name), cyl)
    ko, kf = 1 / r, 25.0
    sym = {"kappa_o": ko, "kappa_o+kappa_f": ko + kf, "kappa_f": kf, "0": 0.0}
    x_rel, y_rel, x_mob, y_mob = PAPER[name]
    assert res.K[0, 0] == pytest.approx(sym[x_rel])
    assert res.K[1, 1] == pytest.approx(sym[y_rel])
    assert (res.mobility_x, res.mobility_y) == (x_mob, y_mob)
    np.testing.assert_allclose(res.K, res.K_o + res.K_f)


def test_arc_length_per_turn_is_smaller_on_the_aligned_tip():
    cyl = analysis.ObjectSurface.named("cylinder", 0.028)
    flat = analysis.analyze(ft.preset("flat"), cyl)
    aligned = analysis.analyze(ft.preset("aligned"), cyl)
    assert flat.arc_per_turn == pytest.approx(2 * math.pi * 0.028)
    assert aligned.arc_per_turn == pytest.approx(2 * math.pi / (1 / 0.028 + 25.0))
    assert aligned.arc_per_turn < flat.arc_per_turn
    assert aligned.turn_fraction == pytest.approx(aligned.arc_per_turn / aligned.usable_x)


def test_flat_on_flat_has_no_rolling_and_no_hertz_solution():
    res = analysis.analyze(ft.preset("flat"), analysis.ObjectSurface.named("cuboid"), load=1.0)
    assert (res.mobility_x, res.mobility_y) == ("zero", "zero")
    assert res.arc_per_turn is None and res.hertz.kind == "flat"


def test_hertz_point_contact_is_symmetric_and_scales_with_load():
    ball = analysis.ObjectSurface.named("sphere", 0.025)
    a1 = analysis.analyze(ft.preset("sphere"), ball, load=1.0).hertz
    a8 = analysis.analyze(ft.preset("sphere"), ball, load=8.0).hertz
    assert a1.kind == "point" and a1.a_x == pytest.approx(a1.a_y, rel=0.01)
    assert a8.a_x / a1.a_x == pytest.approx(2.0, rel=1e-6)  # a ~ P^(1/3)
    # classic Hertz sphere: a = (3 P R / (4 E*))^(1/3), R = 1/(1/0.04 + 1/0.025)
    e_star = 0.593e6 / (1 - 0.49**2)
    R = 1 / (25.0 + 40.0)
    assert a1.a_x == pytest.approx((3 * 1.0 * R / (4 * e_star)) ** (1 / 3), rel=0.02)


def test_aligned_on_cylinder_is_a_line_contact():
    cyl = analysis.ObjectSurface.named("cylinder", 0.028)
    patch = analysis.analyze(ft.preset("aligned"), cyl, load=1.0).hertz
    assert patch.kind == "line" and patch.a_x < patch.a_y


def test_concave_tip_reduces_mobility_words():
    cyl = analysis.ObjectSurface.named("cylinder", 0.028)
    assert analysis.analyze(ft.custom(-20.0, 0.0), cyl).mobility_x == "low"
    assert analysis.analyze(ft.custom(-40.0, 0.0), cyl).mobility_x == "conformal"


def test_bad_analysis_inputs():
    with pytest.raises(ft.FingertipError, match="object = 'cone'"):
        analysis.ObjectSurface.named("cone")
    with pytest.raises(ft.FingertipError, match="load"):
        analysis.analyze(ft.preset("flat"), analysis.ObjectSurface.named("cuboid"), load=-1.0)


def test_hertz_ellipse_limits():
    # nearly circular -> circular solution; strongly elliptical -> long axis along the flatter direction
    near = analysis.hertz(40.0, 40.0 * (1 + 1e-6), 1.0, 1e6, 0.49, 0.02, 0.02)
    circ = analysis.hertz(40.0, 40.0, 1.0, 1e6, 0.49, 0.02, 0.02)
    assert near.a_x == pytest.approx(circ.a_x, rel=1e-4)
    ell = analysis.hertz(10.0, 100.0, 1.0, 1e6, 0.49, 0.02, 0.02)
    assert ell.a_x > ell.a_y
    assert ell.pressure_max == pytest.approx(1.5 / (math.pi * ell.a_x * ell.a_y))

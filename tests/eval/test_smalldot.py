"""eval.smalldot: exact fused multiply-add, and numpy's (OpenBLAS's) bits for the episode loop's small products."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from eval.smalldot import clip, clip_unit, dot16, dot3, fma, matmul_k3, matmul_k3_by, matvec3, matvec3_by, openblas_core


def _exact_fma(a: float, b: float, c: float) -> float:
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def test_fma_rounds_once_like_exact_rationals():
    rng = np.random.default_rng(0)
    for _ in range(3000):
        a, b, c = (rng.normal(size=3) * 10.0 ** rng.integers(-12, 12, 3)).tolist()
        assert fma(a, b, c) == _exact_fma(a, b, c)
    # a case where one rounding and two differ: (1 + 2^-30)^2 - 1 keeps its 2^-60 term only when fused
    x = 1.0 + 2.0 ** -30
    assert fma(x, x, -1.0) == 2.0 ** -29 + 2.0 ** -60
    assert x * x - 1.0 == 2.0 ** -29


@pytest.mark.parametrize("a,b,c", [(1e-170, 1e-170, 1e-300), (1e-200, 1e-200, 0.0), (1e250, 1e50, -1e300),
                                   (3e-310, 2.0, 1e-309), (1e300, 1e300, 1.0)])
def test_fma_outside_the_fast_range(a, b, c):
    try:
        ref = _exact_fma(a, b, c)
    except OverflowError:
        ref = math.inf
    assert fma(a, b, c) == ref


def test_fma_special_values():
    assert math.isnan(fma(math.inf, 0.0, 1.0))
    assert fma(3.0, math.inf, 1.0) == math.inf
    assert math.isnan(fma(math.nan, 1.0, 1.0))
    assert fma(0.0, -1.0, -0.0) == 0.0 and math.copysign(1.0, fma(0.0, -1.0, -0.0)) == -1.0


def _rounded(x: Fraction) -> Fraction:
    return Fraction(float(x))


def _ref_dot3(x, y) -> float:  # the documented order, each fused step rounded once, in exact rationals
    x, y = [Fraction(v) for v in x], [Fraction(v) for v in y]
    s = _rounded(x[0] * y[0])
    s = _rounded(s + x[1] * y[1])
    return float(s + x[2] * y[2])


def _ref_row3(a, v) -> float:
    a, v = [Fraction(x) for x in a], [Fraction(x) for x in v]
    s = _rounded(a[1] * v[1])
    s = _rounded(s + a[0] * v[0])
    return float(s + a[2] * v[2])


def _ref_dot16(x, y) -> float:
    p = [float(Fraction(a) * Fraction(b)) for a, b in zip(x, y)]
    s = [((p[k] + p[4 + k]) + p[8 + k]) + p[12 + k] for k in range(4)]
    return (s[0] + s[2]) + (s[1] + s[3])


def test_the_products_follow_the_documented_order_exactly():
    rng = np.random.default_rng(1)
    for _ in range(300):
        x, y = rng.normal(size=3).tolist(), rng.normal(size=3).tolist()
        assert dot3(x, y) == _ref_dot3(x, y)
        a = rng.normal(size=(4, 3))
        a[rng.random((4, 3)) < 0.2] = 0.0
        rows = a.tolist()
        assert matvec3(rows, y) == [_ref_row3(r, y) for r in rows]
        m = a[:3].tolist()
        ref = [[_ref_dot3(r, [m[k][j] for k in range(3)]) for j in range(3)] for r in rows]
        assert matmul_k3(rows, m) == ref
        u, w = rng.normal(size=16).tolist(), rng.normal(size=16).tolist()
        assert dot16(u, w) == _ref_dot16(u, w)


def test_the_products_match_numpy():
    """Bit for bit on OpenBLAS's AVX-512 (SkylakeX) kernels, where tipcast's published numbers were computed; on
    other kernels numpy's own order differs, and the two agree to rounding."""
    rng = np.random.default_rng(2)
    exact = openblas_core() == "SkylakeX"

    def same(ours, theirs):
        ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
        if exact:
            assert ours.tolist() == theirs.tolist()
        else:
            np.testing.assert_allclose(ours, theirs, rtol=1e-14, atol=1e-14)

    for _ in range(500):
        x, y = rng.normal(size=3), rng.normal(size=3)
        same(dot3(x.tolist(), y.tolist()), x @ y)
        a = rng.normal(size=(3, 3))
        same(matvec3(a.tolist(), y.tolist()), a @ y)
        p = rng.normal(size=(4, 3)) * 20.0
        same(matvec3(p.tolist(), y.tolist()), p @ y)
        c = rng.normal(size=(int(rng.integers(1, 5)), 3))
        a[rng.random((3, 3)) < 0.3] = 0.0  # a zero factor's step is skipped
        same(matmul_k3(c.tolist(), a.tolist()), c @ a)
        u, w = rng.normal(size=16), rng.normal(size=16)
        same(dot16(u.tolist(), w.tolist()), u @ w)


def test_operands_outside_the_fast_range_take_the_exact_path():
    rows = [[1e-300, 2.0, 3.0], [0.0, 1.0, -1.0], [1e200, 1e-200, 7.0]]
    v = [1e-20, 4.0, 5.0]
    assert matvec3(rows, v) == [_ref_row3(r, v) for r in rows]
    assert dot3(rows[0], v) == _ref_dot3(rows[0], v)
    m = [[1.0, 0.0, 0.0], [0.0, 1e-300, 0.0], [0.0, 0.0, 1.0]]
    assert matmul_k3([[1.0, 2.0, 3.0]], m) == [[_ref_dot3([1.0, 2.0, 3.0], [m[k][j] for k in range(3)])
                                                 for j in range(3)]]
    assert math.isnan(matvec3([[1.0, 2.0, 3.0]], [math.nan, 1.0, 1.0])[0])  # NaN propagates
    assert math.isnan(matvec3([[0.0, 2.0, 3.0]], [math.inf, 1.0, 1.0])[0])  # 0 * inf is NaN, not a skipped step


def test_results_carry_no_negative_zero():
    assert math.copysign(1.0, dot3([-0.0, 0.0, 0.0], [1.0, 1.0, 1.0])) == 1.0
    assert math.copysign(1.0, dot16([-0.0] * 16, [1.0] * 16)) == 1.0
    assert math.copysign(1.0, matvec3([[-0.0, 0.0, -0.0]], [1.0, 1.0, 1.0])[0]) == 1.0


def test_the_kernel_family_is_known_here():
    core = openblas_core()
    assert core is None or (isinstance(core, str) and core)


def test_huge_and_non_finite_operands_give_the_hardware_results():
    big = 1.7e308
    assert fma(1e300, 1e8, big) == math.inf and fma(-1e300, 1e8, -big) == -math.inf
    assert dot3([big, 1e300, 0.0], [1.0, 1e10, 0.0]) == math.inf
    assert math.isnan(dot3([math.inf, 1.0, 1.0], [0.0, 1.0, 1.0]))
    assert matvec3([[1.0, big, 1.0]], [1.0, 2.0, 1.0]) == [math.inf]
    assert matvec3([[1.0, 2.0, 3.0]], [1.0, math.inf, 1.0]) == [math.inf]
    assert matmul_k3([[big, big, 1.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) == [[big, big, 1.0]]


def _bits(x) -> bytes:
    return np.asarray(x, float).tobytes()


_ODD = [0.0, -0.0, math.inf, -math.inf, math.nan, 1e-320, 1e-300, 1e305]  # zeros, non-finite, outside the fast range


def test_products_by_a_fixed_matrix_keep_the_bits_of_the_general_ones():
    """matmul_k3_by / matvec3_by precompute the constant side (splits, zeros, powers of two): same bits as
    matmul_k3 / matvec3 on ordinary, zero, odd and out-of-range operands, the constant side's included."""
    rng = np.random.default_rng(5)
    r_wh = [[2.0 ** -52, 0.0, 1.0 - 2.0 ** -52], [0.0, -(1.0 - 2.0 ** -51), 0.0], [1.0 - 2.0 ** -52, 0.0, 2.0 ** -52]]
    mats = [r_wh, [[0.5, 0.0, 2.0], [0.0, -1.0, 0.25], [3.0, 1e-300, 0.0]], [[0.0] * 3] * 3]
    for _ in range(40):
        m = rng.normal(size=(3, 3)) * 10.0 ** rng.integers(-6, 6, (3, 3))
        m[rng.random((3, 3)) < 0.2] = 0.0
        if rng.random() < 0.2:
            m[rng.integers(3), rng.integers(3)] = _ODD[rng.integers(len(_ODD))]
        mats.append(m.tolist())
    for m in mats:
        by_m, by_rows = matmul_k3_by(m), matvec3_by(m)
        for _ in range(60):
            rows = (rng.normal(size=(int(rng.integers(1, 5)), 3)) * 10.0 ** rng.integers(-6, 6, 3)).tolist()
            if rng.random() < 0.3:
                rows[0][rng.integers(3)] = _ODD[rng.integers(len(_ODD))]
            assert _bits(by_m(rows)) == _bits(matmul_k3(rows, m))
            assert _bits(by_rows(rows[0])) == _bits(matvec3(m, rows[0]))


def test_products_by_a_fixed_matrix_match_numpy():
    rng = np.random.default_rng(6)
    exact = openblas_core() == "SkylakeX"
    for _ in range(200):
        m, c, v = rng.normal(size=(3, 3)), rng.normal(size=(int(rng.integers(1, 5)), 3)), rng.normal(size=3)
        m[rng.random((3, 3)) < 0.3] = 0.0
        ours, theirs = (matmul_k3_by(m.tolist())(c.tolist()), matvec3_by(m.tolist())(v.tolist())), (c @ m, m @ v)
        for o, t in zip(ours, theirs):
            if exact:
                assert _bits(o) == _bits(t)
            else:
                np.testing.assert_allclose(o, t, rtol=1e-14, atol=1e-14)


def test_clip_is_numpys_clip_element_by_element():
    rng = np.random.default_rng(7)
    x = rng.normal(size=2000)
    x[::7], x[::11], x[::13], x[::17] = 0.0, -0.0, math.nan, math.inf
    low = np.where(rng.random(2000) < 0.3, 0.0, -0.5)
    high = np.where(rng.random(2000) < 0.3, 0.1, 0.5)
    assert _bits(clip(x.tolist(), low.tolist(), high.tolist())) == _bits(np.clip(x, low, high))
    assert clip([2.0, -2.0, 0.1], [-1.0] * 3, [1.0] * 3) == [1.0, -1.0, 0.1]
    # a tie takes the bound, numpy's choice for the sign of zero (numpy 2.4 here)
    assert [math.copysign(1.0, v) for v in clip([0.0, -0.0, 1.0], [-0.0, 0.0, -1.0], [1.0, 1.0, -0.0])] == [-1, 1, -1]


def test_clip_unit_is_numpys_clip_to_plus_minus_one():
    x = np.array([-3.0, -1.0, -0.5, -0.0, 0.0, 0.7, 1.0, 2.0, math.inf, -math.inf, math.nan])
    assert _bits(clip_unit(x.tolist())) == _bits(np.clip(x, -1.0, 1.0))

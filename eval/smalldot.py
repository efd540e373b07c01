"""Small dot products in Python floats, rounded exactly as numpy's ``@`` rounds them through OpenBLAS.

Why: the episode loop and the RL environment compute a handful of 3- and 16-element products per control step.
Through numpy these run in OpenBLAS's (and numpy's) AVX-512 / FMA kernels, and on Intel cores the 512-bit
instructions lower the clock for a while afterwards, so the ``mj_step`` that follows runs 10-15 % slower
(docs/rl.md, "Speed"). Python floats use scalar instructions only. To keep every result bit for bit what the
numpy expression gave (OpenBLAS 0.3 on an AVX-512 x86-64 core, the kernels tipcast's published numbers came
from), each function reproduces that kernel's order of operations and its fused multiply-adds, and the fused
multiply-add itself is exact (:func:`fma`). The tests check the bits against numpy and against exact rationals.

Vectors are sequences of floats (lists or tuples; ``ndarray.tolist()``); units are the caller's. The products carry
no negative zero (the kernels' accumulators start at +0).
"""
from __future__ import annotations

import math
from fractions import Fraction

_SPLIT = 134217729.0  # 2**27 + 1: Veltkamp's splitting constant for float64
# A nonzero operand with LO < |x| < HI splits without overflow, and the product of two such has an exactly
# representable rounding error (no underflow): the fast path of the fused multiply-add is then exact.
_LO, _HI = 2.0 ** -480, 2.0 ** 480
_fsum = math.fsum


def _split(x: float) -> tuple[float, float, float]:
    """(x, hi, lo): x = hi + lo exactly, hi and lo of at most 26 significant bits (Veltkamp); x must be zero or LO < |x| < HI."""
    t = _SPLIT * x
    hi = t - (t - x)
    return (x, hi, x - hi)


def _fma_split(a: tuple, b: tuple, c: float) -> float:
    """a * b + c, one rounding, for split operands (:func:`_split`) and a finite c: the product is p plus an
    exactly representable error term (Dekker), and fsum rounds the exact sum once."""
    x, xh, xl = a
    y, yh, yl = b
    p = x * y
    return _fsum((p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl, c))


def fma(a: float, b: float, c: float) -> float:
    """a * b + c with one rounding (IEEE fused multiply-add, ``math.fma`` of Python 3.13): Dekker's exact product
    and one correctly rounded sum (``math.fsum``); exact rationals outside that range; a * b + c for non-finite
    operands or a zero factor, where that is the fused result."""
    if _LO < abs(a) < _HI and _LO < abs(b) < _HI and abs(c) < math.inf:
        try:
            return _fma_split(_split(a), _split(b), c)
        except OverflowError:  # the exact sum is beyond the largest double (c near it): rounds to infinity
            return math.inf if c > 0 else -math.inf
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)) or a == 0.0 or b == 0.0:
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    try:
        return float(exact)
    except OverflowError:  # beyond the largest double: rounds to infinity
        return math.inf if exact > 0 else -math.inf


def dot3(x, y) -> float:
    """x . y of two 3-vectors as ``np.asarray(x) @ np.asarray(y)`` (OpenBLAS ddot, n < 16: from +0, each x_i y_i
    fused into the running sum)."""
    sx, sy = _split3(x), _split3(y)
    if sx is None or sy is None:
        return fma(x[2], y[2], fma(x[1], y[1], x[0] * y[0] + 0.0)) + 0.0
    return _fma_split(sx[2], sy[2], _fma_split(sx[1], sy[1], sx[0][0] * sy[0][0] + 0.0)) + 0.0


def _row3(a, v) -> float:  # OpenBLAS dgemv's 3-column tail: a1 v1, then a0 v0 and a2 v2 fused in
    return fma(a[2], v[2], fma(a[0], v[0], a[1] * v[1])) + 0.0


def _split3(v) -> list | None:
    """The splits (:func:`_split`) of a 3-vector's entries, or None if one is outside the fast range (then the
    exact general path runs); with every operand in range no sum can overflow either."""
    v0, v1, v2 = v
    lo, hi = _LO, _HI
    if not ((v0 == 0.0 or lo < abs(v0) < hi) and (v1 == 0.0 or lo < abs(v1) < hi)
            and (v2 == 0.0 or lo < abs(v2) < hi)):
        return None
    return [_split(v0), _split(v1), _split(v2)]


def _row3_split(a: list, v: list) -> float:
    """:func:`_row3` of split operands (:func:`_split3`)."""
    return _fma_split(a[2], v[2], _fma_split(a[0], v[0], a[1][0] * v[1][0])) + 0.0


def matvec3(rows, v) -> list[float]:
    """``A @ v`` for a matrix given by its rows (each of 3) and a 3-vector, as numpy computes it for a C-ordered
    A (OpenBLAS dgemv: per row a1 v1, then a0 v0 and a2 v2 fused in)."""
    sv = _split3(v)
    out = []
    for a in rows:
        sa = _split3(a) if sv is not None else None
        out.append(_row3(a, v) if sa is None else _row3_split(sa, sv))
    return out


def matmul_k3(rows, m) -> list[list[float]]:
    """``C @ M`` for C given by its rows (each of 3) and M a 3 x 3 nested list, as numpy computes it for C-ordered
    operands (OpenBLAS's small-matrix dgemm: per output from +0 a fused running sum over the inner index)."""
    m0, m1, m2 = m
    return [[fma(z, m2[j], fma(y, m1[j], x * m0[j] + 0.0)) + 0.0 for j in range(3)] for x, y, z in rows]


class FixedRows:
    """A constant matrix A (rows of 3), split once, for many ``A @ v`` (:func:`matvec3`'s bits, faster)."""

    def __init__(self, rows):
        self.rows = [[float(x) for x in r] for r in rows]
        split = [_split3(r) for r in self.rows]
        self._split = None if None in split else split

    def times(self, v) -> list[float]:
        """A @ v (3-vector v; one result per row)."""
        sv = _split3(v) if self._split is not None else None
        if sv is None:
            return matvec3(self.rows, v)
        return [_row3_split(a, sv) for a in self._split]


class FixedRight:
    """A constant 3 x 3 matrix M, split once, for many ``C @ M`` (:func:`matmul_k3`'s bits, faster). A zero entry
    of M contributes a zero product, which leaves a running sum unchanged: its step is skipped."""

    def __init__(self, m):
        self.m = [[float(x) for x in r] for r in m]
        cols = [_split3([r[j] for r in self.m]) for j in range(3)]
        # per column: its first entry, then the split nonzero entries of rows 1 and 2 with their row index
        self._cols = None if None in cols else [(c[0][0], [(k, c[k]) for k in (1, 2) if c[k][0] != 0.0])
                                                  for c in cols]

    def left_times(self, rows) -> list[list[float]]:
        """C @ M for C's rows (each of 3)."""
        out = []
        for r in rows:
            sr = _split3(r) if self._cols is not None else None
            if sr is None:
                out.append(matmul_k3([r], self.m)[0])
                continue
            x0 = sr[0][0]
            row = []
            for m0, steps in self._cols:  # matmul_k3's running sum, the zero steps skipped
                acc = x0 * m0 + 0.0
                for k, mk in steps:
                    acc = _fma_split(sr[k], mk, acc)
                row.append(acc + 0.0)
            out.append(row)
        return out


def openblas_core() -> str | None:
    """The OpenBLAS kernel family numpy runs on here ("SkylakeX", "Haswell", ...; None where it cannot be told).
    The functions above give numpy's bits on "SkylakeX"; on other kernels numpy rounds in another order."""
    import ctypes
    import glob
    import os

    import numpy as np

    for lib in sorted(glob.glob(os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs", "*openblas*"))):
        try:
            handle = ctypes.CDLL(lib)
        except OSError:
            continue
        for name in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
            f = getattr(handle, name, None)
            if f is not None:
                f.restype = ctypes.c_char_p
                return f().decode()
    return None


def sum16(p) -> float:
    """The sum of 16 products as OpenBLAS ddot's 16-element block adds them: four 4-lane accumulators holding one
    product each, added accumulator by accumulator, then lanes (0 + 2) + (1 + 3)."""
    s0 = ((p[0] + p[4]) + p[8]) + p[12]
    s1 = ((p[1] + p[5]) + p[9]) + p[13]
    s2 = ((p[2] + p[6]) + p[10]) + p[14]
    s3 = ((p[3] + p[7]) + p[11]) + p[15]
    return (s0 + s2) + (s1 + s3) + 0.0


def dot16(x, y) -> float:
    """x . y of two 16-vectors as numpy's ``@`` (:func:`sum16` of the products)."""
    return sum16([a * b for a, b in zip(x, y)])


__all__ = ["FixedRight", "FixedRows", "dot16", "dot3", "fma", "matmul_k3", "matvec3", "openblas_core", "sum16"]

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
# Nonzero operands with LO < |x| < HI split without overflow, and their product has an exactly representable
# rounding error (no underflow); a running sum below ACC stays finite: the fast path is then exact.
_LO, _HI, _ACC = 2.0 ** -480, 2.0 ** 480, 2.0 ** 1000
_fsum = math.fsum


def _fma_exact(a: float, b: float, c: float) -> float:
    """a * b + c, one rounding, by exact rationals (a * b + c for a zero factor or a non-finite operand)."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)) or a == 0.0 or b == 0.0:
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    try:
        return float(exact)
    except OverflowError:  # beyond the largest double: rounds to infinity
        return math.inf if exact > 0 else -math.inf


def _chain(acc: float, pairs) -> float:
    """acc, then acc = fma(a, b, acc) for each (a, b) of ``pairs`` in order: a fused running sum. Each step splits
    a and b exactly (Veltkamp), so a b = p + an exactly representable error (Dekker), and ``math.fsum`` rounds
    p + error + acc once; a zero factor leaves acc as it is (up to the sign of a zero sum). Operands outside
    the fast range take the exact rational path for the rest of the chain."""
    lo, hi = _LO, _HI
    fast = abs(acc) < _ACC  # also False for NaN and inf
    for a, b in pairs:
        if fast and (a == 0.0 or lo < abs(a) < hi) and (b == 0.0 or lo < abs(b) < hi):
            if a == 0.0 or b == 0.0:
                continue
            p = a * b
            t = _SPLIT * a
            ah = t - (t - a)
            al = a - ah
            t = _SPLIT * b
            bh = t - (t - b)
            bl = b - bh
            acc = _fsum((p, ((ah * bh - p) + ah * bl + al * bh) + al * bl, acc))
        else:
            fast = False
            acc = _fma_exact(a, b, acc)
    return acc


def fma(a: float, b: float, c: float) -> float:
    """a * b + c with one rounding (IEEE fused multiply-add, ``math.fma`` of Python 3.13)."""
    if abs(c) < _ACC and _LO < abs(a) < _HI and _LO < abs(b) < _HI:
        return _chain(c, ((a, b),))
    return _fma_exact(a, b, c)


def dot3(x, y) -> float:
    """x . y of two 3-vectors as ``np.asarray(x) @ np.asarray(y)`` (OpenBLAS ddot, n < 16: from +0, each x_i y_i
    fused into the running sum)."""
    return _chain(x[0] * y[0] + 0.0, ((x[1], y[1]), (x[2], y[2]))) + 0.0


def matvec3(rows, v) -> list[float]:
    """``A @ v`` for a matrix given by its rows (each of 3) and a 3-vector, as numpy computes it for a C-ordered
    A (OpenBLAS dgemv's 3-column tail: per row a1 v1, then a0 v0 and a2 v2 fused in)."""
    v0, v1, v2 = v
    return [_chain(a1 * v1, ((a0, v0), (a2, v2))) + 0.0 for a0, a1, a2 in rows]


def matmul_k3(rows, m) -> list[list[float]]:
    """``C @ M`` for C given by its rows (each of 3) and M a 3 x 3 nested list, as numpy computes it for C-ordered
    operands (OpenBLAS's small-matrix dgemm: per output from +0 a fused running sum over the inner index)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m
    return [[_chain(x * m00 + 0.0, ((y, m10), (z, m20))) + 0.0, _chain(x * m01 + 0.0, ((y, m11), (z, m21))) + 0.0,
             _chain(x * m02 + 0.0, ((y, m12), (z, m22))) + 0.0] for x, y, z in rows]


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


__all__ = ["dot16", "dot3", "fma", "matmul_k3", "matvec3", "openblas_core", "sum16"]

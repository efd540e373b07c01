"""Small dot products in Python floats, rounded exactly as numpy's ``@`` rounds them through OpenBLAS.

Why: the episode loop and the RL environment compute a handful of 3- and 16-element products per control step.
Through numpy these run in OpenBLAS's (and numpy's) AVX-512 / FMA kernels, and on Intel cores the 512-bit
instructions lower the clock for a while afterwards, so the ``mj_step`` that follows runs 10-15 % slower
(docs/rl.md, "Speed"). Python floats use scalar instructions only. To keep every result bit for bit what the
numpy expression gave (OpenBLAS 0.3 on an AVX-512 x86-64 core, the kernels tipcast's published numbers came
from), each function reproduces that kernel's order of operations and its fused multiply-adds, and the fused
multiply-add itself is exact (:func:`fma`). The tests check the bits against numpy and against exact rationals.

Where one side is constant (a frame rotation, a pseudo-inverse kept for an episode), :func:`matmul_k3_by` and
:func:`matvec3_by` work out its share of the fused multiply-adds once. :func:`clip` and :func:`clip_unit` are ``np.clip`` on lists.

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


def _split(a: float) -> tuple[float, float]:
    """Veltkamp's split a = hi + lo, each half with at most 26 significant bits (|a| < 2**996)."""
    t = _SPLIT * a
    hi = t - (t - a)
    return hi, a - hi


def _in_range(a: float) -> bool:
    return a == 0.0 or _LO < abs(a) < _HI  # False for NaN and inf


def matmul_k3_by(m):
    """The function ``rows -> matmul_k3(rows, m)`` for a fixed 3 x 3 ``m`` (nested lists), with m's Veltkamp
    splits, its zero entries and its powers of two worked out once: the same bits, a fraction of the work where
    ``m`` is constant (a frame rotation). Rows with an operand outside the fast range take :func:`matmul_k3`."""
    m = [[float(v) for v in row] for row in m]
    if not all(_in_range(v) for row in m for v in row):
        return lambda rows: matmul_k3(rows, m)
    # per output column j: m0j (the plain first product), then the fused terms (i, m_ij, hi, lo, exact) of the
    # nonzero m_ij; exact: a power of two, whose product is exact, so the fma is one rounded addition
    cols = [(m[0][j], tuple((i, m[i][j]) + _split(m[i][j]) + (abs(math.frexp(m[i][j])[0]) == 0.5,)
                            for i in (1, 2) if m[i][j] != 0.0)) for j in range(3)]
    need = [any(i == k and not exact for _, terms in cols for i, *_, exact in terms) for k in range(3)]
    fsum = _fsum

    def by_m(rows) -> list[list[float]]:
        out = []
        for row in rows:
            x, y, z = row
            if not (_in_range(x) and _in_range(y) and _in_range(z)):
                out.append(matmul_k3([row], m)[0])
                continue
            splits = (None, _split(y) if need[1] else None, _split(z) if need[2] else None)
            r = []
            for m0, terms in cols:
                acc = x * m0 + 0.0
                for i, b, bh, bl, exact in terms:
                    a = row[i]
                    if a == 0.0:
                        continue
                    p = a * b
                    if exact or acc == 0.0:  # fma(a, b, acc) = p + acc rounded once (from a zero acc: p)
                        acc = p + acc
                    else:  # a b = p + the exact error (Dekker), rounded once with acc
                        ah, al = splits[i]
                        acc = fsum((p, ((ah * bh - p) + ah * bl + al * bh) + al * bl, acc))
                r.append(acc + 0.0)
            out.append(r)
        return out

    return by_m


def matvec3_by(rows):
    """The function ``v -> matvec3(rows, v)`` for fixed ``rows`` (a 3-column matrix: a Jacobian's pseudo-inverse,
    constant over an episode), with their Veltkamp splits worked out once: the same bits. A vector with an
    operand outside the fast range takes :func:`matvec3`."""
    rows = [[float(a) for a in row] for row in rows]
    if not all(_in_range(a) for row in rows for a in row):
        return lambda v: matvec3(rows, v)
    pre = [(a1, a0, *_split(a0), a2, *_split(a2)) for a0, a1, a2 in rows]
    fsum = _fsum

    def by_rows(v) -> list[float]:
        v0, v1, v2 = v
        if not (_in_range(v0) and _in_range(v1) and _in_range(v2)):
            return matvec3(rows, v)
        v0h, v0l = _split(v0)
        v2h, v2l = _split(v2)
        out = []
        for a1, a0, a0h, a0l, a2, a2h, a2l in pre:
            acc = a1 * v1
            if a0 != 0.0 and v0 != 0.0:  # fma(a0, v0, acc), as in _chain; from a zero acc the product itself
                p = a0 * v0
                acc = fsum((p, ((a0h * v0h - p) + a0h * v0l + a0l * v0h) + a0l * v0l, acc)) if acc != 0.0 else p
            if a2 != 0.0 and v2 != 0.0:
                p = a2 * v2
                acc = fsum((p, ((a2h * v2h - p) + a2h * v2l + a2l * v2h) + a2l * v2l, acc)) if acc != 0.0 else p
            out.append(acc + 0.0)
        return out

    return by_rows


def clip(values, low, high) -> list[float]:
    """``np.clip(values, low, high)`` element by element in Python floats (sequences of equal length): the upper
    bound applied after the lower, a NaN kept, at a tie the bound (numpy's -0.0 / +0.0 choice)."""
    return [x if x < h or x != x else h  # then min(x, high)
            for v, lo, h in zip(values, low, high) for x in [v if v > lo or v != v else lo]]  # max(v, low) first


def clip_unit(values) -> list[float]:
    """``np.clip(values, -1.0, 1.0)`` element by element in Python floats (a NaN kept): an action's clip."""
    return [-1.0 if x < -1.0 else 1.0 if x > 1.0 else x for x in values]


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


__all__ = ["clip", "clip_unit", "dot16", "dot3", "fma", "matmul_k3", "matmul_k3_by", "matvec3", "matvec3_by", "openblas_core",
           "sum16"]

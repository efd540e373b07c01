"""Grasp quality of the paper's Eq. (1)-(3): q = lambda_min(G G^T) from fingertip contact positions.

G = [[I3 ... I3], [[r_1]x ... [r_K]x]] (6 x 3K), r_i = contact i relative to the object centre of mass, in the
hand frame F_h (m). With unit contact forces M = G G^T (6 x 6); its force block is K * I3.
"""

from __future__ import annotations

import numpy as np


def skew(r: np.ndarray) -> np.ndarray:
    """[r]x such that [r]x f = r x f."""
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def grasp_map(r: np.ndarray) -> np.ndarray:
    """G (6, 3K) from contact positions r (K, 3) relative to the object centre of mass (m, any one frame)."""
    r = np.asarray(r, float).reshape(-1, 3)
    k = len(r)
    g = np.zeros((6, 3 * k))
    for i, ri in enumerate(r):
        g[:3, 3 * i : 3 * i + 3] = np.eye(3)
        g[3:, 3 * i : 3 * i + 3] = skew(ri)
    return g


def grasp_gramian(r: np.ndarray) -> np.ndarray:
    """M = G G^T (6, 6), computed in closed form: [[K I, -[S]x], [[S]x, sum(|r|^2 I - r r^T)]] with S = sum r."""
    r = np.asarray(r, float).reshape(-1, 3)
    k = len(r)
    m = np.zeros((6, 6))
    if k == 0:
        return m
    s = skew(r.sum(axis=0))
    m[:3, :3] = k * np.eye(3)
    m[:3, 3:] = s.T
    m[3:, :3] = s
    m[3:, 3:] = np.sum(r * r) * np.eye(3) - r.T @ r
    return m


def grasp_quality(r: np.ndarray) -> float:
    """q = lambda_min(M) (m^2 units mixed with 1: the paper's unitless-force proxy); 0 for fewer than 1 contact."""
    r = np.asarray(r, float).reshape(-1, 3)
    if len(r) == 0:
        return 0.0
    return float(max(np.linalg.eigvalsh(grasp_gramian(r))[0], 0.0))


def grasp_quality_batch(r: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """q per sample from contact positions r (N, K, 3) relative to the object CoM (m, one frame per sample)
    and an in-contact mask (N, K); contacts with mask False are left out. Returns (N,)."""
    r = np.where(np.asarray(mask, bool)[..., None], np.nan_to_num(np.asarray(r, float)), 0.0)
    n = len(r)
    if n == 0:
        return np.zeros(0)
    k = np.asarray(mask, bool).sum(axis=1).astype(float)
    s = r.sum(axis=1)
    m = np.zeros((n, 6, 6))
    eye = np.eye(3)
    m[:, :3, :3] = k[:, None, None] * eye
    sk = np.zeros((n, 3, 3))
    sk[:, 0, 1], sk[:, 0, 2], sk[:, 1, 2] = -s[:, 2], s[:, 1], -s[:, 0]
    sk[:, 1, 0], sk[:, 2, 0], sk[:, 2, 1] = s[:, 2], -s[:, 1], s[:, 0]
    m[:, 3:, :3] = sk
    m[:, :3, 3:] = np.transpose(sk, (0, 2, 1))
    m[:, 3:, 3:] = np.einsum("nk,ij->nij", np.sum(r * r, axis=2), eye) - np.einsum("nki,nkj->nij", r, r)
    q = np.linalg.eigvalsh(m)[:, 0]
    q[k == 0] = 0.0
    return np.maximum(q, 0.0)

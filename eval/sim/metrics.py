"""Per-episode metrics exactly as the paper defines them (Appendix "Experimental Details").

Per episode: cumulative rotation about the task axis (integrated, not wrapped; turns), duration (s),
termination cause, time to the first full turn, off-axis drift (the largest tilt of the object's axis, its
final tilt and its axial slide along the task axis), mean grasp quality, contact migration per tip, and the
gated success (held >= 10 s and >= 0.15 turns in the commanded direction: an object rolled out backwards is
not a success). The metrics of a group of episodes (a cell
of a grid) are :func:`eval.experiment.aggregate.group_metrics`.
"""

from __future__ import annotations

import math

import numpy as np

from .frames import quat_to_mat_batch

TURN = 2.0 * math.pi
SUCCESS_HOLD_S = 10.0
SUCCESS_MIN_TURNS = 0.15
DURATION_CAP_S = 35.0
TERMINATIONS = ("timeout", "fell", "displaced", "unstable", "no_grasp", "skipped")


def rotation_increments(quats_w: np.ndarray, axis_w) -> tuple[np.ndarray, np.ndarray]:
    """Per-interval rotation about ``axis_w`` (rad, signed) and off-axis rotation magnitude (rad) between
    successive object orientations ``quats_w`` (N, 4; w x y z, in the frame of ``axis_w``). Two arrays of length N-1.

    The relative rotation q_now * conj(q_prev) (= R_now R_prev^T) as a rotation vector, projected on the axis.
    Exact as long as the object turns less than pi between samples (at 20 Hz: < 10 turns/s)."""
    n = np.asarray(axis_w, float)
    n = n / np.linalg.norm(n)
    q = np.asarray(quats_w, float).reshape(-1, 4)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    a, b = q[1:], q[:-1] * np.array([1.0, -1.0, -1.0, -1.0])  # q_now, conj(q_prev)
    w = a[:, 0] * b[:, 0] - np.sum(a[:, 1:] * b[:, 1:], axis=1)
    v = a[:, :1] * b[:, 1:] + b[:, :1] * a[:, 1:] + np.cross(a[:, 1:], b[:, 1:])
    sign = np.where(w < 0, -1.0, 1.0)[:, None]  # shortest rotation
    w, v = np.abs(w), v * sign
    s = np.linalg.norm(v, axis=1)
    ang = 2.0 * np.arctan2(s, w)
    scale = np.where(s > 1e-12, ang / np.maximum(s, 1e-300), 2.0)
    rv = v * scale[:, None]
    on = rv @ n
    off = np.linalg.norm(rv - on[:, None] * n, axis=1)
    return on, off


def cumulative_rotation(quats_w: np.ndarray, axis_w) -> np.ndarray:
    """Cumulative rotation about ``axis_w`` (turns), shape (N,), starting at 0 (integrated, never wrapped)."""
    on, _ = rotation_increments(quats_w, axis_w)
    return np.concatenate([[0.0], np.cumsum(on)]) / TURN


def time_to_first_turn(t: np.ndarray, cum_turns: np.ndarray) -> float | None:
    """First time (s) at which the cumulative rotation in the task direction reaches +1 turn; None if it never
    does (a full turn the wrong way does not count)."""
    hit = np.nonzero(np.asarray(cum_turns) >= 1.0)[0]
    return float(np.asarray(t)[hit[0]]) if len(hit) else None


def axis_drift(quats_w: np.ndarray, axis_w) -> float:
    """Largest angle (rad) between the object axis that started along ``axis_w`` and ``axis_w`` itself."""
    n = np.asarray(axis_w, float)
    n = n / np.linalg.norm(n)
    mats = quat_to_mat_batch(np.asarray(quats_w, float).reshape(-1, 4))
    a0 = mats[0].T @ n  # the axis in the object frame
    c = np.clip(np.einsum("nij,j,i->n", mats, a0, n), -1.0, 1.0)
    return float(np.arccos(c).max())


def axis_tilt_final(quats_w: np.ndarray, axis_w) -> float:
    """Angle (rad) between the object axis that started along ``axis_w`` and ``axis_w`` at the last sample."""
    n = np.asarray(axis_w, float)
    n = n / np.linalg.norm(n)
    mats = quat_to_mat_batch(np.asarray(quats_w, float).reshape(-1, 4)[[0, -1]])
    a0 = mats[0].T @ n
    return float(np.arccos(np.clip(n @ mats[1] @ a0, -1.0, 1.0)))


def axial_slide(pos: np.ndarray, axis_w) -> float:
    """Displacement (m) of the object along unit ``axis_w`` from the first to the last sample of ``pos`` (N, 3;
    the frame of ``axis_w``): the off-axis (Y_c) drift of an object whose axis lies along the task axis."""
    n = np.asarray(axis_w, float)
    n = n / np.linalg.norm(n)
    p = np.asarray(pos, float).reshape(-1, 3)
    return float((p[-1] - p[0]) @ n)


def contact_migration(points_tip: np.ndarray, window: int = 1) -> np.ndarray:
    """Path length (m) travelled by each tip's contact point on the tip surface (tip frame).

    ``points_tip`` (N, 4, 3), NaN where the tip does not touch. Samples are first averaged over blocks of
    ``window`` samples (ignoring NaN; the runner uses 0.5 s) so that contact-point flicker between hull features
    does not count as migration; the path sums the distances between successive blocks in which the tip touched."""
    p = np.asarray(points_tip, float)
    if p.ndim != 3 or len(p) < 2:
        return np.zeros(p.shape[1] if p.ndim == 3 else 4)
    w = max(1, int(window))
    nb = len(p) // w
    if nb < 2:
        return np.zeros(p.shape[1])
    blocks = p[: nb * w].reshape(nb, w, p.shape[1], 3)
    with np.errstate(invalid="ignore"):
        cnt = np.sum(np.isfinite(blocks[..., 0]), axis=1)
        mean = np.nansum(blocks, axis=1) / np.where(cnt > 0, cnt, 1)[..., None]
    mean[cnt == 0] = np.nan
    step = np.linalg.norm(np.diff(mean, axis=0), axis=2)  # NaN when either block lacks contact
    return np.nansum(step, axis=0)


def is_success(
    duration: float,
    rot_turns: float,
    termination: str = "",
    hold_s: float = SUCCESS_HOLD_S,
    min_turns: float = SUCCESS_MIN_TURNS,
) -> bool:
    """The paper's gated success: held for at least ``hold_s`` (s) and at least ``min_turns`` of rotation in the
    commanded direction (``rot_turns`` is signed: an object rolled out backwards is no success). An episode that
    went unstable in simulation is never a success."""
    return termination != "unstable" and duration >= hold_s - 1e-9 and rot_turns >= min_turns

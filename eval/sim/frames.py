"""Small rotation helpers (quaternions w, x, y, z; rotation matrices map child-frame vectors to parent frame)."""

from __future__ import annotations

import numpy as np

from hand_models.kinematics import quat_to_matrix as quat_to_mat  # noqa: F401  (one implementation)


def mat_to_quat(r) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of rotation matrix r."""
    r = np.asarray(r, float)
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` (rad) about unit ``axis``."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def rotvec(r) -> np.ndarray:
    """Rotation vector (axis * angle, rad, angle in [0, pi]) of rotation matrix r (log map)."""
    r = np.asarray(r, float)
    c = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    ang = np.arccos(c)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if ang < 1e-6:
        return 0.5 * v
    if ang > np.pi - 1e-4:  # near pi: axis from the symmetric part
        b = (r + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(b)))
        ax = b[:, i] / np.sqrt(max(b[i, i], 1e-12))
        if np.dot(ax, v) < 0:
            ax = -ax
        return ax * ang
    return v * (ang / (2.0 * np.sin(ang)))


def rotation_between(a, b) -> np.ndarray:
    """Smallest rotation matrix taking unit vector a onto unit vector b."""
    a = np.asarray(a, float) / np.linalg.norm(a)
    b = np.asarray(b, float) / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    if c < -1 + 1e-9:
        perp = np.cross(a, [1.0, 0, 0]) if abs(a[0]) < 0.9 else np.cross(a, [0, 1.0, 0])
        return axis_angle(perp, np.pi)
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def quat_to_mat_batch(q: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of quaternions q (N, 4; w x y z)."""
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        1,
    )


def rotvec_batch(r: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors of rotation matrices r (N, 3, 3)."""
    return np.array([rotvec(x) for x in r]) if len(r) else np.zeros((0, 3))


def quat_mul_batch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a * b of quaternion arrays (N, 4; w x y z)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    w = a[:, 0] * b[:, 0] - np.sum(a[:, 1:] * b[:, 1:], axis=1)
    v = a[:, :1] * b[:, 1:] + b[:, :1] * a[:, 1:] + np.cross(a[:, 1:], b[:, 1:])
    return np.concatenate([w[:, None], v], axis=1)

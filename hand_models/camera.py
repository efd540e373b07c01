"""Camera framing for offscreen renders (pure geometry; no GL). Frames and units: whatever frame the points are
given in (a body frame: the palm's F_h, a tip frame), metres.

A :class:`View` is a viewing direction and an image-up direction in that frame; :func:`frame_camera` turns it
into a camera pose in the same frame that frames a set of points for a vertical field of view. The pose is set
on a camera fixed to that body (:func:`set_camera`), so the camera moves with the body.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .errors import HandModelError


@dataclass(frozen=True)
class View:
    """``toward``: vector from the framed centre to the camera; ``up``: image-up hint (made orthogonal to
    ``toward``); ``margin``: the field of view used for framing is the camera's divided by it (-);
    ``fovy_deg``: vertical field of view (deg); ``label``: caption text."""

    name: str
    toward: tuple[float, float, float]
    up: tuple[float, float, float]
    margin: float = 1.25
    fovy_deg: float = 40.0
    label: str = ""

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Camera (right, up, back) unit axes in the view's frame (back points toward the camera)."""
        back = np.asarray(self.toward, float)
        back = back / np.linalg.norm(back)
        up = np.asarray(self.up, float)
        up = up - (up @ back) * back
        if np.linalg.norm(up) < 1e-6:
            raise HandModelError(f"view {self.name!r}: up is parallel to the viewing direction")
        up /= np.linalg.norm(up)
        return np.cross(up, back), up, back


def mat2quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (w x y z, w >= 0) of rotation matrix ``r``."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, dtype=float).reshape(9))
    return q if q[0] >= 0 else -q


def frame_camera(view: View, points: np.ndarray, aspect: float = 4 / 3) -> tuple[np.ndarray, np.ndarray, float]:
    """(camera position (3,), orientation quaternion (w x y z), distance to the framed centre (m)) in the points'
    frame, looking along -``view.toward`` at the centre of the points' extent in the image plane, as close as
    lets every point lie inside the field of view shrunk by ``view.margin`` (``aspect`` = width / height)."""
    p = np.asarray(points, float).reshape(-1, 3)
    right, up, back = view.axes()
    u, v, w = p @ right, p @ up, p @ back
    uc, vc, wc = 0.5 * (u.min() + u.max()), 0.5 * (v.min() + v.max()), 0.5 * (w.min() + w.max())
    tan_v = np.tan(np.radians(view.fovy_deg) / 2) / view.margin
    tan_u = tan_v * aspect
    # distance from the centre plane such that |u - uc| <= tan_u (dist - (w - wc)) for every point, same for v
    dist = float(np.max(np.maximum(np.abs(u - uc) / tan_u, np.abs(v - vc) / tan_v) + (w - wc)))
    dist = max(dist, float(np.max(w - wc)) + 0.01)  # never inside the framed points
    centre = uc * right + vc * up + wc * back
    # MuJoCo camera frame: x right, y up, looking along -z (z = back toward the camera)
    return centre + dist * back, mat2quat(np.column_stack([right, up, back])), dist


def geom_corners(model: mujoco.MjModel, data: mujoco.MjData, geom_ids) -> np.ndarray:
    """World positions (8 n, 3) of the corners of each geom's bounding box in its own frame (m)."""
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    out = []
    for g in geom_ids:
        c, h = model.geom_aabb[g][:3], model.geom_aabb[g][3:]
        local = c + signs * h
        out.append(data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T)
    return np.vstack(out) if out else np.zeros((0, 3))


def set_camera(model: mujoco.MjModel, cam_id: int, pos, quat, fovy_deg: float) -> mujoco.MjvCamera:
    """Pose camera ``cam_id`` in its body's frame and return an MjvCamera that renders through it."""
    model.cam_pos[cam_id] = pos
    model.cam_quat[cam_id] = quat
    model.cam_fovy[cam_id] = fovy_deg
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
    cam.fixedcamid = cam_id
    return cam


def px_per_m(height_px: int, fovy_deg: float, distance: float) -> float:
    """Image scale (px per m) at ``distance`` (m) in front of a camera with vertical field of view ``fovy_deg``."""
    return height_px / (2.0 * distance * np.tan(np.radians(fovy_deg) / 2))

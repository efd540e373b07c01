"""The canonical grasp: the hand and object poses every grasp-cache candidate is perturbed from (hand frame F_h).

The task turns the object about a hand-fixed axis that lies across the finger row (default: -y of F_h, perpendicular
to every finger's flexion plane; the grasp does not depend on the axis' sign). The object lies across the palm at
the knuckle line with its own axis along the task axis, and the fingertip *pads* (the palmar face of the tip, where
a cast fingertip carries its designed (kx, ky) surface) press it onto the palm: a "claw". Only an axis across the
flexion planes lets all four pads face a cylinder (the Allegro's three fingers flex in parallel planes 45 mm apart):
see docs/eval.md.

The hand pose is solved by inverse kinematics (:func:`claw_pose`, ``mujoco.minimize.least_squares``) from the
object's geometry alone: each pad point (the tip frame's palmar point (12 mm, 0, 0), the centre of every
fingertip's designed patch) is placed :data:`GAP` off the object surface with the pad normal along the inward
surface normal, at a contact azimuth about the task axis (:data:`AZIMUTH_DEG`) and a lateral position along it
(:data:`LATERAL`). A finger whose pad cannot face the object (a ball narrower than the finger row) is
retracted. The grasp's joint targets press every engaged pad :data:`SQUEEZE` into the object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hand_models.kinematics import FINGERS

from .episode import TASK_AXIS_H, GraspState
from .frames import mat_to_quat, quat_to_mat, rotation_between

#: Pad point in the tip frame (m): the palmar point at z = 0, the centre of the designed patch.
PAD_TIP = np.array([0.012, 0.0, 0.0])
#: Contact azimuth (deg) of each finger's pad about the task axis, from the palm normal toward the fingers (+z).
AZIMUTH_DEG = {"ff": -30.0, "mf": 0.0, "rf": 30.0, "th": 5.0}
AZIMUTH_WEIGHT = 3.0  # residual per rad of azimuth error (a 10 deg error weighs as a 1.5 deg misaligned pad)
#: Preferred pad position along the task axis (m) per finger (the fingers' own row positions).
LATERAL = {"ff": 0.04, "mf": 0.0, "rf": -0.04, "th": 0.02}
#: The object's front (its extent toward the fingers, +z of F_h) lies this far past the knuckle line (m), so the
#: fingers' proximal links rise in front of it.
FRONT_Z = 0.010
GAP = 0.0008  # m, pads start this far off the surface (no initial penetration)
SQUEEZE = 0.004  # m, grasp targets press each engaged pad this far into the object
#: A finger is engaged when its pad can face the object within these limits.
MAX_MISALIGN_DEG = 20.0
MAX_GAP_ERROR = 0.003  # m
RETRACT = 0.6  # rad of flexion removed from a retracted finger
PAD_SPACING = 0.028  # m, pad centres at least this far apart (a fingertip is 26.9 mm wide)
SOLVE_ORDER = (1, 0, 2, 3)  # mf, ff, rf, th
FLEXION = np.array([1, 2, 3, 5, 6, 7, 9, 10, 11, 14, 15])  # joints that close the hand (THE joint order)
#: IK search per finger: joint samples scored without collisions, the best few refined with collisions.
N_SAMPLES = 600
N_STARTS = 4


def task_frame(task_axis_h) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, u1, u2): the unit task axis and the two directions of the plane across it (F_h): u1 = the palm
    normal +x made perpendicular to a, u2 = u1 x (+-a), the sign chosen so that u2 points toward the fingers
    (+z for a = +-y). The grasp does not depend on which way the axis points, only the rotation sense does."""
    a = np.asarray(task_axis_h, float)
    a = a / np.linalg.norm(a)
    u1 = np.array([1.0, 0.0, 0.0]) - a[0] * a
    if np.linalg.norm(u1) < 1e-6:  # the task axis is the palm normal: use +z instead
        u1 = np.array([0.0, 0.0, 1.0]) - a[2] * a
    u1 /= np.linalg.norm(u1)
    u2 = np.cross(u1, a)
    if u2[2] < 0 or (abs(u2[2]) < 1e-9 and u2[1] < 0):
        u2 = -u2
    return a, u1, u2


def extent_across(obj) -> float:
    """Half extent (m) of the object across its own axis: radius of cylinders, spheres and meshes (their
    lateral radius), half side of boxes lying on a face."""
    if obj.shape == "box":
        return float(obj.size[0])
    return float(obj.lateral_radius)


def canonical_object_pose(scene, task_axis_h=TASK_AXIS_H, clearance: float = 0.0005):
    """The canonical object pose in F_h: lying on the palm (its lateral surface ``clearance`` above it), its
    own z axis along ``task_axis_h``, its front :data:`FRONT_Z` past the knuckle line. Returns (position (m),
    quaternion w x y z)."""
    a, u1, u2 = task_frame(task_axis_h)
    pos = (FRONT_Z - extent_across(scene.obj)) * u2 + (scene.palm_top + extent_across(scene.obj) + clearance) * u1
    return pos, mat_to_quat(rotation_between([0.0, 0.0, 1.0], a))


def surface(obj, p_obj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest point on the object's surface to ``p_obj`` and the outward unit normal there (object frame, m).
    Cylinders and meshes use their lateral surface (meshes: the bounding cylinder of their lateral radius)."""
    p = np.asarray(p_obj, float)
    if obj.shape == "sphere":
        n = p / max(np.linalg.norm(p), 1e-12)
        return obj.size[0] * n, n
    if obj.shape == "box":
        half = np.asarray(obj.size, float)
        # the face whose outward distance is largest (points outside the box near one face)
        k = int(np.argmax(np.abs(p) / half))
        n = np.zeros(3)
        n[k] = math.copysign(1.0, p[k])
        q = np.clip(p, -half, half)
        q[k] = n[k] * half[k]
        return q, n
    r = obj.lateral_radius
    v = np.array([p[0], p[1], 0.0])
    n = v / max(np.linalg.norm(v), 1e-12)
    return np.array([r * n[0], r * n[1], np.clip(p[2], -obj.half_height, obj.half_height)]), n


@dataclass(frozen=True)
class ClawPose:
    """The IK result: joint positions ``q`` (16, rad, pads :data:`GAP` off the surface), the grasp targets
    ``ctrl`` (16, rad), and per finger whether it is engaged, its misalignment (deg) and gap error (m)."""

    q: tuple
    ctrl: tuple
    engaged: tuple
    misalign_deg: tuple
    gap_error: tuple


def _pads(m, d, sites, R_hw, q, qadr):
    d.qpos[qadr] = q
    mujoco.mj_kinematics(m, d)
    pts, nrm = [], []
    for s in sites:
        r = R_hw @ d.site_xmat[s].reshape(3, 3)
        pts.append(R_hw @ d.site_xpos[s] + r @ PAD_TIP)
        nrm.append(r[:, 0])
    return np.array(pts), np.array(nrm)


def _finger_bodies(m) -> np.ndarray:
    """Finger index (0..3) of every body of the hand's finger chains, 4 for the palm, -1 elsewhere."""
    out = np.full(m.nbody, -1, dtype=np.int64)
    for b in range(m.nbody):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ""
        for k, f in enumerate(FINGERS):
            if name.startswith(f"{f}_"):
                out[b] = k
        if name == "palm":
            out[b] = 4
    return out


def claw_pose(scene, task_axis_h=TASK_AXIS_H) -> ClawPose:
    """Solve the claw's hand pose for ``scene``'s object at its canonical pose (see the module docstring)."""
    from mujoco import minimize

    m = scene.model
    d = mujoco.MjData(m)
    R_hw = scene.R_wh.T
    pos, quat = canonical_object_pose(scene, task_axis_h)
    R_ho = quat_to_mat(quat)
    a, u1, u2 = task_frame(task_axis_h)
    obj = scene.obj
    sites = scene.tip_sites
    lo, hi = scene.q_low, scene.q_high

    finger_of_body = _finger_bodies(m)
    geom_finger = finger_of_body[m.geom_bodyid]
    d.qpos[scene.obj_qadr : scene.obj_qadr + 3] = scene.p_wh + scene.R_wh @ pos
    d.qpos[scene.obj_qadr + 3 : scene.obj_qadr + 7] = mat_to_quat(scene.R_wh @ R_ho)

    def penetration(k) -> float:
        """Depth (m) of finger k's collisions with the object (its tip excepted) and with placed fingers."""
        mujoco.mj_collision(m, d)
        total = 0.0
        for i in range(d.ncon):
            g0, g1 = d.contact.geom[i]
            f0, f1 = geom_finger[g0], geom_finger[g1]
            if k not in (f0, f1) or d.contact.dist[i] >= 0:
                continue
            other, mine = (g1, g0) if f0 == k else (g0, g1)
            fo = geom_finger[other]
            if other == scene.obj_geom and scene.tip_of_geom[mine] == k:
                continue  # the pad itself may touch
            if other == scene.obj_geom or fo in placed or fo == 4:
                total -= float(d.contact.dist[i])
        return total

    def finger_residual(k, qk, q_all, with_collisions=True):
        q = q_all.copy()
        q[4 * k : 4 * k + 4] = qk
        P, N = _pads(m, d, sites, R_hw, q, scene.qadr)
        pen = penetration(k) if with_collisions else 0.0
        p_obj = R_ho.T @ (P[k] - pos)
        sp, sn = surface(obj, p_obj)
        n_h = R_ho @ sn
        gap = float(n_h @ (P[k] - (pos + R_ho @ sp)))
        f = FINGERS[k]
        phi = math.radians(AZIMUTH_DEG[f])
        rel = P[k] - pos
        az = math.atan2(rel @ u2, rel @ u1)
        lateral = rel @ np.cross(u2, u1)  # along the task axis, signed as +y for a = +-y
        res = [(gap - GAP) / 0.0005, *((N[k] + n_h) / 0.05), AZIMUTH_WEIGHT * (az - phi), (lateral - LATERAL[f]) / 0.01]
        res += [max(0.0, PAD_SPACING - float(np.linalg.norm(P[k] - P[j]))) / 0.001 for j in placed]
        res.append(pen / 0.0005)
        return np.array(res), P, N, n_h, gap

    # start: every finger lifted well away (fully extended), then place the fingers one by one
    q_all = np.clip(np.zeros(16), lo, hi)
    q_all[12] = hi[12]
    placed: list[int] = []  # fingers already solved: later fingers keep clear of them
    rng = np.random.default_rng(0)
    for k in SOLVE_ORDER:
        sl = slice(4 * k, 4 * k + 4)
        samples = rng.uniform(lo[sl], hi[sl], (N_SAMPLES, 4))
        costs = [float(np.sum(finger_residual(k, qk, q_all, with_collisions=False)[0] ** 2)) for qk in samples]
        best = None
        for x0 in samples[np.argsort(costs)[:N_STARTS]]:

            def res(x, k=k):
                x = x.reshape(4, -1)
                return np.stack([finger_residual(k, col, q_all)[0] for col in x.T], axis=1)

            x, _ = minimize.least_squares(x0, res, bounds=(lo[sl], hi[sl]), verbose=0)
            cost = float(np.sum(res(x[:, None]) ** 2))
            if best is None or cost < best[0]:
                best = (cost, x)
        q_all[sl] = best[1]
        placed.append(k)
    placed = []  # engagement below is judged against the object and the palm only
    engaged, mis, gaps = [], [], []
    ctrl = q_all.copy()
    J = np.zeros((3, m.nv))
    d.qpos[scene.qadr] = q_all
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    for k in range(len(FINGERS)):
        r, P, N, n_h, gap = finger_residual(k, q_all[4 * k : 4 * k + 4], q_all)
        angle = math.degrees(math.acos(float(np.clip(-N[k] @ n_h, -1.0, 1.0))))
        ok = angle <= MAX_MISALIGN_DEG and abs(gap - GAP) <= MAX_GAP_ERROR
        engaged.append(bool(ok))
        mis.append(round(angle, 3))
        gaps.append(round(gap - GAP, 6))
        s = sites[k]
        point = d.site_xpos[s] + d.site_xmat[s].reshape(3, 3) @ PAD_TIP
        mujoco.mj_jac(m, d, J, None, point, m.site_bodyid[s])
        Jk = R_hw @ J[:, scene.dofadr[4 * k : 4 * k + 4]]
        if ok:  # press the pad in along its normal
            ctrl[4 * k : 4 * k + 4] += Jk.T @ np.linalg.solve(Jk @ Jk.T + 1e-6 * np.eye(3), SQUEEZE * N[k])
        else:  # lift the finger off
            idx = [j for j in FLEXION if 4 * k <= j < 4 * k + 4]
            q_all[idx] -= RETRACT
            ctrl[idx] = q_all[idx]
    q_all, ctrl = np.clip(q_all, lo, hi), np.clip(ctrl, lo, hi)
    return ClawPose(
        tuple(float(v) for v in q_all), tuple(float(v) for v in ctrl), tuple(engaged), tuple(mis), tuple(gaps)
    )


_CACHE: dict = {}


def cached_claw_pose(scene, task_axis_h=TASK_AXIS_H) -> ClawPose:
    """The claw pose for ``scene``'s object, the same for every fingertip: solved once per process (memoised by
    object, task axis and physics) on the embedded hand with its stock tips. Every fingertip shares the tip
    frames and the pad point (tip frame (12 mm, 0, 0)), so the canonical grasp is a property of the hand and the
    object, never of the mounted fingertip (a cast tip's own collisions are settled by the cache's closing)."""
    from .scene import Scene

    key = (repr(scene.obj.to_dict()), tuple(float(v) for v in task_axis_h), repr(scene.physics.to_dict()))
    if key not in _CACHE:
        ref = Scene.create("stock", scene.obj, 0.0, scene.physics)
        _CACHE[key] = claw_pose(ref, task_axis_h)
    return _CACHE[key]


def canonical_grasp(scene, task_axis_h=TASK_AXIS_H) -> GraspState:
    """The canonical grasp: the claw pose (joint positions and squeezing targets) with the object at its
    canonical pose."""
    p, q = canonical_object_pose(scene, task_axis_h)
    pose = cached_claw_pose(scene, task_axis_h)
    return GraspState(pose.q, tuple(p), tuple(q), pose.ctrl)

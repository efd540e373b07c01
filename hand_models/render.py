"""Offscreen PNG of a hand model (MuJoCo, headless): the full hand next to close-ups of its index fingertip.

Layout (``height_px`` H): on the left the whole hand at its reference pose from the palm side (4H/3 x H); on the
right four close-ups of the index fingertip (each 2H/3 x H/2): a palmar three-quarter view, the face seen
head-on (the designed patch tinted, see :mod:`hand_models.render_look`), and two orthographic silhouettes that
show the curved face's profile along and across the finger, each with a 10 mm scale bar. The close-ups show
only the index finger's distal link and tip. The model is rendered as it is: a Menagerie base keeps its own
meshes and materials (box links of the embedded model get a slate material).

MuJoCo picks its GL backend when it is first imported, from ``MUJOCO_GL``. When that variable is not set,
:func:`render_png` renders in a child process with ``MUJOCO_GL=egl`` (Mesa's llvmpipe works without a display;
``MUJOCO_GL=osmesa`` needs ``libosmesa6``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .camera import View, frame_camera, geom_corners, mat2quat, set_camera
from .errors import HandModelError
from .render_look import RenderLook, decorate_hand

#: The full-hand view in F_h (palm side, from the thumb side, fingers up in the image).
HAND_VIEW = View("hand", (1.0, -0.55, 0.3), (0.0, 0.0, 1.0), margin=1.15, fovy_deg=35.0)
#: Close-ups of the index fingertip in its tip frame (x palmar, y lateral, z along the finger), and whether each
#: is orthographic (a silhouette shows the face's profile).
TIP_VIEWS = (
    (
        View("tip_34", (1.0, -0.8, 0.55), (0.0, 0.0, 1.0), margin=1.15, fovy_deg=30.0, label="index tip, palmar 3/4"),
        False,
    ),
    (
        View(
            "tip_face",
            (1.0, 0.0, 0.0),
            (0.0, 0.0, 1.0),
            margin=1.15,
            fovy_deg=30.0,
            label="palmar face (teal: designed patch)",
        ),
        False,
    ),
    (View("tip_side", (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), margin=1.2, label="profile along the finger (tip x-z)"), True),
    (View("tip_end", (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), margin=1.2, label="profile across the finger (tip x-y)"), True),
)
CLOSEUP_FINGER = "ff"


def render_png(
    mjcf: str | os.PathLike,
    path: str | os.PathLike,
    tip=None,
    height_px: int = 480,
    look: RenderLook = RenderLook(antialias=4),
) -> dict:
    """Render the MJCF file ``mjcf`` to the PNG ``path`` (see the module docstring); ``tip``: the spliced
    :class:`fingertips.FingertipSpec` (tints its designed patch and names it in the caption). Returns
    ``{"path", "width_px", "height_px", "render_s"}``."""
    if not (120 <= int(height_px) <= 2160):
        raise HandModelError(f"height_px = {height_px}; valid: 120..2160 px")
    path = Path(path).resolve()
    job = {
        "mjcf": str(Path(mjcf).resolve()),
        "path": str(path),
        "height_px": int(height_px),
        "tip": tip.to_dict() if tip is not None else None,
        "look": {k: getattr(look, k) for k in look.__dataclass_fields__},
    }
    if os.environ.get("MUJOCO_GL"):
        return _render(job)
    env = dict(os.environ, MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    proc = subprocess.run(
        [sys.executable, "-m", "hand_models.render"], input=json.dumps(job), env=env, capture_output=True, text=True
    )
    if proc.returncode != 0 or not path.exists():
        msg = (proc.stderr.strip().splitlines() or ["unknown error"])[-1]
        raise HandModelError(
            f"offscreen rendering failed (MUJOCO_GL=egl): {msg}; valid: a headless GL "
            "(apt-get install libegl1 libgl1 libosmesa6, or set MUJOCO_GL=osmesa)"
        )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _pose(pos, quat) -> np.ndarray:
    import mujoco

    t = np.eye(4)
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(quat, float))
    t[:3, :3] = r.reshape(3, 3)
    t[:3, 3] = pos
    return t


def _render(job: dict) -> dict:
    import imageio.v3 as iio
    import mujoco

    import fingertips as ft

    t0 = time.perf_counter()
    H = job["height_px"]
    tip = ft.FingertipSpec.from_dict(job["tip"]) if job["tip"] else None
    look = RenderLook(**job["look"])
    spec = mujoco.MjSpec.from_file(job["mjcf"])
    f = CLOSEUP_FINGER
    site = spec.site(f"{f}_tip_site")
    vis = spec.geom(f"{f}_tip_visual")
    if site is None or vis is None:
        raise HandModelError(f"{job['mjcf']}: no {f}_tip_site / {f}_tip_visual (not a tipcast hand variant)")
    decorate_hand(spec, tip, look, cameras={"palm": 1, f"{f}_tip": len(TIP_VIEWS)})
    for k, (_v, ortho) in enumerate(TIP_VIEWS):
        if ortho:
            spec.camera(f"tc_{f}_tip_cam{k}").proj = mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
    # close-ups show only the index distal link and tip (group 2); everything else visual moves to group 0
    keep = {f"{f}_tip", f"{f}_distal"}
    for g in spec.geoms:
        if g.contype == 0 and g.conaffinity == 0 and g.group <= 2:
            body = g.parent.name
            g.group = 2 if (body in keep and (g.name or "") != "tc_backdrop") else 0
    try:
        model = spec.compile()
    except ValueError as exc:
        raise HandModelError(f"{job['mjcf']}: {exc}") from None
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    palm = model.body("palm").id
    R_wh, p_wh = data.xmat[palm].reshape(3, 3), data.xpos[palm]
    shown = [
        i
        for i in range(model.ngeom)
        if model.geom_group[i] <= 2
        and model.geom_contype[i] == 0
        and model.geom_conaffinity[i] == 0
        and model.geom_type[i] != mujoco.mjtGeom.mjGEOM_PLANE
    ]
    pts_h = (geom_corners(model, data, shown) - p_wh) @ R_wh
    aspect = 4 / 3
    pos, quat, _ = frame_camera(HAND_VIEW, pts_h, aspect)
    hand_cam = set_camera(model, model.camera("tc_palm_cam0").id, pos, quat, HAND_VIEW.fovy_deg)
    # tip frame in the tip body; the tip mesh's box corners in the tip frame frame the close-ups
    body_T_tip = _pose(site.pos, site.quat)
    gid = model.geom(f"{f}_tip_visual").id
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, model.geom_quat[gid])
    geom_T = np.eye(4)
    geom_T[:3, :3], geom_T[:3, 3] = r.reshape(3, 3), model.geom_pos[gid]
    c, h = model.geom_aabb[gid][:3], model.geom_aabb[gid][3:]
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float) * h + c
    tip_T_geom = np.linalg.inv(body_T_tip) @ geom_T
    pts_tip = corners @ tip_T_geom[:3, :3].T + tip_T_geom[:3, 3]
    tiles = []
    tw, th = int(round(2 * H / 3)), H // 2
    cams = []
    for k, (v, ortho) in enumerate(TIP_VIEWS):
        p, q, dist = frame_camera(v, pts_tip, tw / th)
        right, up, back = v.axes()
        if ortho:  # orthographic: fovy is the image height (m)
            u, w_ = pts_tip @ right, pts_tip @ up
            extent = max(np.ptp(w_), np.ptp(u) * th / tw) * v.margin
            fov, scale = float(extent), th / float(extent)
        else:
            fov = v.fovy_deg
            scale = th / (2.0 * dist * np.tan(np.radians(v.fovy_deg) / 2))
        cam_T = body_T_tip @ _pose(p, q)
        cams.append(
            (
                set_camera(model, model.camera(f"tc_{f}_tip_cam{k}").id, cam_T[:3, 3], mat2quat(cam_T[:3, :3]), fov),
                scale,
                v.label,
            )
        )
    mujoco.mj_camlight(model, data)
    full_opt, close_opt = mujoco.MjvOption(), mujoco.MjvOption()
    close_opt.geomgroup[:] = [0, 0, 1, 0, 0, 0]
    try:
        with mujoco.Renderer(model, H, int(round(4 * H / 3))) as big:
            big.update_scene(data, hand_cam, full_opt)
            hand_img = np.asarray(big.render()).copy()
        with mujoco.Renderer(model, th, tw) as small:
            for cam, scale, label in cams:
                small.update_scene(data, cam, close_opt)
                tiles.append((np.asarray(small.render()).copy(), scale, label))
    except Exception as exc:
        raise HandModelError(f"offscreen rendering failed (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {exc}") from None
    title = (
        f"{tip.name} (kx {tip.kx:g}, ky {tip.ky:g} 1/m)"
        if tip is not None and tip.kind != "stock"
        else (tip.name if tip is not None else Path(job["mjcf"]).parent.name)
    )
    img = _compose(hand_img, tiles, f"{title}: full hand, palm side", H)
    iio.imwrite(Path(job["path"]), img)
    out = {
        "path": job["path"],
        "width_px": int(img.shape[1]),
        "height_px": int(img.shape[0]),
        "render_s": round(time.perf_counter() - t0, 3),
    }
    return out


def _compose(hand: np.ndarray, tiles, caption: str, H: int) -> np.ndarray:
    """The hand image with ``caption`` next to the 2 x 2 grid of labelled close-ups with 10 mm scale bars."""
    from PIL import Image, ImageDraw, ImageFont

    def font(size):
        try:
            import matplotlib

            return ImageFont.truetype(str(matplotlib.get_data_path()) + "/fonts/ttf/DejaVuSans.ttf", size)
        except (ImportError, OSError):  # pragma: no cover
            return ImageFont.load_default()

    th, tw = tiles[0][0].shape[:2]
    canvas = Image.new("RGB", (hand.shape[1] + 2 * tw, H), (255, 255, 255))
    canvas.paste(Image.fromarray(hand), (0, 0))
    dr = ImageDraw.Draw(canvas)
    fs = max(10, H // 30)
    f = font(fs)
    dr.text((6, 4), caption, font=f, fill=(20, 20, 24), stroke_width=2, stroke_fill=(255, 255, 255))
    for k, (img, scale, label) in enumerate(tiles):
        x0, y0 = hand.shape[1] + (k % 2) * tw, (k // 2) * th
        canvas.paste(Image.fromarray(img), (x0, y0))
        dr.rectangle([x0, y0, x0 + tw - 1, y0 + th - 1], outline=(255, 255, 255), width=2)
        dr.text((x0 + 6, y0 + 4), label, font=f, fill=(20, 20, 24), stroke_width=2, stroke_fill=(255, 255, 255))
        bar = 0.010 * scale  # 10 mm in px at the framed centre
        if 4 < bar < tw - 20:
            yb = y0 + th - 12
            dr.rectangle([x0 + 8, yb - 3, x0 + 12 + bar, yb + 3], fill=(255, 255, 255))
            dr.line([x0 + 10, yb, x0 + 10 + bar, yb], fill=(20, 20, 24), width=3)
            dr.text(
                (x0 + 16 + bar, yb - fs // 2 - 2),
                "10 mm",
                font=f,
                fill=(20, 20, 24),
                stroke_width=2,
                stroke_fill=(255, 255, 255),
            )
    return np.asarray(canvas)


if __name__ == "__main__":
    try:
        print(json.dumps(_render(json.loads(sys.stdin.read()))))
    except HandModelError as exc:
        print(str(exc), file=sys.stderr)
        sys.exit(1)

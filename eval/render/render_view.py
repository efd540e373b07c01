"""Cameras that follow the hand frame F_h (the ``palm`` body; palm normal +x, fingers +z), in metres.

The named :data:`VIEWS` are viewing directions in F_h (:class:`hand_models.camera.View`); each is framed on the
object and the four fingertips at the first frame of an episode (:func:`hand_models.camera.frame_camera`) and set
on a camera fixed to the palm body of the render copy (:mod:`eval.render.render_scene`), so the picture is the same at
every palm tilt; gravity is drawn as an arrow in the overlay instead.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hand_models.camera import View, frame_camera, set_camera  # noqa: F401  (the framing math)

from ..errors import EvalError

#: Named views. ``pads`` (the default): from the palm's side of the object looking out at the pads through the
#: semi-transparent object, the palm cut away (:data:`CUTAWAY_VIEWS`), fingers up in the image: the palmar faces,
#: their designed patches and the contacts face the camera. The others look from the palm side (x > 0, palm
#: normal up in the image). ``palm``: three-quarter view from
#: the -y end of the task axis, above the palm and toward the fingertips (the object's end face, the palm and
#: the fingertips). ``end``: along the task axis from its -y end (a turn about -y, the default positive
#: direction, is counter-clockwise on screen). ``side``: the mirror of ``palm`` from the +y (index) end.
VIEWS = {
    "pads": View("pads", (-1.0, -0.12, -0.15), (0.0, 0.0, 1.0), fovy_deg=40.0, label="pad view (palm cut away)"),
    "palm": View("palm", (0.40, -0.80, 0.45), (1.0, 0.0, 0.0), label="palm view"),
    "end": View("end", (0.12, -1.0, 0.05), (1.0, 0.0, 0.0), label="end view (along the task axis)"),
    "side": View("side", (0.40, 0.80, 0.45), (1.0, 0.0, 0.0), label="side view (index end)"),
}

#: Views that leave out the cut-away group (:data:`eval.render.render_scene.CUTAWAY_GROUP`: palm and backdrop).
CUTAWAY_VIEWS = frozenset({"pads"})


def parse_views(text: str) -> tuple[View, ...]:
    """Views from ``"palm"`` or ``"palm,end"`` (one or two names of :data:`VIEWS`)."""
    names = [s.strip() for s in str(text).split(",")]
    if not (1 <= len(names) <= 2) or any(n not in VIEWS for n in names) or len(set(names)) != len(names):
        raise EvalError(f"⟦views⟧ = {text!r}; valid: one or two distinct of {', '.join(VIEWS)} (e.g. palm,end)")
    return tuple(VIEWS[n] for n in names)


def object_points_h(
    model: mujoco.MjModel, data: mujoco.MjData, geom_id: int, R_hw: np.ndarray, p_wh: np.ndarray
) -> np.ndarray:
    """The 8 corners (8, 3) in F_h of geom ``geom_id``'s axis-aligned box in its own frame (m)."""
    t = model.geom_type[geom_id]
    s = model.geom_size[geom_id]
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        half = s.copy()
    elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
        half = np.array([s[0], s[0], s[1]])
    elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = np.full(3, s[0])
    else:
        half = model.geom_aabb[geom_id][3:].copy()
    centre = model.geom_aabb[geom_id][:3] if t == mujoco.mjtGeom.mjGEOM_MESH else np.zeros(3)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    local = centre + signs * half
    world = data.geom_xpos[geom_id] + local @ data.geom_xmat[geom_id].reshape(3, 3).T
    return (world - p_wh) @ R_hw.T

"""Offscreen frames of an evaluation episode: the render copy (:mod:`eval.render.render_scene`) seen by one or two
cameras that follow the hand frame (:mod:`eval.render.render_view`), with the physics data's own contacts drawn by
MuJoCo's visualisation flags (``mjVIS_CONTACTPOINT``, ``mjVIS_CONTACTFORCE``).

:class:`FrameRenderer` is the ``renderer`` callable of :func:`eval.sim.runner.run_episode`: called with the physics
model and data, it copies ``qpos`` into the render data, draws each view and returns the views side by side as
one RGB image (uint8, height x (views * width) x 3). It never writes to the physics data; it sets the physics
model's *visual* contact scales (``model.vis``, read by nothing but the visualiser) while it draws and restores
them afterwards. Needs a GL context: the process must be started with ``MUJOCO_GL`` set (``egl`` headless).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import mujoco
import numpy as np

from hand_models.kinematics import FINGERS

from ..errors import EvalError
from .palette import CONTACT_FORCE_RGBA, CONTACT_POINT_RGBA
from .render_scene import CUTAWAY_GROUP, RenderScene
from .render_view import CUTAWAY_VIEWS, VIEWS, View, frame_camera, object_points_h, set_camera


@dataclass(frozen=True)
class FrameSettings:
    """Image size per view (px), the views (names of :data:`eval.render.render_view.VIEWS`), contact drawing and the
    force arrow scale (m of arrow per N of contact force)."""

    width_px: int = 480
    height_px: int = 360
    views: tuple[str, ...] = ("pads",)
    contacts: bool = True
    force_m_per_n: float = 0.01

    def __post_init__(self):
        if not (32 <= self.width_px <= 3840) or not (32 <= self.height_px <= 2160):
            raise EvalError(f"frame size = {self.width_px} x {self.height_px} px; valid: 32..3840 x 32..2160 px")
        if not (1 <= len(self.views) <= 2) or any(v not in VIEWS for v in self.views):
            raise EvalError(f"views = {', '.join(self.views)}; valid: one or two of {', '.join(VIEWS)}")
        if not (0.0 < self.force_m_per_n <= 1.0):
            raise EvalError(f"force arrow scale = {self.force_m_per_n} m/N; valid: (0, 1] m/N")

    @property
    def force_label(self) -> str:
        """The arrow scale as the legend states it (mm per N)."""
        return f"{self.force_m_per_n * 1e3:g} mm/N"


@contextlib.contextmanager
def _contact_look(model: mujoco.MjModel, force_m_per_n: float):
    """Temporarily give ``model``'s visualiser the tipcast contact colours and sizes (restored on exit)."""
    vis = model.vis
    saved = (
        vis.map.force,
        vis.scale.forcewidth,
        vis.scale.contactwidth,
        vis.scale.contactheight,
        vis.rgba.contactpoint.copy(),
        vis.rgba.contactforce.copy(),
    )
    try:
        vis.map.force = force_m_per_n * model.stat.meanmass  # arrow length = |f| * map.force / meanmass
        size = model.stat.meansize
        vis.scale.forcewidth = 0.0012 / size
        vis.scale.contactwidth = 0.0030 / size
        vis.scale.contactheight = 0.0008 / size
        vis.rgba.contactpoint[:] = CONTACT_POINT_RGBA
        vis.rgba.contactforce[:] = CONTACT_FORCE_RGBA
        yield
    finally:
        (vis.map.force, vis.scale.forcewidth, vis.scale.contactwidth, vis.scale.contactheight) = saved[:4]
        vis.rgba.contactpoint[:] = saved[4]
        vis.rgba.contactforce[:] = saved[5]


class FrameRenderer:
    """Draws frames of ``rscene`` (see the module docstring). The cameras are posed on the first call (or by
    :meth:`aim`) to frame the object and the four fingertips, and then stay fixed in F_h."""

    def __init__(self, rscene: RenderScene, settings: FrameSettings = FrameSettings()):
        self.rscene, self.settings = rscene, settings
        self.views: tuple[View, ...] = tuple(VIEWS[v] for v in settings.views)
        m = rscene.model
        try:
            self._renderer = mujoco.Renderer(m, settings.height_px, settings.width_px)
        except Exception as exc:
            raise EvalError(
                f"offscreen rendering is not available: {exc}; valid: a headless GL (MUJOCO_GL=egl, or "
                "osmesa after apt-get install libosmesa6)"
            ) from None
        self._cams: list[mujoco.MjvCamera] = []
        self._opts = []
        for v in self.views:
            opt = mujoco.MjvOption()
            opt.geomgroup[CUTAWAY_GROUP] = 0 if v.name in CUTAWAY_VIEWS else 1
            self._opts.append(opt)
        self._contact_opt = mujoco.MjvOption()
        for flag in (mujoco.mjtVisFlag.mjVIS_CONTACTPOINT, mujoco.mjtVisFlag.mjVIS_CONTACTFORCE):
            self._contact_opt.flags[flag] = 1
        self._pert = mujoco.MjvPerturb()
        self._sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{f}_tip_site") for f in FINGERS]
        self._obj_geom = m.geom("object_geom").id
        self._object_geoms = frozenset(int(g) for g in np.flatnonzero(m.geom_bodyid == rscene.obj_body))
        #: per view: camera right and up axes in F_h (set by :meth:`aim`)
        self.axes_h: list[tuple[np.ndarray, np.ndarray]] = []

    def close(self) -> None:
        self._renderer.close()

    def framed_points_h(self) -> np.ndarray:
        """The points the cameras frame (m, F_h): the four tip frames' origins and the object's box corners."""
        m, d = self.rscene.model, self.rscene.data
        pb = self.rscene.palm_body
        R_wh, p_wh = d.xmat[pb].reshape(3, 3), d.xpos[pb]
        tips = [d.site_xpos[s] if s >= 0 else d.xpos[m.body(f"{f}_tip").id] for f, s in zip(FINGERS, self._sites)]
        tips_h = (np.asarray(tips) - p_wh) @ R_wh
        return np.vstack([tips_h, object_points_h(m, d, self._obj_geom, R_wh.T, p_wh)])

    def aim(self) -> None:
        """Pose every view's camera on the render data's current state."""
        m = self.rscene.model
        pts = self.framed_points_h()
        aspect = self.settings.width_px / self.settings.height_px
        self._cams, self.axes_h = [], []
        for k, v in enumerate(self.views):
            pos, quat, _dist = frame_camera(v, pts, aspect)
            self._cams.append(set_camera(m, self.rscene.cameras[k], pos, quat, v.fovy_deg))
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, quat)
            rot = rot.reshape(3, 3)
            self.axes_h.append((rot[:, 0].copy(), rot[:, 1].copy()))
        mujoco.mj_camlight(m, self.rscene.data)

    def gravity_px(self) -> tuple[tuple[float, float], ...]:
        """Per view, gravity's direction in its image (x right, y down; length < 1 when it has a component
        along the line of sight), from the render model's gravity and the palm's pose; () before :meth:`aim`
        or without gravity."""
        m, d = self.rscene.model, self.rscene.data
        g = np.asarray(m.opt.gravity, float)
        if not self.axes_h or np.linalg.norm(g) == 0:
            return ()
        g_h = d.xmat[self.rscene.palm_body].reshape(3, 3).T @ (g / np.linalg.norm(g))
        return tuple((float(g_h @ right), float(-(g_h @ up))) for right, up in self.axes_h)

    def _see_through(self, scene: mujoco.MjvScene) -> None:
        """Make the object's drawn geoms translucent (``look.object_alpha``) in this view's scene."""
        alpha = self.rscene.object_alpha
        for i in range(scene.ngeom):
            g = scene.geoms[i]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM and g.objid in self._object_geoms:
                g.rgba[3] = alpha
                g.transparent = 1

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        rd = self.rscene.sync(data)
        if not self._cams:
            self.aim()
        images = []
        r = self._renderer
        for cam, opt in zip(self._cams, self._opts):
            r.update_scene(rd, cam, opt)
            if opt.geomgroup[CUTAWAY_GROUP] == 0:
                self._see_through(r.scene)
            if self.settings.contacts:
                with _contact_look(model, self.settings.force_m_per_n):
                    mujoco.mjv_addGeoms(
                        model, data, self._contact_opt, self._pert, mujoco.mjtCatBit.mjCAT_DECOR, r.scene
                    )
            images.append(np.asarray(r.render()))
        return np.concatenate(images, axis=1) if len(images) > 1 else images[0].copy()

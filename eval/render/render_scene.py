"""A render-only copy of an evaluation scene: the same bodies, joints and poses, plus visual additions.

The physics scene (:mod:`eval.sim.scene`) is never touched: :func:`render_model` builds a *second* MjSpec with
:func:`eval.sim.scene.build_spec` and decorates it with visual-only geoms (``contype = conaffinity = 0``) that add
no degree of freedom, so the render model's ``qpos`` layout is the physics model's (checked) and a frame is
drawn by copying ``qpos`` (:meth:`RenderScene.sync`). The additions: the hand's
(:func:`hand_models.render_look.decorate_hand`: lights and a backdrop fixed to the palm, so the picture looks
the same at every palm tilt; contrasting materials; the designed patch tinted on each fingertip), cameras fixed
to the palm (posed per episode by :mod:`eval.render.render_frames`), and the object painted in alternating sectors so
that its rotation is visible (:func:`object_pieces`).

Contacts and contact forces are not recomputed here: :mod:`eval.render.render_frames` draws them from the physics
model's own data with MuJoCo's visualisation flags. Frames: F_h (the ``palm`` body), metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

import fingertips as ft
from hand_models.render_look import HIDDEN_GROUP, RenderLook, decorate_hand, visual

from ..errors import EvalError
from ..sim.objects import ObjectSpec
from .palette import OBJECT_RGB

#: Cameras fixed to the palm body (one per view), named ``tc_palm_cam<k>``.
N_CAMERAS = 2
#: Geom group of the render copy's cut-away: the palm's own visual geom and the backdrop, which hide the pads
#: from a camera on the palm side (views with ``cutaway`` do not draw this group; the others do).
CUTAWAY_GROUP = 4


@dataclass(frozen=True)
class SceneLook(RenderLook):
    """:class:`hand_models.render_look.RenderLook` plus ``markings`` (paint the object in sectors) and
    ``object_alpha`` (the object's opacity in the cut-away views, :data:`eval.render.render_view.CUTAWAY_VIEWS`,
    0.05..1: the pads, the designed patch and the contacts behind it stay visible)."""

    markings: bool = True
    object_alpha: float = 0.3

    def __post_init__(self):
        super().__post_init__()
        if not (0.05 <= self.object_alpha <= 1.0):
            raise EvalError(f"object_alpha = {self.object_alpha}; valid: 0.05..1")


class RenderScene:
    """A compiled render model, its data, and the physics layout it mirrors (``qpos`` copied per frame)."""

    def __init__(self, model: mujoco.MjModel, nq: int, patch_geoms: list[int], object_alpha: float = 1.0):
        self.model, self.data = model, mujoco.MjData(model)
        self.object_alpha = float(object_alpha)
        self.nq = nq
        self.patch_geoms = patch_geoms
        self.palm_body = model.body("palm").id
        self.obj_body = model.body("object").id
        self.cameras = [model.camera(f"tc_palm_cam{k}").id for k in range(N_CAMERAS)]

    def sync(self, phys_data: mujoco.MjData) -> mujoco.MjData:
        """Copy the physics state's positions into the render data and compute its kinematics."""
        d = self.data
        d.qpos[:] = phys_data.qpos[: self.nq]
        d.time = phys_data.time
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_camlight(self.model, d)
        return d


def render_model(
    tip: str | ft.FingertipSpec,
    obj: ObjectSpec,
    tilt_deg: float,
    physics=None,
    look: SceneLook = SceneLook(),
    hand: mujoco.MjSpec | None = None,
) -> RenderScene:
    """The render copy of the scene :meth:`eval.sim.scene.Scene.create` builds for (tip, obj, tilt, physics);
    ``hand``: the hand MjSpec to use instead of :func:`eval.sim.hands.hand_spec` (a copy is taken)."""
    from ..sim.hands import fingertip_spec, hand_spec
    from ..sim.scene import PhysicsSpec, build_spec

    physics = physics or PhysicsSpec()
    tspec = fingertip_spec(tip)
    base = hand.copy() if hand is not None else hand_spec(tspec)
    spec = build_spec(base, obj, tilt_deg, physics)
    ref = spec.copy().compile()
    patch_names = decorate_hand(spec, tspec, look, cameras={"palm": N_CAMERAS})
    if getattr(look, "markings", True):
        markings(spec, obj)
    cutaway(spec)
    model = spec.compile()
    check_layout(ref, model)
    return RenderScene(model, ref.nq, [model.geom(n).id for n in patch_names], getattr(look, "object_alpha", 1.0))


def check_layout(phys: mujoco.MjModel, render: mujoco.MjModel) -> None:
    """Raise EvalError unless ``render`` has the joints, bodies and ``qpos`` layout of ``phys``."""
    ok = (
        phys.nq == render.nq
        and phys.nv == render.nv
        and phys.nbody == render.nbody
        and phys.njnt == render.njnt
        and np.array_equal(phys.jnt_qposadr, render.jnt_qposadr)
    )
    if ok:
        ok = all(
            mujoco.mj_id2name(phys, mujoco.mjtObj.mjOBJ_JOINT, i)
            == mujoco.mj_id2name(render, mujoco.mjtObj.mjOBJ_JOINT, i)
            for i in range(phys.njnt)
        )
    if not ok:
        raise EvalError("render model does not mirror the physics model (joints or qpos layout differ)")


def cutaway(spec: mujoco.MjSpec) -> None:
    """Move the palm body's drawn geoms (its visual geom and the backdrop) to :data:`CUTAWAY_GROUP`, so that a
    camera between the palm and the object can leave them out (collision geoms are untouched)."""
    palm = spec.body("palm")
    for g in palm.geoms:
        if g.group <= 2 and g.contype == 0 and g.conaffinity == 0:
            g.group = CUTAWAY_GROUP
    # the pads face the palm (-x of F_h), away from the key and fill lights: a light from the palm side
    palm.add_light(
        name="tc_pads",
        pos=[-0.10, -0.05, 0.05],
        dir=[1.0, 0.15, 0.25],
        diffuse=[0.55, 0.55, 0.55],
        specular=[0.1, 0.1, 0.1],
        castshadow=0,
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )


def markings(spec: mujoco.MjSpec, obj: ObjectSpec) -> None:
    """Paint the object in alternating sectors (object frame): a cylinder or a box in four quarters about its
    axis (z), a ball in eight octants, so that a turn about any axis changes the picture (the pieces are open
    shells without inner faces, so that a see-through view crosses two surfaces, not four). The object's own
    geom is moved to a hidden group in the render copy and the painted pieces (untextured meshes / boxes)
    take its place. Mesh objects keep their shape and get a plain colour."""
    g = spec.geom("object_geom")
    body = spec.body("object")
    pieces = object_pieces(obj)
    if pieces is None:
        g.rgba = [*OBJECT_RGB[1], 1.0]
        return
    g.group = HIDDEN_GROUP
    for k, colour in enumerate(OBJECT_RGB):
        spec.add_material(name=f"tc_object_{k}", rgba=[*colour, 1.0], specular=0.25, shininess=0.4)
    for k, piece in enumerate(pieces):
        mat = f"tc_object_{piece.colour}"
        if piece.box is not None:
            pos, half = piece.box
            body.add_geom(
                name=f"tc_object_piece_{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(half),
                pos=list(pos),
                material=mat,
                **visual(),
            )
        else:
            verts, faces = piece.mesh
            spec.add_mesh(
                name=f"tc_object_piece_{k}",
                uservert=verts.ravel().tolist(),
                userface=faces.ravel().tolist(),
                inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,
            )
            body.add_geom(
                name=f"tc_object_piece_{k}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"tc_object_piece_{k}",
                material=mat,
                **visual(),
            )


@dataclass(frozen=True)
class Piece:
    """One painted piece of an object: an axis-aligned box ``(pos, half)`` or a mesh ``(verts, faces)`` in
    the object frame (m), in colour ``colour`` (index into :data:`OBJECT_RGB`)."""

    colour: int
    box: tuple | None = None
    mesh: tuple | None = None


def object_pieces(obj: ObjectSpec, segments: int = 12) -> list[Piece] | None:
    """The painted pieces that together make ``obj``'s primitive (None for mesh objects)."""
    if obj.shape == "box":
        hx, hy, hz = obj.size
        return [
            Piece((i + j) % 2, box=((sx * hx / 2, sy * hy / 2, 0.0), (hx / 2, hy / 2, hz)))
            for i, sx in enumerate((1, -1))
            for j, sy in enumerate((1, -1))
        ]
    if obj.shape == "cylinder":
        r, h = obj.size[0], obj.size[1]
        return [Piece(q % 2, mesh=_wedge(r, h, q * np.pi / 2, (q + 1) * np.pi / 2, segments)) for q in range(4)]
    if obj.shape == "sphere":
        r = obj.size[0]
        return [
            Piece((int(sx > 0) + int(sy > 0) + int(sz > 0)) % 2, mesh=_octant(r, (sx, sy, sz), segments))
            for sx in (1, -1)
            for sy in (1, -1)
            for sz in (1, -1)
        ]
    return None


def _wedge(r: float, h: float, a0: float, a1: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A cylinder sector's outer shell (radius r, half-height h, angles a0..a1 about z: curved side and caps, no
    inner faces): separate vertices per face group so the curved side shades smoothly and the caps stay flat."""
    ang = np.linspace(a0, a1, n + 1)
    rim = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    verts, faces = [], []

    def add(vs, fs):
        base = sum(len(v) for v in verts)
        verts.append(np.asarray(vs, float))
        faces.extend([[base + i for i in f] for f in fs])

    # curved side: rim at -h and +h
    side = [[x, y, z] for x, y in rim for z in (-h, h)]
    add(side, [f for i in range(n) for f in ([2 * i, 2 * i + 2, 2 * i + 3], [2 * i, 2 * i + 3, 2 * i + 1])])
    for z, flip in ((h, False), (-h, True)):  # caps: centre + rim
        cap = [[0.0, 0.0, z]] + [[x, y, z] for x, y in rim]
        fs = [[0, i + 1, i + 2] for i in range(n)]
        add(cap, [f[::-1] for f in fs] if flip else fs)
    return np.vstack(verts), np.asarray(faces, np.int64)


def _octant(r: float, signs, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The outer shell of one octant of a sphere of radius r (the octant of the sign triple ``signs``; no inner
    faces)."""
    sx, sy, sz = signs
    verts, faces = [[0.0, 0.0, 0.0]], []
    index = {}
    for i in range(n + 1):  # latitude from the pole (z) to the equator
        th = 0.5 * np.pi * i / n
        for j in range(n + 1):  # longitude across the quarter
            ph = 0.5 * np.pi * j / n
            index[i, j] = len(verts)
            verts.append([sx * r * np.sin(th) * np.cos(ph), sy * r * np.sin(th) * np.sin(ph), sz * r * np.cos(th)])
    for i in range(n):
        for j in range(n):
            a, b, c, d = index[i, j], index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]
            faces += [[a, b, c], [a, c, d]]
    v = np.asarray(verts)
    f = np.asarray(faces, np.int64)
    # orient every face outward (away from the sphere's centre)
    c = np.zeros(3)
    tri = v[f]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    inward = np.einsum("ij,ij->i", normal, tri.mean(axis=1) - c) < 0
    f[inward] = f[inward][:, ::-1]
    return v, f

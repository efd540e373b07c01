"""Visual-only additions that make offscreen renders of a hand model readable (render copies only: nothing here
touches a model that is simulated). Frames: the ``palm`` body frame F_h (palm normal +x, fingers +z) and the
Allegro tip frame; metres.

Every added geom is visual only (``contype = conaffinity = 0``, group :data:`VISUAL_GROUP`) and adds no degree of
freedom. The additions: key and fill lights fixed to the palm and a uniform light sky; contrasting materials
for box links (mesh links, e.g. Menagerie's, keep their own materials) and the fingertips; a plain backdrop
behind the back of the hand; the designed contact patch of the fingertip (:func:`fingertips.patch.designed_patch`)
tinted on each tip (:func:`patch_mesh`); cameras fixed to a body, posed later (:mod:`hand_models.camera`).
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import mujoco
import numpy as np

import fingertips as ft
from fingertips.patch import classify, designed_patch

from .errors import HandModelError
from .kinematics import FINGERS
from .palette import BACKDROP_RGB, LINK_RGBA, PATCH_RGBA, SKY_RGB, TIP_RGBA

#: Geom group of every visual addition (MuJoCo's default visualisation shows groups 0-2).
VISUAL_GROUP = 1
#: Group that render copies move replaced geoms to (hidden by MuJoCo's default visualisation).
HIDDEN_GROUP = 5
#: Offset of the patch overlay above the fingertip surface (m).
PATCH_LIFT = 0.0003
#: The backdrop plane sits at this x of F_h, behind the back of the hand (m).
BACKDROP_X = -0.045


@dataclass(frozen=True)
class RenderLook:
    """Visual settings of a render copy: ``shadows`` (the key light casts shadows; several times slower on
    software GL), ``antialias`` (MSAA samples, 0 = off: about 2x faster on software GL), ``patch`` (tint the
    designed patch on each fingertip), ``backdrop`` (a plane behind the back of the hand)."""

    shadows: bool = False
    antialias: int = 0
    patch: bool = True
    backdrop: bool = True

    def __post_init__(self):
        if self.antialias not in (0, 2, 4, 8):
            raise HandModelError(f"antialias = {self.antialias}; valid: 0, 2, 4, 8 samples")


def visual(**kw) -> dict:
    """Keyword arguments of a visual-only geom (no collisions, group :data:`VISUAL_GROUP`)."""
    return dict(contype=0, conaffinity=0, group=VISUAL_GROUP, **kw)


def decorate_hand(
    spec: mujoco.MjSpec,
    tip: ft.FingertipSpec | None,
    look: RenderLook = RenderLook(),
    cameras: dict[str, int] | None = None,
) -> list[str]:
    """Add the hand's visual additions to ``spec`` (in place): lights, materials, backdrop, patch overlays (when
    ``tip`` is given and ``look.patch``) and ``cameras`` {body name: count} named ``tc_<body>_cam<k>``. Returns
    the names of the patch overlay geoms."""
    lights(spec, look)
    colours(spec)
    for body, n in (cameras or {}).items():
        b = spec.body(body)
        if b is None:
            raise HandModelError(f"render copy: the hand model has no body {body!r}")
        for k in range(n):
            b.add_camera(name=f"tc_{body}_cam{k}", pos=[0.3, 0.0, 0.0], quat=[0.5, 0.5, 0.5, 0.5], fovy=40.0)
    if look.backdrop:
        backdrop(spec)
    return patch_overlays(spec, tip) if (look.patch and tip is not None) else []


def lights(spec: mujoco.MjSpec, look: RenderLook) -> None:
    """A key light and a fill light fixed to the palm (F_h), a dim headlight and a uniform light-grey sky; every
    light the model already has is switched off; multisampling ``look.antialias``."""
    spec.visual.quality.offsamples = int(look.antialias)
    spec.add_texture(
        name="tc_sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT,
        rgb1=list(SKY_RGB),
        rgb2=list(SKY_RGB),
        width=16,
        height=16,
    )
    for light in spec.lights:
        light.active = False
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0.30, 0.30, 0.30]
    spec.visual.headlight.specular = [0.05, 0.05, 0.05]
    palm = spec.body("palm")
    if palm is None:
        raise HandModelError("render copy: the hand model has no body 'palm'")
    # palm side (+x), toward the fingers (+z) and the thumb side (-y)
    palm.add_light(
        name="tc_key",
        pos=[0.45, -0.25, 0.30],
        dir=[-0.45, 0.25, -0.30],
        diffuse=[0.65, 0.65, 0.62],
        specular=[0.2, 0.2, 0.2],
        castshadow=int(bool(look.shadows)),
        type=mujoco.mjtLightType.mjLIGHT_SPOT,
        attenuation=[1, 0, 0],
        cutoff=60,
        exponent=1,
    )
    palm.add_light(
        name="tc_fill",
        pos=[0.25, 0.35, -0.05],
        dir=[-0.25, -0.35, 0.05],
        diffuse=[0.30, 0.30, 0.32],
        specular=[0.0, 0.0, 0.0],
        castshadow=0,
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )


def colours(spec: mujoco.MjSpec) -> None:
    """Box/primitive links dark slate, fingertips silicone orange (materials of the render copy only); mesh links
    (a Menagerie base's real meshes) keep their own materials."""
    spec.add_material(name="tc_link", rgba=list(LINK_RGBA), specular=0.3, shininess=0.4)
    spec.add_material(name="tc_tip", rgba=list(TIP_RGBA), specular=0.15, shininess=0.3)
    for g in spec.geoms:
        name = g.name or ""
        visible = g.group <= 2 and g.contype == 0 and g.conaffinity == 0
        if name.endswith("_tip_visual"):
            g.material, g.rgba = "tc_tip", [0.5, 0.5, 0.5, 1.0]  # default rgba: the material colour wins
        elif visible and g.type != mujoco.mjtGeom.mjGEOM_MESH:
            g.material, g.rgba = "tc_link", [0.5, 0.5, 0.5, 1.0]


def backdrop(spec: mujoco.MjSpec) -> None:
    """A plain light-grey plane behind the back of the hand (normal +x of F_h), fixed to the palm (untextured:
    textures double the cost of a frame on software GL)."""
    spec.add_material(name="tc_backdrop", rgba=[*BACKDROP_RGB, 1.0], reflectance=0.0, specular=0.0, shininess=0.0)
    half = 0.35
    # plane normal = local +z -> F_h +x
    spec.body("palm").add_geom(
        name="tc_backdrop",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[half, half, 0.01],
        pos=[BACKDROP_X, 0.0, 0.05],
        quat=[0.7071068, 0.0, 0.7071068, 0.0],
        material="tc_backdrop",
        **visual(),
    )


def patch_mesh(tip: ft.FingertipSpec, stl: bytes, lift: float = PATCH_LIFT) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) m, faces (k, 3)) of the faces of the fingertip mesh ``stl`` (binary STL, m, tip frame)
    whose centroid :func:`fingertips.patch.classify` puts on the designed patch, lifted ``lift`` (m) along the
    vertex normals. Raises HandModelError when no face lies on the patch."""
    import trimesh

    mesh = trimesh.load(io.BytesIO(stl), file_type="stl", process=True)
    code = classify(designed_patch(tip), mesh.triangles.mean(axis=1))
    faces = mesh.faces[code == 0]
    if len(faces) == 0:
        raise HandModelError(f"fingertip {tip.name!r}: no face of its visual mesh lies on the designed patch")
    used, inv = np.unique(faces, return_inverse=True)
    verts = mesh.vertices[used] + lift * mesh.vertex_normals[used]
    return verts, inv.reshape(-1, 3)


def stock_patch_mesh(
    tip: ft.FingertipSpec, radius: float, half: float, centre: np.ndarray, lift: float = PATCH_LIFT
) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) m, faces (k, 3)) of the stock tip's "patch" (the cap its landing counts as patch,
    :func:`fingertips.patch.classify`), in the tip frame: the faces of a capsule of ``radius`` and half-length
    ``half`` (m) along z centred at ``centre`` (the stock visual geom) whose centroid lies on it, lifted ``lift``."""
    import trimesh

    mesh = trimesh.creation.capsule(height=2 * half, radius=radius, count=[64, 64])
    mesh = mesh.subdivide_to_size(max_edge=0.0008)  # the cylinder's long faces: fine enough to classify
    mesh.apply_translation(centre)
    code = classify(designed_patch(tip), mesh.triangles.mean(axis=1))
    faces = mesh.faces[code == 0]
    if len(faces) == 0:
        raise HandModelError(f"fingertip {tip.name!r}: no face of the stock capsule lies on its patch")
    used, inv = np.unique(faces, return_inverse=True)
    verts = mesh.vertices[used] + lift * mesh.vertex_normals[used]
    return verts, inv.reshape(-1, 3)


def patch_overlays(spec: mujoco.MjSpec, tip: ft.FingertipSpec) -> list[str]:
    """A teal patch overlay ``tc_<f>_patch`` on each fingertip, posed like its ``<f>_tip_visual`` mesh geom
    (the spliced tip's visual mesh must be in ``spec.assets`` or on disk). Returns the geom names."""
    first = spec.geom(f"{FINGERS[0]}_tip_visual")
    if first is None:
        return []
    if first.type == mujoco.mjtGeom.mjGEOM_CAPSULE and tip.kind == "stock":
        verts, faces = stock_patch_mesh(tip, float(first.size[0]), float(first.size[1]), np.asarray(first.pos, float))
        identity = True
    elif first.type == mujoco.mjtGeom.mjGEOM_MESH:
        data = _mesh_bytes(spec, first.meshname)
        if data is None:
            return []
        verts, faces = patch_mesh(tip, data)
        identity = False
    else:
        return []
    spec.add_mesh(
        name="tc_patch",
        uservert=verts.astype(float).ravel().tolist(),
        userface=faces.astype(int).ravel().tolist(),
        inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,
    )
    spec.add_material(name="tc_patch", rgba=list(PATCH_RGBA), specular=0.15, shininess=0.3)
    names = []
    for f in FINGERS:
        vis = spec.geom(f"{f}_tip_visual")
        if vis is None:
            continue
        name = f"tc_{f}_patch"
        vis.parent.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname="tc_patch",
            pos=[0.0, 0.0, 0.0] if identity else list(vis.pos),
            quat=[1.0, 0.0, 0.0, 0.0] if identity else list(vis.quat),
            material="tc_patch",
            **visual(),
        )
        names.append(name)
    return names


def _mesh_bytes(spec: mujoco.MjSpec, meshname: str) -> bytes | None:
    """The file bytes of mesh ``meshname`` (from ``spec.assets``, else from disk next to the model)."""
    from pathlib import Path

    mesh = spec.mesh(meshname)
    if mesh is None:
        return None
    data = spec.assets.get(mesh.file)
    if data is not None:
        return data
    root = Path(spec.modelfiledir or ".") / (spec.meshdir or "")
    path = root / mesh.file
    return path.read_bytes() if path.is_file() else None

"""A compliant silicone skin as a MuJoCo flex: the pad region of a cast fingertip as a 3-D elastic volume.

The skin mesh of :func:`fingertips.build` is a closed triangle surface; no tetrahedral mesher is among tipcast's
dependencies (trimesh, manifold3d and scipy triangulate surfaces or point clouds, none meshes a given volume with
boundary conformity), so the flex is a **structured volume mesh of the pad region**: a mapped hexahedral grid
between the core's palmar face (x = ``core.x_max``, tip frame) and the designed outer surface over the designed
patch rectangle (|y| and z inside the face's edge and tip fillets), each hex split into six tetrahedra along its
main diagonal (Kuhn split: conforming between neighbours). The grid is graded: ``fine`` spacing (m) within
``fine_half`` (m) of the nominal contact point, growing geometrically toward the patch edges, and layers
through the thickness graded finer toward the surface. The outer surface is the design's biconic
(:func:`fingertips.surface.biconic_sag`, highest point on the palmar plane, as :func:`fingertips.build` warps it).

Every vertex off the core face is a body with three slide joints (full per-vertex dofs, as ``flexcomp
dof="full"``): a reduced basis (``trilinear``, ``quadratic``) deforms the whole pad by 8 or 27 nodes and cannot
show a local indentation. The vertices on the core face are pinned to the fingertip body. Beyond the core's
distal end (z > core top) the real skin continues down around the core; here the slab's bottom is pinned at the
core-face level there too (stiffer than the cast tip over the last few mm of the patch, > 4 mm from the contact
point). The fillets, side walls and back of the skin are not part of the flex.

Frames and units: SI (m, kg, Pa); vertices in the tip frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

import fingertips as ft
from fingertips.patch import designed_patch
from fingertips.surface import biconic_sag, contact_coords

from .errors import HandModelError

#: Dragon Skin 30 (Smooth-On): Young's modulus (Pa) and Poisson ratio; the density is the spec's skin_density.
YOUNG = 0.593e6
POISSON = 0.49
#: The flex's default Poisson ratio: linear tetrahedra lock volumetrically near 0.5 (at 0.49 the pad is ~1.6x
#: too stiff against Hertz on the ball, the patch ~25 % too small: docs/skin.md); 0.4 is the departure.
NUMERICAL_POISSON = 0.4

#: The six tetrahedra of a hex (corner k = i + 2 j + 4 l) around its main diagonal 0-7.
_KUHN = ((0, 1, 3, 7), (0, 3, 2, 7), (0, 2, 6, 7), (0, 6, 4, 7), (0, 4, 5, 7), (0, 5, 1, 7))


@dataclass(frozen=True)
class FlexSkinSpec:
    """The flex skin's material and mesh: ``young`` (Pa), ``poisson`` (-), ``damping`` (s, MuJoCo's stiffness-
    proportional elastic damping), ``fine`` (m, in-plane spacing near the contact point), ``fine_half`` (m, the
    half-width of the fine region), ``growth`` (-, ratio of neighbouring spacings outside it), ``layers`` (-,
    vertex layers through the thickness, core face included), ``radius`` (m, the flex's collision radius),
    contact ``solref`` (s, -) and ``friction`` (-). ``density`` (kg/m^3) None: the FingertipSpec's skin_density."""

    young: float = YOUNG
    poisson: float = NUMERICAL_POISSON
    damping: float = 0.002
    fine: float = 0.0007
    fine_half: float = 0.003
    growth: float = 1.5
    layers: int = 4
    radius: float = 0.0002
    solref: tuple[float, float] = (0.002, 1.0)
    friction: float = 1.0
    density: float | None = None
    vertex_mass: float = 0.01

    def __post_init__(self):
        checks = (
            ("young", self.young, 1e4, 1e8, "Pa"),
            ("poisson", self.poisson, 0.0, 0.499, ""),
            ("fine", self.fine, 2e-4, 5e-3, "m"),
            ("fine_half", self.fine_half, 0.0, 0.02, "m"),
            ("growth", self.growth, 1.0, 3.0, ""),
            ("layers", self.layers, 2, 20, ""),
        )
        for name, v, lo, hi, unit in checks:
            if not (lo <= v <= hi):
                raise HandModelError(f"flex skin {name} = {v:g} {unit}; valid: {lo:g} to {hi:g} {unit}".rstrip())


def graded(lo: float, hi: float, centre: float, fine: float, fine_half: float, growth: float) -> np.ndarray:
    """1-D node positions (m) from ``lo`` to ``hi``: spacing ``fine`` within ``fine_half`` of ``centre``, then
    growing by ``growth`` per cell toward both ends; ends exact."""
    centre = min(max(centre, lo), hi)

    def side(length: float) -> list[float]:
        out, x, h = [], 0.0, fine
        while x + h < length - 0.5 * h:
            x += h
            out.append(x)
            if x >= fine_half:
                h *= growth
        out.append(length)
        return out

    right = [centre + d for d in side(hi - centre)] if hi - centre > 1e-9 else []
    left = [centre - d for d in side(centre - lo)] if centre - lo > 1e-9 else []
    return np.array(sorted(left) + [centre] + right)


@dataclass(frozen=True)
class SkinMesh:
    """Structured tet mesh of the pad: ``vertices`` (n, 3) tip frame (m), ``tets`` (m, 4) vertex indices,
    ``pinned`` (n,) bool (on the core face), ``shape`` (ny, nz, nl) of the grid, ``mass`` (n,) lumped (kg)."""

    vertices: np.ndarray
    tets: np.ndarray
    pinned: np.ndarray
    shape: tuple[int, int, int]
    mass: np.ndarray

    def volume(self) -> float:
        """Total volume (m^3)."""
        return float(_tet_volumes(self.vertices, self.tets).sum())


def _tet_volumes(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    a, b, c, d = (v[t[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def skin_mesh(tip: ft.FingertipSpec, s: FlexSkinSpec = FlexSkinSpec()) -> SkinMesh:
    """The pad region of cast fingertip ``tip`` as a structured tet mesh (see the module docstring)."""
    if tip.kind != "cast":
        raise HandModelError(f"flex skin: fingertip {tip.name!r} is {tip.kind}; valid: a cast fingertip")
    patch = designed_patch(tip)
    cp = tip.contact_point()
    ys = graded(*patch.y_range, cp[1], s.fine, s.fine_half, s.growth)
    zs = graded(*patch.z_range, cp[2], s.fine, s.fine_half, s.growth)
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    flat = np.column_stack([np.full(Y.size, tip.palmar_x), Y.ravel(), Z.ravel()])
    uvh = contact_coords(tip, flat)
    sag = biconic_sag(tip.kx, tip.ky, uvh[:, 0], uvh[:, 1]).reshape(Y.shape)
    x_top = tip.palmar_x - (sag - sag.min())  # the warp's constant: the highest point on the palmar plane
    x_bot = tip.core.x_max
    if (x_top - x_bot).min() < 1e-3:
        raise HandModelError(f"flex skin: {tip.name!r} leaves < 1 mm of skin over the core face")
    # layers graded toward the surface: t in [0, 1] with spacing shrinking by 1/growth per layer outward
    w = np.array([s.growth ** (-k) for k in range(s.layers - 1)])
    t = np.concatenate([[0.0], np.cumsum(w) / w.sum()])
    ny, nz, nl = len(ys), len(zs), s.layers
    X = x_bot + t[None, None, :] * (x_top - x_bot)[:, :, None]
    verts = np.stack([X, np.broadcast_to(Y[:, :, None], X.shape), np.broadcast_to(Z[:, :, None], X.shape)], -1)
    verts = verts.reshape(-1, 3)
    idx = np.arange(ny * nz * nl).reshape(ny, nz, nl)
    corners = np.stack(
        [idx[i : ny - 1 + i, j : nz - 1 + j, k : nl - 1 + k] for k in (0, 1) for j in (0, 1) for i in (0, 1)], -1
    ).reshape(-1, 8)
    tets = np.concatenate([corners[:, list(q)] for q in _KUHN])
    vol = _tet_volumes(verts, tets)
    flip = vol < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3]]  # MuJoCo wants positive orientation
    vol = np.abs(vol)
    density = tip.skin_density if s.density is None else s.density
    mass = np.zeros(len(verts))
    np.add.at(mass, tets.ravel(), np.repeat(density * vol / 4.0, 4))
    pinned = np.zeros((ny, nz, nl), bool)
    pinned[:, :, 0] = True
    return SkinMesh(verts, tets.astype(np.int64), pinned.ravel(), (ny, nz, nl), mass)


def add_flex_skin(
    spec: mujoco.MjSpec, body: mujoco.MjsBody, tip: ft.FingertipSpec, s: FlexSkinSpec = FlexSkinSpec(), name="skin"
) -> SkinMesh:
    """Add the flex skin of ``tip`` to ``spec``, attached to ``body`` (the fingertip body, whose frame is the tip
    frame): one child body with three slide joints per free vertex, the core-face vertices pinned to ``body``.
    Returns the mesh. The model must use ``integrator="discrete"`` (MuJoCo 4 refuses implicit integrators with
    flex elasticity, and Euler at 1 ms diverges on this stiffness; see docs/skin.md)."""
    mesh = skin_mesh(tip, s)
    names = []
    for i, (p, pin) in enumerate(zip(mesh.vertices, mesh.pinned, strict=True)):
        if pin:
            names.append(body.name)
            continue
        b = body.add_body(name=f"{name}_v{i}", pos=list(p))
        for k, ax in enumerate(np.eye(3)):
            b.add_joint(name=f"{name}_v{i}_{'xyz'[k]}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(ax))
        b.mass = s.vertex_mass
        b.inertia = [1e-12] * 3
        b.explicitinertial = True
        names.append(b.name)
    f = spec.add_flex()
    f.name = name
    f.dim = 3
    f.vertbody = names
    f.vert = [c for p, pin in zip(mesh.vertices, mesh.pinned, strict=True) for c in (p if pin else (0.0, 0.0, 0.0))]
    f.elem = [int(k) for k in mesh.tets.ravel()]
    f.young = s.young
    f.poisson = s.poisson
    f.damping = s.damping
    f.radius = s.radius
    f.selfcollide = mujoco.mjtFlexSelf.mjFLEXSELF_NONE
    f.condim = 3
    f.solref = list(s.solref)
    f.solimp = [0.95, 0.99, 0.0001, 0.5, 2.0]
    f.friction = [s.friction, 0.005, 0.0001]
    f.rgba = [0.85, 0.55, 0.45, 1.0]
    return mesh

"""A preview picture of fingertips (matplotlib, headless), one column per fingertip.

Top: the outer shape in the tip frame (mm), the contact face toward the viewer, coloured by depth below the
envelope's palmar face (x = the shape's largest x; colour bar in mm), with the tip's own patch region outlined
(teal, dashed: the cast tips' designed patch, the stock tip's cap that its landing counts as patch), arrows for
the finger direction (+z) and the palmar side (+x), and a 10 mm scale bar. Bottom: the palmar face's profile,
depth below that face along the finger (z, at y = 0) and across it (y, at z = 0), with the vertical axis
exaggerated :data:`PROFILE_EXAGGERATION` times (stated on the figure), so that designs of similar outline can be
told apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .patch import patch_region_points
from .solid import FingertipSolid

#: Vertical exaggeration of the profile panels (depth axis mm per horizontal mm).
PROFILE_EXAGGERATION = 4.0
#: Depth range (mm) of the colour scale: 0 at the palmar face.
DEPTH_RANGE_MM = 6.0
#: Length of the scale bar (mm).
SCALE_BAR_MM = 10.0
PATCH_COLOUR = "#0b8f8f"


def profile(mesh, axis: int, at: float = 0.0, bins: int = 61) -> tuple[np.ndarray, np.ndarray]:
    """(positions (k,), depth (k,)) in mm: the palmar face's depth below the shape's largest x along tip-frame
    ``axis`` (1: y, 2: z) in the section plane through ``at`` (m) of the other in-plane axis."""
    other = 2 if axis == 1 else 1
    normal = np.zeros(3)
    normal[other] = 1.0
    origin = np.zeros(3)
    origin[other] = at
    sec = mesh.section(plane_origin=origin, plane_normal=normal)
    if sec is None:
        return np.zeros(0), np.zeros(0)
    pts = np.asarray(sec.vertices, float) * 1e3
    pts = pts[pts[:, 0] > 0.0]  # the palmar half
    x_top = float(mesh.vertices[:, 0].max() * 1e3)
    lo, hi = pts[:, axis].min(), pts[:, axis].max()
    edges = np.linspace(lo, hi, bins + 1)
    pos, depth = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (pts[:, axis] >= a) & (pts[:, axis] <= b)
        if sel.any():
            pos.append(0.5 * (a + b))
            depth.append(x_top - pts[sel, 0].max())
    return np.asarray(pos), np.asarray(depth)


def preview_figure(solids: Sequence[FingertipSolid], dpi: int = 110):
    """The preview figure of ``solids`` (not saved); see the module."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from scipy.spatial import ConvexHull

    n = len(solids)
    col_w, fig_w = 2.7, 2.7 * n + 1.2
    fig = plt.figure(figsize=(fig_w, 5.6), dpi=dpi)
    cmap = plt.get_cmap("viridis")
    norm = Normalize(-DEPTH_RANGE_MM, 0.0)
    left = 0.45 / fig_w
    w = col_w / fig_w
    prof_axes = []
    for i, sol in enumerate(solids):
        x0 = left + i * w
        ax = fig.add_axes((x0, 0.40, w, 0.47), projection="3d")
        mesh = sol.meshes()["outer"]
        tri = mesh.vertices[mesh.faces] * 1e3
        x_top = float(mesh.vertices[:, 0].max() * 1e3)
        light = np.clip(mesh.face_normals @ np.array([0.6, -0.3, 0.75]) / np.linalg.norm([0.6, -0.3, 0.75]), 0, 1)
        colors = cmap(norm(tri[:, :, 0].mean(axis=1) - x_top))
        colors[:, :3] *= (0.35 + 0.65 * light)[:, None]
        ax.computed_zorder = False  # the outline, arrows and scale bar stay in front of the shape
        ax.add_collection3d(Poly3DCollection(tri, facecolors=colors, edgecolors="none", zorder=1))
        pts = patch_region_points(sol.spec, mesh) * 1e3
        if len(pts) >= 3:
            hull = ConvexHull(pts[:, 1:3]).vertices
            loop = pts[np.r_[hull, hull[:1]]] + np.array([0.4, 0.0, 0.0])
            ax.plot(loop[:, 0], loop[:, 1], loop[:, 2], "--", color=PATCH_COLOUR, lw=1.6, zorder=4)
        lo, hi = mesh.bounds * 1e3
        c, r = (lo + hi) / 2, (hi - lo).max() / 2
        ax.set_xlim(c[0] - r, c[0] + r), ax.set_ylim(c[1] - r, c[1] + r), ax.set_zlim(c[2] - r, c[2] + r)
        # orientation: +z (finger direction) and +x (palmar side) from the front, lateral (-y) bottom corner
        o = np.array([hi[0] - 4.0, lo[1] - 3.0, lo[2]])
        ax.quiver(*o, 0, 0, 10, color="#222222", lw=1.4, arrow_length_ratio=0.25, zorder=5)
        ax.quiver(*o, 10, 0, 0, color="#b03030", lw=1.4, arrow_length_ratio=0.25, zorder=5)
        ax.text(o[0], o[1] - 13.0, o[2] + 8.0, "+z finger", fontsize=6, color="#222222", zorder=6)
        ax.text(o[0] + 11.0, o[1] - 1.0, o[2] - 2.5, "+x palmar", fontsize=6, color="#b03030", zorder=6)
        # scale bar along y under the shape, on the palmar side
        yb = np.array([c[1] - SCALE_BAR_MM / 2, c[1] + SCALE_BAR_MM / 2])
        ax.plot([hi[0]] * 2, yb, [lo[2] - 2.5] * 2, color="black", lw=2.0, zorder=5)
        ax.text(hi[0], c[1], lo[2] - 6.0, f"{SCALE_BAR_MM:g} mm (y)", fontsize=6, ha="center", zorder=6)
        ax.view_init(elev=18, azim=-30)
        ax.set_axis_off()
        s = sol.spec
        what = "cap counted as patch" if s.kind == "stock" else "designed patch"
        fig.text(x0 + w / 2, 0.965, s.name, ha="center", va="top", fontsize=10, weight="bold")
        fig.text(
            x0 + w / 2, 0.925, f"kx {s.kx:.0f}, ky {s.ky:.0f} 1/m · dashed: {what}", ha="center", va="top", fontsize=7
        )
        # the palmar face's profile, exaggerated
        pa = fig.add_axes((x0 + 0.18 * w, 0.08, 0.72 * w, 0.24))
        for axis, label, style in ((2, "along the finger (z, y = 0)", "-"), (1, "across (y, z = 0)", "--")):
            pos, depth = profile(mesh, axis)
            pa.plot(pos, depth, style, color="#444444" if axis == 2 else "#1f6fb2", lw=1.2, label=label)
        prof_axes.append(pa)
    top = max(max(a.get_ylim()[1] for a in prof_axes), 1.0)
    for k, pa in enumerate(prof_axes):
        pa.set_ylim(min(3.0, top), -0.2)  # depth grows downward, like the face seen from the side
        pa.set_xlim(-14, 14)
        pa.set_aspect(PROFILE_EXAGGERATION)
        pa.set_xlabel("position (mm)", fontsize=6)
        pa.tick_params(labelsize=6)
        pa.grid(alpha=0.3)
        if k == 0:
            pa.set_ylabel("depth (mm)", fontsize=6)
            pa.legend(fontsize=6, loc="lower center", frameon=False)
    fig.text(
        0.5,
        0.355,
        f"palmar face profile: depth below the face x = max x, vertical axis exaggerated {PROFILE_EXAGGERATION:g}x",
        ha="center",
        fontsize=7,
    )
    cax = fig.add_axes((left + n * w + 0.1 / fig_w, 0.45, 0.12 / fig_w, 0.36))
    cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    cb.set_label("x below the palmar face (mm)", fontsize=6)
    cb.ax.tick_params(labelsize=6)
    return fig


def render_png(solids: Sequence[FingertipSolid], path: str | Path, dpi: int = 110) -> Path:
    """Write the preview PNG of ``solids`` (tip frame; mm) to ``path`` (no timestamps: byte-stable); returns it."""
    import matplotlib.pyplot as plt

    fig = preview_figure(solids, dpi)
    path = Path(path)
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return path

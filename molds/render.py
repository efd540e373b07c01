"""Exploded-view picture of a mold set (matplotlib Agg, headless)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .assembly import MoldSet

#: Explode offsets (m, tip frame) of each part along its release direction.
EXPLODE = {
    "base": (0.0, 0.0, -0.022),
    "core": (0.0, 0.0, 0.0),
    "cavity_a": (0.035, 0.0, 0.0),
    "cavity_b": (-0.035, 0.0, 0.0),
}
COLORS = {"base": "#8c8c8c", "core": "#d98c3f", "cavity_a": "#4f81bd", "cavity_b": "#9bbb59"}


def exploded_view(ms: MoldSet, path: str | Path, dpi: int = 110) -> None:
    """Write a PNG of the parts pulled apart along their release directions (mm axes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(11.0, 5.2))
    light = np.array([0.4, -0.5, 0.8]) / np.linalg.norm([0.4, -0.5, 0.8])
    polys = []
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for name, part in ms.parts.items():
        m = part.simplify(0.0002).to_mesh()
        v = (np.asarray(m.vert_properties, dtype=float)[:, :3] + EXPLODE[name]) * 1e3
        tris = v[np.asarray(m.tri_verts)]
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        polys.append((name, tris, n, v))
        lo, hi = np.minimum(lo, v.min(axis=0)), np.maximum(hi, v.max(axis=0))
    span = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    for k, (azim, title) in enumerate(((-60, "dorsal half's cavity side"), (120, "palmar half's cavity side"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        cam = np.array([np.cos(np.radians(azim)), np.sin(np.radians(azim)), 0.5])
        for name, tris, n, v in polys:
            shade = 0.35 + 0.65 * np.clip(np.abs(n @ light) * 0.6 + np.clip(n @ cam, 0, 1) * 0.4, 0, 1)
            rgb = np.clip(shade[:, None] * np.array(matplotlib.colors.to_rgb(COLORS[name])), 0, 1)
            ax.add_collection3d(Poly3DCollection(tris, facecolors=rgb, edgecolors=rgb, linewidths=0.3))
            c = v.mean(axis=0)
            ax.text(c[0], c[1], v[:, 2].max() + 4, name, fontsize=8, ha="center", zorder=10)
        for setter, m_ in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid):
            setter(m_ - span, m_ + span)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=22, azim=azim)
        ax.set_xlabel("x palmar (mm)", fontsize=8)
        ax.set_ylabel("y (mm)", fontsize=8)
        ax.set_zlabel("z up (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_title(title, fontsize=9)
    fig.suptitle(
        f"mold for '{ms.spec.name}' (kx {ms.spec.kx:g}, ky {ms.spec.ky:g} 1/m): exploded view, "
        f"parts pulled along their release directions",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)

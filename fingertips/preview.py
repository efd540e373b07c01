"""A preview picture of fingertips (matplotlib, headless): the outer shapes side by side, the
contact face toward the viewer, coloured by depth below the envelope's palmar face."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .solid import FingertipSolid


def render_png(solids: Sequence[FingertipSolid], path: str | Path, dpi: int = 110) -> Path:
    """Write a PNG of ``solids`` (tip frame; axes in mm) to ``path``; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    n = len(solids)
    fig = plt.figure(figsize=(2.6 * n, 3.0), dpi=dpi)
    cmap = plt.get_cmap("viridis")
    for i, sol in enumerate(solids):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        mesh = sol.meshes()["outer"]
        tri = mesh.vertices[mesh.faces] * 1e3
        normals = mesh.face_normals
        light = np.clip(normals @ np.array([0.6, -0.3, 0.75]) / np.linalg.norm([0.6, -0.3, 0.75]), 0.0, 1.0)
        depth = (tri[:, :, 0].mean(axis=1) - tri[:, :, 0].max()) / 6.0 + 1.0
        colors = cmap(np.clip(depth, 0, 1))
        colors[:, :3] *= (0.35 + 0.65 * light)[:, None]
        ax.add_collection3d(Poly3DCollection(tri, facecolors=colors, edgecolors="none"))
        lo, hi = mesh.bounds * 1e3
        c, r = (lo + hi) / 2, (hi - lo).max() / 2
        ax.set_xlim(c[0] - r, c[0] + r), ax.set_ylim(c[1] - r, c[1] + r), ax.set_zlim(c[2] - r, c[2] + r)
        ax.view_init(elev=18, azim=-30)
        ax.set_axis_off()
        s = sol.spec
        ax.set_title(f"{s.name}\nkx {s.kx:.0f}, ky {s.ky:.0f} 1/m", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path

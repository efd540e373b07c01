"""Deterministic mesh files: binary STL / OBJ bytes from vertex/face arrays (in-memory metres, files in mm).

Meshes are written without re-processing, so the same inputs give byte-identical files; zero-area
triangles that float32 coordinates create are closed without opening a crack.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import trimesh

#: Mesh files for printing are in millimetres (slicers assume mm); in-memory meshes are in metres.
FILE_SCALE_MM = 1000.0


#: A triangle is degenerate (zero area) when |cross product| <= SLIVER_TOL * (longest edge)^2.
SLIVER_TOL = 1e-9


def degenerate_faces(vertices, faces) -> np.ndarray:
    """Boolean mask of the zero-area (collinear or collapsed) triangles (any length unit)."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    t = v[f]
    cross = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    longest = np.max(
        np.stack([np.einsum("ij,ij->i", a, a) for a in (t[:, 1] - t[:, 0], t[:, 2] - t[:, 1], t[:, 0] - t[:, 2])]),
        axis=0,
    )
    return cross <= SLIVER_TOL * longest


def close_slivers(vertices, faces, rounds: int = 16) -> np.ndarray:
    """Faces without zero-area triangles and without the cracks they leave (vertices unchanged, any unit).

    A zero-area triangle has its vertices on one line; dropping it leaves a crack whose one side is a single
    edge (a, b) and whose other side runs through vertices strictly between a and b. The face on the single
    edge is split at those vertices (same orientation), so a mesh that was closed stays closed and a hull
    whose slivers were already dropped (trimesh's convex hull) is closed again. Faces elsewhere keep their
    order, so the result is deterministic."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    f = f[~degenerate_faces(v, f)]
    for _ in range(rounds):
        directed = {(int(a), int(b)) for tri in f for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))}
        boundary = [(a, b) for a, b in directed if (b, a) not in directed]
        if not boundary:
            break
        on_crack = np.array(sorted({x for e in boundary for x in e}), dtype=np.int64)
        splits: dict[tuple[int, int], list[int]] = {}
        for a, b in boundary:
            d = v[b] - v[a]
            length2 = float(d @ d)
            if length2 == 0.0:
                continue
            w = on_crack[(on_crack != a) & (on_crack != b)]
            rel = v[w] - v[a]
            t = rel @ d / length2
            perp = rel - np.outer(t, d)
            inside = (t > 1e-9) & (t < 1 - 1e-9) & (np.einsum("ij,ij->i", perp, perp) <= (1e-6**2) * length2)
            if inside.any():
                splits[(a, b)] = [int(x) for x in w[inside][np.argsort(t[inside], kind="stable")]]
        if not splits:
            break
        out = []
        for tri in f:
            tri = [int(x) for x in tri]
            for k in range(3):
                a, b, c = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
                if (a, b) in splits:
                    chain = [a, *splits.pop((a, b)), b]
                    out += [[p, q, c] for p, q in zip(chain[:-1], chain[1:])]
                    break
            else:
                out.append(tri)
        f = np.asarray(out, dtype=np.int64)
    return f


def mesh_bytes(mesh: trimesh.Trimesh, file_type: str, scale: float = FILE_SCALE_MM) -> bytes:
    """Binary STL or OBJ bytes of ``mesh`` (m) scaled by ``scale`` (default: to mm). Zero-area triangles
    (as the file's float32 coordinates hold them) are removed without opening a crack (:func:`close_slivers`);
    a mesh without them is written exactly as given."""
    verts = np.asarray(mesh.vertices) * scale
    faces = np.asarray(mesh.faces)
    if len(faces) and degenerate_faces(verts.astype(np.float32), faces).any():
        faces = close_slivers(verts.astype(np.float32), faces)
    out = trimesh.Trimesh(verts, faces, process=False)
    data = out.export(file_type=file_type)
    return data if isinstance(data, bytes) else data.encode()


def write_mesh(path: str | os.PathLike, mesh: trimesh.Trimesh, scale: float = FILE_SCALE_MM) -> str:
    """Write ``mesh`` to ``path`` (.stl binary or .obj) and return the file's sha256."""
    path = Path(path)
    data = mesh_bytes(mesh, path.suffix.lstrip(".").lower(), scale)
    path.write_bytes(data)
    return hashlib.sha256(data).hexdigest()

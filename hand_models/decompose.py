"""Convex decomposition of a fingertip's outer shape for collision (CoACD), cached, with a fidelity report.

A shape whose convex hull has the mesh's volume (within ``CoacdParams.convex_tol``) is convex:
its hull is then the exact collision shape and CoACD is not run. Otherwise CoACD runs with
``preprocess_mode="off"`` (its default remeshing inflates manifold3d output). Hulls are sorted
by centroid (x, then y, then z) so the order is deterministic; every hull is a closed (watertight)
triangle mesh (:func:`watertight_hull`), and the fidelity report is computed on a canonically
ordered union surface (:func:`canonical_mesh`), so it does not depend on the process or thread
count that computed it. Results are cached under :func:`cache_dir` keyed by sha256 of the mesh
bytes, the parameters and the CoACD version.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from fingertips.common import atomic_write_bytes, cache_root, close_slivers, json_bytes

from .errors import HandModelError

FORMAT = 3  # bump when the cached content changes
SAMPLES = 4000  # surface points for the distance metrics (each direction)


@dataclass(frozen=True)
class CoacdParams:
    """CoACD settings (see coacd.run_coacd): ``threshold`` is the concavity limit (-, smaller = more
    hulls, 0.01..1), ``max_convex_hull`` caps the hull count (-1 = no cap), ``resolution`` the
    sampling resolution, ``mcts_*`` the tree search, ``seed`` its seed. ``convex_tol`` is the
    relative hull-vs-mesh volume difference under which the shape is taken as convex (one hull)."""

    threshold: float = 0.05
    max_convex_hull: int = -1
    resolution: int = 2000
    mcts_nodes: int = 20
    mcts_iterations: int = 150
    mcts_max_depth: int = 3
    preprocess_mode: str = "off"
    seed: int = 0
    convex_tol: float = 0.001

    def __post_init__(self) -> None:
        if not (0.01 <= self.threshold <= 1.0):
            raise HandModelError(f"coacd threshold = {self.threshold!r} is out of range; valid: 0.01 to 1")
        if self.max_convex_hull != -1 and not 1 <= self.max_convex_hull <= 10000:
            raise HandModelError(
                f"coacd max_convex_hull = {self.max_convex_hull!r} is invalid; valid: -1 (no cap) or 1 to 10000"
            )
        if self.preprocess_mode not in ("off", "on", "auto"):
            raise HandModelError(f"coacd preprocess_mode = {self.preprocess_mode!r} is invalid; valid: off, on, auto")
        if not (0.0 <= self.convex_tol < 0.1):
            raise HandModelError(f"coacd convex_tol = {self.convex_tol!r} is out of range; valid: 0 to 0.1")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @staticmethod
    def quick() -> CoacdParams:
        """Cheap settings for tests and ``demo --quick``."""
        return CoacdParams(
            threshold=0.05, max_convex_hull=8, resolution=500, mcts_nodes=10, mcts_iterations=30, mcts_max_depth=2
        )


@dataclass(frozen=True)
class Decomposition:
    """Convex hulls (trimesh, same frame and units as the input mesh) and their fidelity report:
    ``convex`` (the input was convex: one exact hull), n_hulls, mesh_volume and union_volume (m^3),
    volume_ratio (union / mesh), surface_distance_mean / _max (m, symmetric, sampled)."""

    hulls: tuple[trimesh.Trimesh, ...]
    report: dict
    cached: bool = False

    @property
    def convex(self) -> bool:
        return bool(self.report["convex"])


def cache_dir(override: str | os.PathLike | None = None) -> Path:
    """CoACD cache folder: ``override``, else ``$TIPCAST_CACHE/coacd``, else ``~/.cache/tipcast/coacd``."""
    if override is not None:
        return Path(override)
    return cache_root() / "coacd"


def mesh_key(mesh: trimesh.Trimesh, params: CoacdParams) -> str:
    """sha256 cache key of the mesh bytes (float64 vertices, int64 faces), the parameters and CoACD's version."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype="<i8").tobytes())
    h.update(json_bytes({"params": params.to_dict(), "coacd": _coacd_version(), "format": FORMAT}))
    return h.hexdigest()


def check_mesh(mesh: trimesh.Trimesh, what: str = "mesh") -> None:
    """Raise HandModelError unless ``mesh`` is a closed, finite solid with positive volume."""
    v = np.asarray(mesh.vertices)
    if len(mesh.faces) < 4 or not np.isfinite(v).all():
        raise HandModelError(
            f"{what} is corrupt: {len(mesh.faces)} faces, finite vertices {np.isfinite(v).all()}; "
            "valid: a closed triangle mesh"
        )
    if not mesh.is_watertight or not mesh.volume > 0:
        raise HandModelError(
            f"{what} is not a closed solid (watertight {mesh.is_watertight}, volume "
            f"{float(mesh.volume) * 1e9:.3g} mm^3); valid: a closed, outward-facing triangle mesh"
        )


def decompose(
    mesh: trimesh.Trimesh,
    params: CoacdParams = CoacdParams(),
    cache: str | os.PathLike | None = None,
    use_cache: bool = True,
) -> Decomposition:
    """Convex decomposition of the closed ``mesh`` (any frame/units; hulls come back in the same).

    Convex input -> its hull alone (report ``convex: true``); else CoACD with ``params``.
    Cached in ``cache_dir(cache)`` unless ``use_cache`` is False.
    """
    check_mesh(mesh, "fingertip outer mesh")
    key = mesh_key(mesh, params)
    path = cache_dir(cache) / f"{key}.npz"
    if use_cache and os.path.isfile(path):
        try:
            return _load(path)
        except (OSError, ValueError, KeyError):
            pass  # unreadable cache entry: rebuild it
    hull = watertight_hull(mesh.vertices)
    convex = abs(hull.volume - mesh.volume) <= params.convex_tol * mesh.volume
    hulls = [hull] if convex else _coacd(mesh, params)
    hulls = sorted(hulls, key=lambda h: tuple(np.round(h.center_mass, 7)))
    report = fidelity(mesh, hulls)
    report.update(
        convex=bool(convex),
        method="single convex hull (the shape is convex)" if convex else "coacd",
        params=params.to_dict(),
        coacd_version=_coacd_version(),
        key=key,
    )
    result = Decomposition(tuple(hulls), report)
    if use_cache:
        try:
            _save(path, result)
        except OSError:
            pass  # an unwritable cache folder only costs the next run the decomposition
    return result


def watertight_hull(points) -> trimesh.Trimesh:
    """Convex hull of ``points`` (n, 3; any unit) as a closed triangle mesh: trimesh's hull drops the
    zero-area triangles qhull returns for collinear points, leaving cracks; they are closed again by
    splitting the neighbouring faces (:func:`fingertips.common.close_slivers`; same vertices, same shape)."""
    h = trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))
    if h.is_watertight:
        return h
    return trimesh.Trimesh(np.asarray(h.vertices), close_slivers(h.vertices, h.faces), process=False)


def canonical_mesh(vertices, faces) -> trimesh.Trimesh:
    """The same triangle mesh (any unit) with vertices sorted by (x, y, z) and faces sorted, each starting at its
    smallest vertex index (orientation kept): equal surfaces give equal arrays whatever order a parallel
    algorithm (manifold3d) emitted them in."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    order = np.lexsort((v[:, 2], v[:, 1], v[:, 0]))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    f = rank[f]
    shift = np.argmin(f, axis=1)
    f = np.stack([f[np.arange(len(f)), (shift + k) % 3] for k in range(3)], axis=1)
    f = f[np.lexsort((f[:, 2], f[:, 1], f[:, 0]))]
    return trimesh.Trimesh(v[order], f, process=False)


def fidelity(mesh: trimesh.Trimesh, hulls: list[trimesh.Trimesh]) -> dict:
    """Fidelity of ``hulls`` to ``mesh``: counts, volumes (mesh units^3), sampled symmetric surface distance
    (mesh units) between the mesh surface and the outer surface of the hull union."""
    import manifold3d as m3d

    parts = [m3d.Manifold.hull_points(_sorted_points(h.vertices)) for h in hulls]
    union = m3d.Manifold.batch_boolean(parts, m3d.OpType.Add) if len(parts) > 1 else parts[0]
    union_volume = float(union.volume())
    surface = _outer_surface(union, hulls)
    a, _ = trimesh.sample.sample_surface(surface, SAMPLES, seed=0)
    b, _ = trimesh.sample.sample_surface(mesh, SAMPLES, seed=1)
    _, da, _ = trimesh.proximity.closest_point(mesh, a)
    _, db, _ = trimesh.proximity.closest_point(surface, b)
    d = np.concatenate([da, db])
    return {
        "n_hulls": len(hulls),
        "mesh_volume": float(mesh.volume),
        "union_volume": union_volume,
        "hull_volume_sum": float(sum(h.volume for h in hulls)),
        "volume_ratio": union_volume / float(mesh.volume),
        "surface_distance_mean": float(d.mean()),
        "surface_distance_max": float(d.max()),
    }


def _sorted_points(points) -> np.ndarray:
    """Points in (x, y, z) order: manifold3d's hull of equal point sets then does not depend on their order."""
    p = np.asarray(points, dtype=np.float64)
    return p[np.lexsort((p[:, 2], p[:, 1], p[:, 0]))]


def _outer_surface(union, hulls: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """The union's boundary without the double walls left where hulls touch exactly: a face is
    internal when a point just off it (along its normal) lies strictly inside some hull."""
    um = union.to_mesh()
    u = canonical_mesh(np.asarray(um.vert_properties, dtype=float)[:, :3], np.asarray(um.tri_verts))
    if len(hulls) == 1:
        return u
    eps = 1e-4 * float(np.linalg.norm(u.extents))  # ~4 um on a fingertip: bridges CoACD's hairline gaps
    probe = u.triangles_center + eps * u.face_normals
    internal = np.zeros(len(probe), dtype=bool)
    for h in hulls:
        n = h.face_normals
        off = np.einsum("ij,ij->i", n, h.triangles_center)
        internal |= ((probe @ n.T - off) < -1e-3 * eps).all(axis=1)
    return trimesh.Trimesh(u.vertices, u.faces[~internal], process=False)


def _coacd(mesh: trimesh.Trimesh, p: CoacdParams) -> list[trimesh.Trimesh]:
    import coacd

    coacd.set_log_level("error")
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=int)),
        threshold=p.threshold,
        max_convex_hull=p.max_convex_hull,
        preprocess_mode=p.preprocess_mode,
        resolution=p.resolution,
        mcts_nodes=p.mcts_nodes,
        mcts_iterations=p.mcts_iterations,
        mcts_max_depth=p.mcts_max_depth,
        seed=p.seed,
    )
    hulls = []
    for v, _faces in parts:
        hulls.append(watertight_hull(np.asarray(v, dtype=float)))
    if not hulls:
        raise HandModelError("CoACD returned no hulls for the fingertip outer mesh; valid: a closed solid mesh")
    return hulls


def _coacd_version() -> str:
    from fingertips.common import version_of

    return version_of("coacd") or "not installed"


def save_npz(path: Path, arrays: dict, hulls) -> None:
    """Write ``arrays`` plus each hull's vertices (``v<i>``, m) and faces (``f<i>``) to ``path`` atomically."""
    arrays = dict(arrays)
    for i, h in enumerate(hulls):
        arrays[f"v{i}"] = np.asarray(h.vertices, dtype=np.float64)
        arrays[f"f{i}"] = np.asarray(h.faces, dtype=np.int64)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _save(path: Path, d: Decomposition) -> None:
    save_npz(path, {"report": np.frombuffer(json_bytes(d.report), dtype=np.uint8)}, d.hulls)


def _load(path: Path) -> Decomposition:
    with np.load(path) as z:
        report = json.loads(bytes(z["report"]).decode())
        hulls = tuple(trimesh.Trimesh(z[f"v{i}"], z[f"f{i}"], process=False) for i in range(report["n_hulls"]))
    return Decomposition(hulls, report, cached=True)

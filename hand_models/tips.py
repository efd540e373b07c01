"""Everything a hand model needs from one fingertip design: visual mesh, collision hulls, inertial.

All in the Allegro tip frame, metres. Heavy work is cached twice: the decomposition by mesh bytes
(:mod:`hand_models.decompose`), and the whole :class:`TipGeometry` on disk keyed by the fingertip
spec, the CoACD parameters and a hash of the ``fingertips`` sources and tool versions, so a
rebuild neither decomposes nor rebuilds the fingertip solids.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

import fingertips as ft
from fingertips.common import json_bytes

from .decompose import CoacdParams, Decomposition, cache_dir, decompose, save_npz
from .inertia import Inertial, tip_inertial

FORMAT = 3  # bump when the cached content changes


@dataclass(frozen=True)
class TipGeometry:
    """One fingertip ready for splicing (tip frame, m): ``visual`` mesh, ``decomposition`` (hulls +
    fidelity report) and ``inertial`` (mass, com, inertia about the com)."""

    spec: ft.FingertipSpec
    visual: trimesh.Trimesh
    decomposition: Decomposition
    inertial: Inertial

    @property
    def hulls(self) -> tuple[trimesh.Trimesh, ...]:
        return self.decomposition.hulls


def outer_mesh(spec: ft.FingertipSpec) -> trimesh.Trimesh:
    """The outer shape of ``spec`` (tip frame, m). For the stock tip this is its convex hull: the stock
    shape is convex, and the stage-1 stock mesh carries an internal double wall at z = 0."""
    outer = ft.build(spec).meshes()["outer"]
    return outer.convex_hull if spec.kind == "stock" else outer


def tip_geometry(
    spec: ft.FingertipSpec, coacd: CoacdParams | None = None, cache=None, use_cache: bool = True
) -> TipGeometry:
    """Build (or fetch from the caches) the :class:`TipGeometry` of ``spec`` with CoACD ``coacd`` settings;
    ``cache`` is the cache folder (see :func:`hand_models.decompose.cache_dir`)."""
    return _tip_geometry(spec, coacd or CoacdParams(), None if cache is None else str(cache), use_cache)


@functools.lru_cache(maxsize=32)
def _tip_geometry(spec: ft.FingertipSpec, coacd: CoacdParams, cache: str | None, use_cache: bool) -> TipGeometry:
    path = cache_dir(cache) / f"tip_{tip_key(spec, coacd)}.npz"
    if use_cache and os.path.isfile(path):
        try:
            return _load(path, spec)
        except (OSError, ValueError, KeyError):
            pass  # unreadable entry: rebuild it
    outer = outer_mesh(spec)
    tip = TipGeometry(spec, outer, decompose(outer, coacd, cache, use_cache), tip_inertial(spec))
    if use_cache:
        try:
            _save(path, tip)
        except OSError:
            pass  # an unwritable cache folder only costs the next run the rebuild
    return tip


@functools.lru_cache(maxsize=1)
def _sources_hash() -> str:
    """sha256 of the fingertips package sources and the geometry tools' versions."""
    from fingertips.common import tool_versions

    h = hashlib.sha256()
    for p in sorted(Path(ft.__file__).parent.glob("*.py")):
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    for pkg, v in tool_versions("manifold3d", "trimesh", "coacd", "numpy").items():
        h.update(f"{pkg}={v}".encode())
    return h.hexdigest()


def tip_key(spec: ft.FingertipSpec, coacd: CoacdParams) -> str:
    """Cache key of a :class:`TipGeometry`: spec, CoACD parameters, sources and tool versions."""
    return hashlib.sha256(
        json_bytes({"spec": spec.to_dict(), "coacd": coacd.to_dict(), "src": _sources_hash(), "format": FORMAT})
    ).hexdigest()


def _save(path: Path, tip: TipGeometry) -> None:
    meta = {"report": tip.decomposition.report, "inertial": tip.inertial.to_dict()}
    arrays = {
        "meta": np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8),
        "visual_v": np.asarray(tip.visual.vertices, dtype=np.float64),
        "visual_f": np.asarray(tip.visual.faces, dtype=np.int64),
    }
    save_npz(path, arrays, tip.hulls)


def _load(path: Path, spec: ft.FingertipSpec) -> TipGeometry:
    with np.load(path) as z:
        meta = json.loads(bytes(z["meta"]).decode())
        report = meta["report"]
        hulls = tuple(trimesh.Trimesh(z[f"v{i}"], z[f"f{i}"], process=False) for i in range(report["n_hulls"]))
        visual = trimesh.Trimesh(z["visual_v"], z["visual_f"], process=False)
    i = meta["inertial"]
    inertial = Inertial(float(i["mass"]), tuple(i["com"]), tuple(tuple(r) for r in i["inertia"]))
    return TipGeometry(spec, visual, Decomposition(hulls, report, cached=True), inertial)

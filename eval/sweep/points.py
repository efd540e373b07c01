"""Stages 1-3 of one sweep point: fingertip geometry -> mold feasibility -> hand variant (CoACD).

:func:`prepare` builds the point's fingertip (stage 1), its full mold set with every stage-2 check (castable,
demoldable, walls, bed, trapped air: :func:`molds.make_mold`) and the evaluation hand variant with its
collision decomposition (stage 3, :func:`eval.sim.hands.hand_spec`, which fills the CoACD and tip caches the
episode workers then hit). A point that fails a stage is **infeasible**: its record keeps the stage and the
one-line reason, and it gets no episodes. Records are cached on disk (``$TIPCAST_CACHE/sweep``) keyed by the
spec, the mold parameters and the sources of the stages, so a warm re-run skips all three stages.

Times in the record are seconds of wall time in the process that ran the stage (0 on a cache hit).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
from pathlib import Path

import fingertips as ft
from fingertips.common import atomic_write_bytes, cache_root, json_bytes, tool_versions

from ..errors import EvalError

FORMAT = 1
STAGES = ("geometry", "molds", "coacd")


def cache_folder() -> Path:
    """``$TIPCAST_CACHE/sweep`` (else ``~/.cache/tipcast/sweep``)."""
    return cache_root() / "sweep"


@functools.lru_cache(maxsize=1)
def _sources_hash() -> str:
    """sha256 of the stage packages' sources (fingertips, molds, hand_models) and the geometry tools' versions."""
    import hand_models
    import molds

    h = hashlib.sha256()
    for pkg in (ft, molds, hand_models):
        root = Path(pkg.__file__).parent
        for p in sorted(root.rglob("*.py")):
            h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    for name, v in tool_versions("manifold3d", "trimesh", "coacd", "mujoco", "numpy").items():
        h.update(f"{name}={v}".encode())
    return h.hexdigest()


def record_key(spec: ft.FingertipSpec, params) -> str:
    return hashlib.sha256(
        json_bytes({"format": FORMAT, "spec": spec.to_dict(), "molds": params.to_dict(), "src": _sources_hash()})
    ).hexdigest()


def cached_record(kx: float, ky: float, params) -> dict | None:
    """The cached record of point (kx, ky), or None (also for a point whose spec is invalid: that is quick
    to find again)."""
    from ..sim.hands import pair_spec

    try:
        spec = pair_spec(kx, ky)
    except EvalError:
        return None
    path = cache_folder() / f"point-{record_key(spec, params)[:24]}.json"
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and rec.get("format") == FORMAT and rec.get("name") == spec.name else None


def prepare(kx: float, ky: float, params) -> dict:
    """Run stages 1-3 for point (kx, ky) (1/m) with mold parameters ``params``; returns its record:
    name, kx, ky, feasible, stage (where it failed, or None), reason, times (s per stage), mold (parting
    plane x, thinnest wall and parting-line clearance of the contact patch in m, silicone volume in m^3) and
    hulls (collision hulls per fingertip)."""
    import molds
    from hand_models import HandModelError

    from ..sim.hands import hand_spec, pair_name, pair_spec

    hit = cached_record(kx, ky, params)
    if hit is not None:
        return {**hit, "cached": True, "times": {s: 0.0 for s in STAGES}}
    rec = {
        "format": FORMAT,
        "name": pair_name(kx, ky),
        "kx": float(kx),
        "ky": float(ky),
        "feasible": False,
        "stage": None,
        "reason": None,
        "times": {s: 0.0 for s in STAGES},
        "mold": None,
        "hulls": None,
    }
    t0 = time.perf_counter()
    try:
        spec = pair_spec(kx, ky, what="fingertip")
        ft.build(spec).meshes()
    except (EvalError, ft.FingertipError) as exc:
        rec.update(stage="fingertip", reason=_line(exc))
        return rec  # an invalid spec is not cached: its check is instant
    t1 = time.perf_counter()
    rec["times"]["geometry"] = t1 - t0
    ok = True
    try:
        ms = molds.make_mold(spec, params)
        c = ms.checks
        rec["mold"] = {
            "parting_x": float(ms.parting_x),
            "min_wall": float(min(r["min_wall"] for r in c["parts"].values())),
            "silicone_volume": float(c["void"]["volume"]),
            "patch_clearance": float(c["demold"]["contact_patch_clearance"]),
        }
    except (molds.MoldError, ft.FingertipError) as exc:
        rec.update(stage="molds", reason=_line(exc))
        ok = False
    t2 = time.perf_counter()
    rec["times"]["molds"] = t2 - t1
    if ok:
        try:
            m = hand_spec(spec).compile()
            rec["hulls"] = sum(1 for i in range(m.ngeom) if (m.geom(i).name or "").startswith("ff_tip_collision"))
            rec.update(feasible=True)
        except HandModelError as exc:
            rec.update(stage="hand", reason=_line(exc))
        rec["times"]["coacd"] = time.perf_counter() - t2
    _store(spec, params, rec)
    return {**rec, "cached": False}


def _store(spec, params, rec: dict) -> None:
    path = cache_folder() / f"point-{record_key(spec, params)[:24]}.json"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, json_bytes(rec))
    except OSError:
        pass  # an unwritable cache only costs the next run the stages again


def _line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def prepare_job(args) -> dict:
    """Pool entry point: ``prepare(*args)`` in a worker process."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return prepare(*args)

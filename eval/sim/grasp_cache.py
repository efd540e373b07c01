"""Initial grasp cache (paper, "Initial grasp cache"), per (hand variant, object, tilt set), over candidates
shared by every fingertip.

Candidates (:mod:`eval.sim.candidates`) are perturbations of the canonical claw that do not depend on the
mounted fingertip: candidate c is the same start on every tip. Each fingertip closes the hand on each candidate
palm up and keeps the candidates that pass, in order (each rejected candidate counted under the first filter it
fails): ``far`` (an engaged fingertip farther than 0.1 m from the object centre), ``contacts`` (fewer than 3
fingertips touch), ``height`` (the object left the palm: moved > 20 mm while closing or sank below the palm
surface), ``tip_palm`` (a fingertip touches the palm), ``unstable@<tilt>`` (the hand-object system, rotated to
that palm tilt, does not hold the object for ``hold_s``: moved > 10 mm, turned > 0.3 rad or went unstable; the
tilts are checked in order and the first failure ends the check). The paper rotates each configuration in 90
deg steps and keeps grasps stable at all of them; we check the palm tilts 0, 90, 180 and 270 deg about the tilt
axis (:func:`eval.sim.scene.palm_rotation`) plus every tilt of the set the cache serves. Only grasps stable at
every checked tilt are used (:meth:`GraspSet.stable_grasps`); there is no fallback.

Built in chunks of :data:`CHUNK` candidates, each stored on disk as JSON keyed by a hash of every input (hand
model MJCF, object, tilts, physics, filter and candidate settings, seed, the chunk's range): chunks build in
parallel (:func:`grasp_chunk`, one job each), an interrupted build resumes at the first missing chunk, and a
larger set reuses the chunks of a smaller one with the same seed. A grasp is xi = [q_h, p_o, q_o] (23 values,
F_h) plus the 16 joint targets it was closed with, and carries its candidate index.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

import fingertips as ft
from fingertips.common import atomic_write_bytes, cache_root, json_bytes, sha256_json

from ..errors import EvalError
from .candidates import Candidate, CandidateSettings, candidates
from .episode import TASK_AXIS_H, GraspState
from .objects import ObjectSpec
from .runner import muted_warnings
from .scene import PhysicsSpec, Scene, palm_rotation

CACHE_VERSION = 5
#: Palm tilts (deg) every cached grasp must survive, besides the tilts of the grid it serves.
CHECK_TILTS = (0.0, 90.0, 180.0, 270.0)
#: Candidates per chunk (one build job, one file).
CHUNK = 50
#: Most candidates one set may have.
MAX_CANDIDATES = 100000


@dataclass(frozen=True)
class CacheSettings:
    """Filter settings: closing time (s), hold time per tilt (s), stability bounds (m, rad), proximity bound (m)
    and the minimum number of fingertips in contact (capped at the fingers the canonical grasp engages)."""

    close_s: float = 0.6
    hold_s: float = 1.0
    max_shift: float = 0.01
    max_turn: float = 0.3
    max_tip_distance: float = 0.1
    min_contacts: int = 3

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass
class GraspSet:
    """The candidates of one (fingertip, object) that passed the static filters: their grasps, their candidate
    indices and whether each is stable at every checked tilt; ``rejected`` counts the others by first failed
    filter."""

    key: str
    grasps: list[GraspState]
    candidates: list[int]
    stable: list[bool]
    rejected: dict[str, int]
    n_candidates: int
    label: str = ""
    from_disk: bool = False
    paths: list[str] = field(default_factory=list)

    def all_stable(self) -> list[int]:
        """Positions (in :attr:`grasps`) of the grasps stable at every checked tilt."""
        return [i for i, ok in enumerate(self.stable) if ok]

    def stable_grasps(self) -> list[GraspState]:
        """The grasps stable at every checked tilt, by candidate index (possibly none)."""
        return [self.grasps[i] for i in self.all_stable()]

    def stable_candidates(self) -> list[int]:
        """Candidate indices of :meth:`stable_grasps` (ascending)."""
        return [self.candidates[i] for i in self.all_stable()]

    def by_candidate(self) -> dict[int, GraspState]:
        """Candidate index -> stable grasp."""
        return {self.candidates[i]: self.grasps[i] for i in self.all_stable()}

    @property
    def kept_fraction(self) -> float:
        """Fraction of the candidates stable at every checked tilt."""
        return len(self.all_stable()) / self.n_candidates if self.n_candidates else math.nan

    def summary_line(self) -> str:
        rej = ", ".join(f"{k} {v}" for k, v in self.rejected.items() if v) or "none"
        src = "read from the disk cache" if self.from_disk else "built and cached"
        return (
            f"{self.label}: {len(self.all_stable())}/{self.n_candidates} candidates stable at all tilts "
            f"({len(self.grasps)} pass the static filters; rejected: {rej}; {src})"
        )

    def to_dict(self) -> dict:
        return {
            "version": CACHE_VERSION,
            "key": self.key,
            "label": self.label,
            "n_candidates": self.n_candidates,
            "grasps": [[c, *g.to_list(), *(g.ctrl or g.q)] for c, g in zip(self.candidates, self.grasps)],
            "stable": self.stable,
            "rejected": self.rejected,
        }

    @classmethod
    def from_dict(cls, d: dict, path=None) -> GraspSet:
        """Inverse of :meth:`to_dict`; KeyError/ValueError/TypeError on a malformed record."""
        if d.get("version") != CACHE_VERSION:
            raise ValueError(f"grasp cache version {d.get('version')!r}")
        gs, cs = [], []
        for v in d["grasps"]:
            g = GraspState.from_list(v[1:24])
            gs.append(GraspState(g.q, g.obj_pos, g.obj_quat, tuple(float(x) for x in v[24:40])))
            cs.append(int(v[0]))
        stable = [bool(x) for x in d["stable"]]
        if len(stable) != len(gs):
            raise ValueError("stable mask and grasps differ in length")
        return cls(
            d["key"],
            gs,
            cs,
            stable,
            {k: int(v) for k, v in d["rejected"].items()},
            int(d["n_candidates"]),
            d.get("label", ""),
            True,
            [str(path)] if path else [],
        )


def merge(parts: list[GraspSet], key: str, label: str) -> GraspSet:
    """The union of chunk sets (in candidate order)."""
    grasps, cands, stable, rejected = [], [], [], {}
    for p in parts:
        grasps += p.grasps
        cands += p.candidates
        stable += p.stable
        for k, v in p.rejected.items():
            rejected[k] = rejected.get(k, 0) + v
    return GraspSet(
        key,
        grasps,
        cands,
        stable,
        rejected,
        sum(p.n_candidates for p in parts),
        label,
        all(p.from_disk for p in parts),
        [q for p in parts for q in p.paths],
    )


def default_cache_dir() -> Path:
    """``$TIPCAST_CACHE/grasps``, else ``~/.cache/tipcast/grasps`` (as hand_models' CoACD cache)."""
    return cache_root() / "grasps"


def cache_key(
    tip: ft.FingertipSpec,
    obj: ObjectSpec,
    tilts,
    physics: PhysicsSpec,
    task_axis_h,
    seed: int,
    settings: CacheSettings,
    cand: CandidateSettings,
    model_xml: str,
    lo: int = 0,
    hi: int = 0,
) -> str:
    """sha256 of every input of the candidates [lo, hi) of a grasp set (lo = hi = 0: the set's identity)."""
    return sha256_json(
        {
            "version": CACHE_VERSION,
            "tip": tip.to_dict(),
            "object": obj.to_dict(),
            "tilts": checked_tilts(tilts),
            "physics": physics.to_dict(),
            "task_axis": [float(v) for v in task_axis_h],
            "seed": int(seed),
            "settings": settings.to_dict(),
            "candidates": cand.to_dict(),
            "model": model_xml,
            "range": [lo, hi],
        }
    )


def chunks(n_candidates: int) -> list[tuple[int, int]]:
    """The candidate ranges [lo, hi) a set of ``n_candidates`` is built in."""
    return [(lo, min(lo + CHUNK, n_candidates)) for lo in range(0, n_candidates, CHUNK)]


class _Setup:
    """What every chunk of one grasp set shares: the fingertip, the compiled tilt-0 model and the set's key."""

    def __init__(self, tip, obj, tilts, physics, task_axis_h, seed, settings, cand, cache_dir, hand):
        from .hands import fingertip_spec, geometry_spec, hand_spec
        from .scene import build_spec

        self.tip = fingertip_spec(tip)
        self.obj, self.tilts, self.physics, self.task_axis_h = obj, tilts, physics, task_axis_h
        self.seed, self.settings, self.cand = seed, settings, cand
        self.spec = build_spec(hand_spec(self.tip) if hand is None else hand.mjspec(), obj, 0.0, physics)
        self.xml = self.spec.to_xml()
        self.geometry = geometry_spec(self.tip)
        self.key = cache_key(self.geometry, obj, tilts, physics, task_axis_h, seed, settings, cand, self.xml)
        self.folder = Path(cache_dir) if cache_dir else default_cache_dir()
        self.label = f"{self.tip.name}/{obj.name}"
        self._scene: Scene | None = None

    def chunk_key(self, lo: int, hi: int) -> str:
        return cache_key(
            self.geometry,
            self.obj,
            self.tilts,
            self.physics,
            self.task_axis_h,
            self.seed,
            self.settings,
            self.cand,
            self.xml,
            lo,
            hi,
        )

    def path(self, lo: int, hi: int) -> Path:
        return self.folder / f"grasps-{self.obj.name}-{self.key[:16]}-{lo:06d}-{hi:06d}.json"

    def scene(self) -> Scene:
        if self._scene is None:
            self._scene = Scene(self.spec.compile(), self.obj, 0.0, self.physics, self.tip)
        return self._scene

    def load(self, lo: int, hi: int) -> GraspSet | None:
        path = self.path(lo, hi)
        if not path.is_file():
            return None
        try:
            d = json.loads(path.read_text())
            if d.get("key") == self.chunk_key(lo, hi):
                return GraspSet.from_dict(d, path)
        except (OSError, ValueError, KeyError, TypeError, IndexError):
            pass  # a damaged or foreign file is rebuilt
        return None

    def build(self, lo: int, hi: int, on_candidate=None) -> GraspSet:
        scene = self.scene()
        cands = candidates(scene, hi, self.seed, self.cand, self.task_axis_h)[lo:hi]
        with muted_warnings():
            gs = build_grasp_set(scene, self.tilts, cands, self.settings, on_candidate, self.task_axis_h)
        gs.key = self.chunk_key(lo, hi)
        data = json_bytes(gs.to_dict())
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(self.path(lo, hi), data)
        except OSError:
            pass  # an unwritable cache folder only costs the next run the rebuild
        out = GraspSet.from_dict(json.loads(data))  # exactly what a later load returns (JSON keeps 12 digits)
        out.from_disk, out.paths = False, [str(self.path(lo, hi))]
        return out


def _check(n_candidates: int) -> None:
    if not isinstance(n_candidates, int) or isinstance(n_candidates, bool) or not (1 <= n_candidates <= MAX_CANDIDATES):
        raise EvalError(f"cache candidates = {n_candidates!r}; valid: 1..{MAX_CANDIDATES}")


def grasp_set(
    tip,
    obj: ObjectSpec,
    tilts,
    physics: PhysicsSpec = PhysicsSpec(),
    task_axis_h=TASK_AXIS_H,
    n_candidates: int = 1000,
    seed: int = 0,
    cache_dir=None,
    settings: CacheSettings = CacheSettings(),
    on_candidate: Callable[[int], None] | None = None,
    hand=None,
    cand: CandidateSettings = CandidateSettings(),
) -> GraspSet:
    """The grasp set of fingertip ``tip`` on ``obj`` over candidates 0 .. n_candidates-1 (``seed``): every chunk
    read from the disk cache or built and stored there. ``hand``: a :class:`eval.sim.variants.HandRef` (a variant
    folder evaluated as written) instead of the embedded hand.

    The key holds the fingertip's geometry, not its name (:func:`eval.sim.hands.geometry_spec`), so a preset and
    the same curvature pair given as numbers share one cache entry."""
    _check(n_candidates)
    setup = _Setup(tip, obj, tilts, physics, task_axis_h, seed, settings, cand, cache_dir, hand)
    parts = [setup.load(lo, hi) or setup.build(lo, hi, on_candidate) for lo, hi in chunks(n_candidates)]
    return merge(parts, setup.key, setup.label)


def grasp_chunk(
    tip,
    obj: ObjectSpec,
    tilts,
    physics: PhysicsSpec = PhysicsSpec(),
    task_axis_h=TASK_AXIS_H,
    n_candidates: int = 1000,
    chunk: int = 0,
    seed: int = 0,
    cache_dir=None,
    settings: CacheSettings = CacheSettings(),
    hand=None,
    cand: CandidateSettings = CandidateSettings(),
) -> dict:
    """Build (or find) chunk ``chunk`` of :func:`grasp_set`'s set in the disk cache: one parallel job of a cache
    build. Returns {"label", "lo", "hi" (candidates lo .. hi-1), "stable" (how many), "built" (False: read)}."""
    _check(n_candidates)
    ranges = chunks(n_candidates)
    if not (0 <= chunk < len(ranges)):
        raise EvalError(f"chunk = {chunk}; valid: 0..{len(ranges) - 1}")
    setup = _Setup(tip, obj, tilts, physics, task_axis_h, seed, settings, cand, cache_dir, hand)
    lo, hi = ranges[chunk]
    gs = setup.load(lo, hi)
    built = gs is None
    gs = gs or setup.build(lo, hi)
    return {"label": setup.label, "lo": lo, "hi": hi, "stable": len(gs.all_stable()), "built": built}


def chunk_line(rec: dict) -> str:
    """One line of a :func:`grasp_chunk` result."""
    src = "built" if rec["built"] else "read from the disk cache"
    return (
        f"{rec['label']} candidates {rec['lo']}-{rec['hi'] - 1}: {rec['stable']}/{rec['hi'] - rec['lo']} stable ({src})"
    )


def cell_lines(recs: list[dict]) -> list[str]:
    """Per (fingertip, object), in first-seen order, one line summing its :func:`grasp_chunk` results."""
    cells: dict[str, list[dict]] = {}
    for r in recs:
        cells.setdefault(r["label"], []).append(r)
    out = []
    for label, rs in cells.items():
        n, ok, built = sum(r["hi"] - r["lo"] for r in rs), sum(r["stable"] for r in rs), sum(r["built"] for r in rs)
        if built == len(rs):
            src = "built and cached"
        elif built:
            src = f"{built} of {len(rs)} chunks built, the rest read from the disk cache"
        else:
            src = "read from the disk cache"
        out.append(f"{label}: {ok}/{n} candidates stable at all tilts ({src})")
    return out


def checked_tilts(tilts) -> list[float]:
    """The palm tilts (deg, sorted) a grasp set checks: :data:`CHECK_TILTS` plus ``tilts`` (mod 360)."""
    return sorted({float(t) % 360.0 for t in tilts} | set(CHECK_TILTS))


def _tilt_gravity(tilt: float) -> np.ndarray:
    """World gravity for the tilt-0 model that equals gravity at palm tilt ``tilt`` in F_h."""
    g = np.array([0.0, 0.0, -9.81])
    return palm_rotation(0.0) @ palm_rotation(tilt).T @ g


def build_grasp_set(
    scene: Scene,
    tilts,
    cands: list[Candidate],
    settings: CacheSettings = CacheSettings(),
    on_candidate=None,
    task_axis_h=TASK_AXIS_H,
) -> GraspSet:
    """Close the hand of ``scene`` (a tilt-0 scene; other tilts by rotating gravity) on each candidate and filter
    (see the module doc)."""
    from .canonical import cached_claw_pose

    m = scene.model
    d = mujoco.MjData(m)
    check = checked_tilts(tilts)
    names = ["far", "contacts", "height", "tip_palm"] + [f"unstable@{t:g}" for t in check]
    rejected = dict.fromkeys(names, 0)
    kept: list[GraspState] = []
    kept_c: list[int] = []
    stable: list[bool] = []
    engaged = cached_claw_pose(scene, task_axis_h).engaged
    min_contacts = max(1, min(settings.min_contacts, sum(engaged)))
    g0 = m.opt.gravity.copy()
    close_steps = int(round(settings.close_s / m.opt.timestep))
    hold_steps = int(round(settings.hold_s / m.opt.timestep))
    for cand in cands:
        q_t, p_obj = np.asarray(cand.q_t), np.asarray(cand.obj_pos)
        m.opt.gravity[:] = g0
        scene.set_state(d, np.asarray(cand.q_open), p_obj, np.asarray(cand.obj_quat))
        d.ctrl[scene.act_ids] = q_t
        w0 = scene.warnings(d)
        mujoco.mj_step(m, d, close_steps)
        if on_candidate:
            on_candidate(cand.index)
        p_h, quat_h = scene.object_pose_h(d)
        tip_pos, _ = scene.tip_frames(d)
        mask, _ = scene.tip_contacts(d)
        far = np.linalg.norm(tip_pos - d.xpos[scene.obj_body], axis=1)[list(engaged)] > settings.max_tip_distance
        if np.any(far):
            rejected["far"] += 1
            continue
        if mask.sum() < min_contacts:
            rejected["contacts"] += 1
            continue
        if np.linalg.norm(p_h - p_obj) > 0.02 or p_h[0] < scene.palm_top or scene.warnings(d) != w0:
            rejected["height"] += 1
            continue
        if scene.tip_palm_contact(d):
            rejected["tip_palm"] += 1
            continue
        grasp = GraspState(
            tuple(float(x) for x in scene.joint_pos(d)),
            tuple(float(x) for x in p_h),
            tuple(float(x) for x in quat_h),
            tuple(float(x) for x in q_t),
        )
        failed = None
        for t in check:  # the first tilt that drops it ends the check
            m.opt.gravity[:] = _tilt_gravity(t)
            scene.set_state(d, np.asarray(grasp.q), p_h, quat_h)
            d.ctrl[scene.act_ids] = q_t
            w0 = scene.warnings(d)
            r0 = d.xmat[scene.obj_body].reshape(3, 3).copy()
            x0 = d.xpos[scene.obj_body].copy()
            mujoco.mj_step(m, d, hold_steps)
            turn = np.arccos(np.clip((np.trace(d.xmat[scene.obj_body].reshape(3, 3) @ r0.T) - 1) / 2, -1, 1))
            shift = np.linalg.norm(d.xpos[scene.obj_body] - x0)
            if not (scene.warnings(d) == w0 and shift < settings.max_shift and turn < settings.max_turn):
                failed = t
                break
        m.opt.gravity[:] = g0
        kept.append(grasp)
        kept_c.append(cand.index)
        stable.append(failed is None)
        if failed is not None:
            rejected[f"unstable@{failed:g}"] += 1
    return GraspSet("", kept, kept_c, stable, rejected, len(cands))


__all__ = [
    "CHUNK",
    "CacheSettings",
    "GraspSet",
    "build_grasp_set",
    "cache_key",
    "cell_lines",
    "chunk_line",
    "chunks",
    "default_cache_dir",
    "grasp_chunk",
    "grasp_set",
]

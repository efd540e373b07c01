"""Initial grasp cache (paper, "Initial grasp cache"), per (hand variant, object, tilt set).

Candidates: perturb the canonical grasp q (U[-noise, noise] rad per joint), open the fingers, place the object
(canonical pose + small offset + random spin about its axis), close on it palm up. Filters, in order (each
rejected candidate is counted under the first filter it fails):
``far`` (an engaged fingertip farther than 0.1 m from the object centre), ``contacts`` (fewer than 3 fingertips touch),
``height`` (the object left the palm: moved > 20 mm while closing or sank below the palm surface),
``tip_palm`` (a fingertip touches the palm), ``unstable@<tilt>`` (the hand-object system, rotated to that
palm tilt, does not hold the object for ``hold_s``: moved > 10 mm, turned > 0.3 rad or went unstable).
The paper rotates each configuration in 90 deg steps and keeps grasps stable at all of them; we check the
palm tilts 0, 90, 180 and 270 deg about the tilt axis (:func:`eval.sim.scene.palm_rotation`) plus every tilt of
the set the cache serves. Only grasps stable at every checked tilt are used (:meth:`GraspSet.stable_grasps`);
there is no fallback to grasps stable at fewer tilts or to a repeated canonical grasp.

Stored on disk as JSON keyed by a hash of all inputs (hand model MJCF, object, tilts, physics, settings).
A grasp is xi = [q_h, p_o, q_o] (23 values, F_h) plus the 16 initial joint targets it was closed with.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

import fingertips as ft
from fingertips.common import atomic_write_bytes, cache_root, json_bytes, sha256_json

from .canonical import FLEXION, cached_claw_pose, canonical_grasp, task_frame
from .episode import TASK_AXIS_H, GraspState
from .frames import axis_angle, mat_to_quat, quat_to_mat
from .objects import ObjectSpec
from .runner import muted_warnings
from .scene import PhysicsSpec, Scene, palm_rotation

CACHE_VERSION = 4
#: Palm tilts (deg) every cached grasp must survive, besides the tilts of the grid it serves.
CHECK_TILTS = (0.0, 90.0, 180.0, 270.0)


@dataclass(frozen=True)
class CacheSettings:
    """Generation settings: joint noise on the canonical grasp targets (rad), finger opening before closing
    (rad), closing time (s), hold time per tilt (s), stability bounds (m, rad), proximity bound (m), minimum
    fingertip contacts (capped at the number of fingers the canonical grasp engages), object position noise
    (m, across the task axis) and spin noise about it (rad; boxes keep a face up: k * 90 deg plus this)."""

    joint_noise: float = 0.05
    open_by: float = 0.3
    close_s: float = 0.6
    hold_s: float = 1.0
    max_shift: float = 0.01
    max_turn: float = 0.3
    max_tip_distance: float = 0.1
    min_contacts: int = 3
    pos_noise: float = 0.003
    box_spin: float = 0.15

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass
class GraspSet:
    """Cached grasps; ``stable`` maps tilt (deg, as text) to a per-grasp stability mask."""

    key: str
    grasps: list[GraspState]
    stable: dict[str, list[bool]]
    rejected: dict[str, int]
    n_candidates: int
    label: str = ""
    from_disk: bool = False
    path: str | None = None

    def all_stable(self) -> list[int]:
        return [i for i in range(len(self.grasps)) if all(m[i] for m in self.stable.values())]

    def stable_grasps(self) -> list[GraspState]:
        """The grasps stable at every checked tilt (possibly none: the grid then reports the cell)."""
        return [self.grasps[i] for i in self.all_stable()]

    def summary_line(self) -> str:
        rej = ", ".join(f"{k} {v}" for k, v in self.rejected.items() if v) or "none"
        src = "read from the disk cache" if self.from_disk else "built and cached"
        return (
            f"{self.label}: {len(self.all_stable())}/{self.n_candidates} grasps stable at all tilts "
            f"({len(self.grasps)} pass the static filters; rejected: {rej}; {src})"
        )

    def to_dict(self) -> dict:
        return {
            "version": CACHE_VERSION,
            "key": self.key,
            "label": self.label,
            "n_candidates": self.n_candidates,
            "grasps": [g.to_list() + list(g.ctrl or g.q) for g in self.grasps],
            "stable": self.stable,
            "rejected": self.rejected,
        }

    @classmethod
    def from_dict(cls, d: dict, path=None) -> GraspSet:
        gs = []
        for v in d["grasps"]:
            g = GraspState.from_list(v[:23])
            gs.append(GraspState(g.q, g.obj_pos, g.obj_quat, tuple(float(x) for x in v[23:39])))
        return cls(d["key"], gs, d["stable"], d["rejected"], d["n_candidates"], d.get("label", ""), True, path)


def default_cache_dir() -> Path:
    """``$TIPCAST_CACHE/grasps``, else ``~/.cache/tipcast/grasps`` (as hand_models' CoACD cache)."""
    return cache_root() / "grasps"


def cache_key(
    tip: ft.FingertipSpec,
    obj: ObjectSpec,
    tilts,
    physics: PhysicsSpec,
    task_axis_h,
    n_candidates: int,
    seed: int,
    settings: CacheSettings,
    model_xml: str,
) -> str:
    """sha256 of every input of a grasp set."""
    return sha256_json(
        {
            "version": CACHE_VERSION,
            "tip": tip.to_dict(),
            "object": obj.to_dict(),
            "tilts": checked_tilts(tilts),
            "physics": physics.to_dict(),
            "task_axis": list(task_axis_h),
            "n": n_candidates,
            "seed": seed,
            "settings": settings.to_dict(),
            "model": model_xml,
        }
    )


def grasp_set(
    tip,
    obj: ObjectSpec,
    tilts,
    physics: PhysicsSpec = PhysicsSpec(),
    task_axis_h=TASK_AXIS_H,
    n_candidates: int = 24,
    seed: int = 0,
    cache_dir=None,
    settings: CacheSettings = CacheSettings(),
    on_candidate: Callable[[int], None] | None = None,
    hand=None,
) -> GraspSet:
    """Load the grasp set for these inputs from the disk cache, or build and store it. ``hand``: a
    :class:`eval.sim.variants.HandRef` (a variant folder evaluated as written) instead of the embedded hand.

    The key holds the fingertip's geometry, not its name (:func:`eval.sim.hands.geometry_spec`), so a preset and
    the same curvature pair given as numbers share one cache entry."""
    from .hands import fingertip_spec, geometry_spec, hand_spec
    from .scene import build_spec

    tip = fingertip_spec(tip)
    spec = build_spec(hand_spec(tip) if hand is None else hand.mjspec(), obj, 0.0, physics)
    key = cache_key(geometry_spec(tip), obj, tilts, physics, task_axis_h, n_candidates, seed, settings, spec.to_xml())
    folder = Path(cache_dir) if cache_dir else default_cache_dir()
    path = folder / f"grasps-{obj.name}-{key[:16]}.json"
    label = f"{tip.name}/{obj.name}"
    if path.is_file():
        try:
            d = json.loads(path.read_text())
            if d.get("key") == key:
                gs = GraspSet.from_dict(d, str(path))
                gs.label = label
                return gs
        except (json.JSONDecodeError, KeyError):
            pass
    scene = Scene(spec.compile(), obj, 0.0, physics, tip)
    with muted_warnings():
        gs = build_grasp_set(scene, tilts, task_axis_h, n_candidates, seed, settings, on_candidate)
    gs.key, gs.label, gs.path = key, label, str(path)
    folder.mkdir(parents=True, exist_ok=True)
    data = json_bytes(gs.to_dict())
    atomic_write_bytes(path, data)
    # use exactly what a later load returns (JSON keeps 12 significant digits): same grasps either way
    out = GraspSet.from_dict(json.loads(data), str(path))
    out.from_disk = False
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
    task_axis_h=TASK_AXIS_H,
    n_candidates: int = 24,
    seed: int = 0,
    settings: CacheSettings = CacheSettings(),
    on_candidate=None,
) -> GraspSet:
    """Generate and filter candidates in ``scene`` (a tilt-0 scene; other tilts by rotating gravity).
    Candidate 0 is the canonical grasp itself; the others perturb its joint targets, the object position and
    its spin about the task axis (seeded by (seed, candidate))."""
    m = scene.model
    d = mujoco.MjData(m)
    check = checked_tilts(tilts)
    names = ["far", "contacts", "height", "tip_palm"] + [f"unstable@{t:g}" for t in check]
    rejected = {n: 0 for n in names}
    kept: list[GraspState] = []
    stable: dict[str, list[bool]] = {f"{t:g}": [] for t in check}
    canon = canonical_grasp(scene, task_axis_h)
    p_can, q_can = np.asarray(canon.obj_pos), np.asarray(canon.obj_quat)
    engaged = cached_claw_pose(scene, task_axis_h).engaged
    min_contacts = max(1, min(settings.min_contacts, sum(engaged)))
    flex = [j for j in FLEXION if engaged[j // 4]]
    a, u1, u2 = task_frame(task_axis_h)
    g0 = m.opt.gravity.copy()
    close_steps = int(round(settings.close_s / m.opt.timestep))
    hold_steps = int(round(settings.hold_s / m.opt.timestep))
    for c in range(n_candidates):
        rng = np.random.default_rng([seed, c])
        q_t = np.asarray(canon.ctrl, float) + (
            rng.uniform(-settings.joint_noise, settings.joint_noise, 16) if c else 0.0
        )
        q_t = np.clip(q_t, scene.q_low, scene.q_high)
        q_open = q_t.copy()
        q_open[flex] -= settings.open_by
        q_open = np.clip(q_open, scene.q_low, scene.q_high)
        if scene.obj.shape == "box":
            spin = (
                (0.5 * np.pi * int(rng.integers(0, 4)) + rng.uniform(-settings.box_spin, settings.box_spin))
                if c
                else 0.0
            )
        else:
            spin = rng.uniform(0, 2 * np.pi) if c else 0.0
        p_obj = p_can + (rng.uniform(-settings.pos_noise, settings.pos_noise, 2) @ np.array([a, u2])) * (c > 0)
        q_obj = mat_to_quat(axis_angle(a, spin) @ quat_to_mat(q_can))
        m.opt.gravity[:] = g0
        scene.set_state(d, q_open, p_obj, q_obj)
        d.ctrl[scene.act_ids] = q_t
        w0 = scene.warnings(d)
        mujoco.mj_step(m, d, close_steps)
        if on_candidate:
            on_candidate(c)
        p_h, quat_h = scene.object_pose_h(d)
        tip_pos, _ = scene.tip_frames(d)
        mask, _ = scene.tip_contacts(d)
        if np.any(np.linalg.norm(tip_pos - d.xpos[scene.obj_body], axis=1)[list(engaged)] > settings.max_tip_distance):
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
        ok = {}
        for t in check:
            m.opt.gravity[:] = _tilt_gravity(t)
            scene.set_state(d, np.asarray(grasp.q), p_h, quat_h)
            d.ctrl[scene.act_ids] = q_t
            w0 = scene.warnings(d)
            r0 = d.xmat[scene.obj_body].reshape(3, 3).copy()
            x0 = d.xpos[scene.obj_body].copy()
            mujoco.mj_step(m, d, hold_steps)
            turn = np.arccos(np.clip((np.trace(d.xmat[scene.obj_body].reshape(3, 3) @ r0.T) - 1) / 2, -1, 1))
            ok[t] = bool(
                scene.warnings(d) == w0
                and np.linalg.norm(d.xpos[scene.obj_body] - x0) < settings.max_shift
                and turn < settings.max_turn
            )
        m.opt.gravity[:] = g0
        for t in check:
            stable[f"{t:g}"].append(ok[t])
        kept.append(grasp)
        bad = [t for t in check if not ok[t]]
        if bad:
            rejected[f"unstable@{bad[0]:g}"] += 1
    return GraspSet("", kept, stable, rejected, n_candidates)


__all__ = ["CacheSettings", "GraspSet", "build_grasp_set", "canonical_grasp", "default_cache_dir", "grasp_set"]

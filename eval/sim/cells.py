"""The scenes and grasp sets of one set-up, each built once and kept: the per-process cache of every job that
runs episodes (the grid's workers, :mod:`eval.experiment.worker`; the tuner's, :mod:`eval.policies.tuning`).

A cell is one (fingertip, object): its scenes, one per palm tilt (deg), and its grasp set (the disk-cached
stable grasps, :func:`eval.sim.grasp_cache.grasp_set`). Reusing a scene changes no result: every episode
starts from ``mj_resetData`` and a seed of its own.
"""

from __future__ import annotations

from collections.abc import Mapping

from .episode import TASK_AXIS_H
from .grasp_cache import GraspSet, grasp_chunk, grasp_set
from .objects import ObjectSpec
from .scene import PhysicsSpec, Scene


class Cells:
    """Scenes (by fingertip name, object name, tilt in deg) and grasp sets (by fingertip name, object name).

    ``tips``: fingertip name -> fingertip item or FingertipSpec; ``objects``: object name -> ObjectSpec;
    ``hands``: fingertip name -> :class:`eval.sim.variants.HandRef` for the fingertips evaluated on a variant
    folder (the others on the embedded hand). The grasp sets are checked at ``tilts`` (deg) for rotation about
    ``task_axis_h`` (F_h), from ``n_candidates`` candidates drawn with ``seed``, stored in ``cache_dir``."""

    def __init__(
        self,
        tips: Mapping,
        objects: Mapping[str, ObjectSpec],
        physics: PhysicsSpec = PhysicsSpec(),
        tilts=(0.0,),
        task_axis_h=TASK_AXIS_H,
        n_candidates: int = 1000,
        seed: int = 0,
        cache_dir: str | None = None,
        hands: Mapping | None = None,
    ):
        self.tips, self.objects, self.physics = dict(tips), dict(objects), physics
        self.tilts, self.task_axis_h, self.n_candidates, self.seed = tilts, task_axis_h, n_candidates, seed
        self.cache_dir = cache_dir
        self.hands = dict(hands or {})
        self._scenes: dict = {}
        self._grasp_sets: dict = {}

    def scene(self, tip: str, obj: str, tilt: float) -> Scene:
        """The scene of fingertip ``tip`` holding ``obj`` at palm tilt ``tilt`` (deg), built on first use."""
        key = (tip, obj, tilt)
        if key not in self._scenes:
            self._scenes[key] = Scene.create(
                self.tips[tip], self.objects[obj], tilt, self.physics, hand=self.hands.get(tip)
            )
        return self._scenes[key]

    def grasp_set(self, tip: str, obj: str) -> GraspSet:
        """The grasp set of cell (``tip``, ``obj``): loaded from the disk cache or built there, on first use."""
        key = (tip, obj)
        if key not in self._grasp_sets:
            self._grasp_sets[key] = grasp_set(
                self.tips[tip],
                self.objects[obj],
                self.tilts,
                self.physics,
                self.task_axis_h,
                n_candidates=self.n_candidates,
                seed=self.seed,
                cache_dir=self.cache_dir,
                hand=self.hands.get(tip),
            )
        return self._grasp_sets[key]

    def grasp_chunk(self, tip: str, obj: str, chunk: int) -> dict:
        """Build (or find) chunk ``chunk`` of cell (``tip``, ``obj``)'s grasp set in the disk cache (one parallel
        job of a cache build); its summary (:func:`eval.sim.grasp_cache.grasp_chunk`)."""
        return grasp_chunk(
            self.tips[tip],
            self.objects[obj],
            self.tilts,
            self.physics,
            self.task_axis_h,
            n_candidates=self.n_candidates,
            chunk=chunk,
            seed=self.seed,
            cache_dir=self.cache_dir,
            hand=self.hands.get(tip),
        )

"""The hand-orientation curriculum: random hand orientations within a bound that grows 0 -> 45 -> 90 -> 180 deg.

The training scene keeps the hand palm up in its own world (the evaluation's tilt-0 scene) and turns gravity
instead, as :mod:`eval.sim.grasp_cache` does for palm tilts: rotating the whole hand-object system by R (world)
equals keeping it and applying gravity R^T g. :func:`sample_rotation` draws R (axis uniform on the sphere, angle
U[-theta_max, theta_max]); :class:`Curriculum` decides theta_max from the smoothed success rate.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.frames import axis_angle
from .settings import CurriculumSettings

GRAVITY = np.array([0.0, 0.0, -9.81])  # m/s^2, world


def sample_rotation(rng: np.random.Generator, max_angle_deg: float) -> np.ndarray:
    """A rotation (3 x 3) about an axis uniform on S^2 by an angle uniform in [-max, max] (deg); identity at 0."""
    if max_angle_deg <= 0.0:
        return np.eye(3)
    axis = rng.normal(size=3)
    while np.linalg.norm(axis) < 1e-9:  # measure-zero, but never divide by zero
        axis = rng.normal(size=3)
    angle = math.radians(float(rng.uniform(-max_angle_deg, max_angle_deg)))
    return axis_angle(axis / np.linalg.norm(axis), angle)


def rotated_gravity(rotation: np.ndarray) -> np.ndarray:
    """World gravity (m/s^2) of the fixed-hand scene equal to turning the hand-object system by ``rotation``."""
    return np.asarray(rotation, float).T @ GRAVITY


class Curriculum:
    """Stage state of the curriculum (see :class:`CurriculumSettings`): ``stage``, ``ema`` (smoothed success rate;
    None before the first window), ``stage_steps`` (env steps spent in the current stage)."""

    def __init__(self, settings: CurriculumSettings = CurriculumSettings()):
        self.settings = settings
        self.stage = 0
        self.ema: float | None = None
        self.stage_steps = 0

    @property
    def max_angle_deg(self) -> float:
        """The orientation bound theta_max of the current stage (deg)."""
        return float(self.settings.angles_deg[self.stage])

    @property
    def last(self) -> bool:
        return self.stage >= len(self.settings.angles_deg) - 1

    def update(self, steps: int, successes: int, episodes: int) -> bool:
        """Account for ``steps`` env steps and the ``episodes`` finished in them (``successes`` of which made a full
        turn); returns True when the stage advanced. The EMA folds in one window's success rate per call with
        episodes; a window without finished episodes leaves it unchanged."""
        s = self.settings
        self.stage_steps += int(steps)
        if episodes > 0:
            rate = successes / episodes
            self.ema = rate if self.ema is None else s.beta * self.ema + (1.0 - s.beta) * rate
        if self.last:
            return False
        hit = self.ema is not None and self.ema > s.targets[self.stage] and self.stage_steps >= s.min_steps
        if hit or self.stage_steps >= s.cap_steps:
            self.stage += 1
            self.stage_steps = 0
            self.ema = None  # a new stage starts its own estimate (harder orientations)
            return True
        return False

    def state(self) -> dict:
        return {"stage": self.stage, "ema": self.ema, "stage_steps": self.stage_steps}

    def load(self, d: dict) -> None:
        self.stage, self.ema, self.stage_steps = int(d["stage"]), d["ema"], int(d["stage_steps"])


__all__ = ["Curriculum", "GRAVITY", "rotated_gravity", "sample_rotation"]

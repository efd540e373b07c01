"""Shared fixtures for the eval tests: real MuJoCo scenes from hand_models (embedded model)."""

import pytest

from eval.sim.canonical import canonical_grasp
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.scene import Scene


@pytest.fixture(scope="session")
def cyl_scene():
    return Scene.create("stock", PRESET_OBJECTS["cylinder"], 0.0)


@pytest.fixture(scope="session")
def cyl_grasp(cyl_scene):
    return canonical_grasp(cyl_scene)

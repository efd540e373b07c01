"""Fixtures of the RL tests: a small training grasp set (cache seed 1, few candidates) shared by the session."""

import pytest

from eval.rl.settings import EnvSettings

#: Few grasp-cache candidates keep the session's cache build short; candidate 0 is the canonical grasp.
SMALL = dict(cache_candidates=4, cap_s=1.0)


@pytest.fixture(scope="session")
def small_settings() -> EnvSettings:
    return EnvSettings(**SMALL)


@pytest.fixture(scope="session")
def grasps(small_settings):
    from eval.rl.env import training_grasps

    gs = training_grasps(small_settings)
    assert gs
    return gs

"""Hand-orientation curriculum: stage advance by EMA and cap, orientation sampling, gravity equivalence."""

import numpy as np
import pytest

from eval.rl.curriculum import Curriculum, rotated_gravity, sample_rotation
from eval.rl.settings import CurriculumSettings
from eval.sim.frames import rotvec
from eval.sim.grasp_cache import _tilt_gravity
from eval.sim.scene import R_WH0, palm_rotation


def test_advances_on_ema_after_min_steps_then_on_cap_and_stays_at_the_last_stage():
    c = Curriculum(CurriculumSettings(targets=(0.5, 0.5, 0.5), beta=0.5, min_steps=100, cap_steps=1000))
    assert c.max_angle_deg == 0.0
    assert not c.update(50, 10, 10)  # EMA 1.0 > 0.5 but too few steps in the stage
    assert c.update(60, 10, 10)  # 110 steps: advance
    assert c.stage == 1 and c.max_angle_deg == 45.0 and c.ema is None and c.stage_steps == 0
    assert not c.update(200, 0, 10)  # EMA 0: stays
    assert not c.update(200, 10, 10)  # EMA 0.5, not above the target
    assert c.ema == pytest.approx(0.5)
    assert c.update(700, 0, 0) and c.stage == 2  # the per-stage cap
    c.update(1000, 0, 1)
    assert c.stage == 3 and c.max_angle_deg == 180.0
    assert not c.update(10**6, 5, 5) and c.stage == 3
    s = c.state()
    d = Curriculum(c.settings)
    d.load(s)
    assert d.state() == s


def test_sampled_rotations_stay_within_the_bound():
    rng = np.random.default_rng(0)
    assert np.array_equal(sample_rotation(rng, 0.0), np.eye(3))
    angles = [np.degrees(np.linalg.norm(rotvec(sample_rotation(rng, 45.0)))) for _ in range(200)]
    assert max(angles) <= 45.0 + 1e-9 and max(angles) > 30.0


def test_turning_gravity_equals_the_palm_tilt_of_the_grasp_cache():
    for tilt in (45.0, 90.0, 180.0):
        r_u = palm_rotation(tilt) @ R_WH0.T  # the world rotation taking the palm-up hand to this tilt
        np.testing.assert_allclose(rotated_gravity(r_u), _tilt_gravity(tilt), atol=1e-12)


def test_bad_curriculum_settings_are_refused():
    from eval import EvalError

    with pytest.raises(EvalError, match="targets"):
        CurriculumSettings(targets=(0.5,))
    with pytest.raises(EvalError, match="angles"):
        CurriculumSettings(angles_deg=(0.0, 200.0), targets=(0.5,))

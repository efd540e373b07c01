"""The palm tilt has two mechanisms: the evaluation's scene turns the hand in a gravity-down world; the grasp
cache and the RL environment keep the palm-up model and turn gravity instead (one compiled model checks every
tilt). They are the same physics in the hand frame: held grasps must move the same way under both."""

import numpy as np
import pytest

from eval.sim.canonical import canonical_grasp
from eval.sim.grasp_cache import _tilt_gravity
from eval.sim.interface import HoldPolicy
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.runner import EpisodeSpec, run_episode
from eval.sim.scene import Scene


@pytest.mark.parametrize("tilt", [90.0, 180.0])
def test_turning_the_palm_and_turning_gravity_agree_in_the_hand_frame(tilt):
    obj = PRESET_OBJECTS["cylinder"]
    turned = Scene.create("stock", obj, tilt)
    upright = Scene.create("stock", obj, 0.0)
    upright.model.opt.gravity[:] = _tilt_gravity(tilt)
    grasp = canonical_grasp(upright)
    spec = EpisodeSpec(cap_s=1.0, settle_s=0.0)
    a = run_episode(turned, HoldPolicy(), grasp, seed=0, spec=spec)
    b = run_episode(upright, HoldPolicy(), grasp, seed=0, spec=spec)
    moved = np.linalg.norm(a.obj_pos_h[-1] - a.obj_pos_h[0])
    assert moved > 1e-4  # gravity does move the held can (the comparison is not trivially 0 = 0)
    np.testing.assert_allclose(a.obj_pos_h, b.obj_pos_h, atol=2e-4)  # m, F_h, every control step
    dots = np.abs(np.sum(a.obj_quat_h * b.obj_quat_h, axis=1))
    assert np.degrees(2 * np.arccos(np.clip(dots, -1, 1))).max() < 0.5
    assert a.summary["termination"] == b.summary["termination"]

"""The paper's reward terms against hand-computed values."""

import math

import numpy as np
import pytest

from eval import EvalError
from eval.rl.reward import GqScale, ema_scale, psi, regularisers, step_reward, task_term
from eval.rl.settings import RewardWeights
from eval.sim.quality import grasp_quality


def test_psi_is_the_clipped_scaled_margin():
    assert psi(3e-4, 20.0, 1e-4, 0.5) == pytest.approx(20 * 2e-4)  # 0.004
    assert psi(0.0, 20.0, 1e-4, 0.5) == pytest.approx(-0.002)  # degenerate grasps are penalised
    assert psi(1.0, 20.0, 1e-4, 0.5) == 0.5 and psi(-1.0, 1.0, 1e-4, 0.5) == -0.5  # bounded by r_max


def test_ema_scale_bounds_and_value():
    assert ema_scale(0.01, 0.1) == pytest.approx(0.1 / (1e-6 + 0.01))  # 9.999
    assert ema_scale(0.0, 0.1) == 20.0 and ema_scale(1.0, 0.1) == 0.1


def test_gq_scale_ema_by_hand():
    s = GqScale(beta=0.97, eps=1e-4, m_star=0.1)
    assert s.update(2e-4) == 20.0 and s.m_bar == pytest.approx(1e-4)  # starts at the first value
    got = s.update(1.0001)
    m = 0.97 * 1e-4 + 0.03 * 1.0
    assert s.m_bar == pytest.approx(m) and got == pytest.approx(0.1 / (1e-6 + m))  # 3.3225


def test_task_term_signs():
    n = np.array([0.0, -1.0, 0.0])
    assert task_term(2.0 * n, n, 1.0, 0.3) == pytest.approx(4.0)  # the commanded way: + alpha w^2
    assert task_term(-2.0 * n, n, 1.0, 0.3) == 0.0  # the wrong way: no reward
    assert task_term([1.0, 0.0, 0.0], n, 1.0, 0.3) == pytest.approx(-0.3)  # off axis: - alpha_perp |w|^2
    assert task_term([1.0, -2.0, 0.0], n, 1.0, 0.3) == pytest.approx(4.0 - 0.3)


def test_lambda_is_frame_invariant_and_zero_below_three_contacts():
    """The env computes lambda_min from world-frame offsets: a rotation of every offset leaves it unchanged."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    for k in (3, 4):
        r = rng.uniform(-0.04, 0.04, (k, 3))
        R = Rotation.random(random_state=k).as_matrix()
        assert grasp_quality(r @ R) == pytest.approx(grasp_quality(r), rel=1e-9, abs=1e-15)
        assert grasp_quality(r) > 1e-6
    assert grasp_quality(np.array([[0.01, 0, 0], [0, 0.02, 0]])) < 1e-15


def test_regularisers_and_composite():
    reg = regularisers([0.1, 0.0, 0.0], [1.0, 2.0], [1.0, 1.0], [0.5, -0.5], [2.0, 1.0], 0.05)
    assert reg == pytest.approx({"vel": 0.01, "pose": 1.0, "tau": 0.5, "work": (1.0 + 0.5) * 0.05})
    w = RewardWeights()
    n = np.array([0.0, -1.0, 0.0])
    t = step_reward(w, 1.0 * n, n, 3e-4, GqScale(), reg, dropped=False)
    assert t.task == pytest.approx(1.0) and t.gq == pytest.approx(10.0 * 20 * 2e-4)
    assert t.total == pytest.approx(1.0 + 0.04 - 0.01 - 0.3 - 0.05 - 0.075)
    off = step_reward(RewardWeights(gq=False), 1.0 * n, n, 3e-4, None, reg, dropped=True)
    assert off.gq == 0.0 and off.drop == 0.0  # drop penalty 0 by default: the paper's reward
    assert step_reward(RewardWeights(drop_penalty=2.0), n, n, 0.0, GqScale(), reg, True).drop == -2.0


@pytest.mark.parametrize("key", ["alpha_par", "beta_gq", "lambda_work"])
def test_nan_or_negative_weight_is_refused_by_name(key):
    from eval.errors import opt

    for bad in (math.nan, -1.0, math.inf):
        with pytest.raises(EvalError, match=f"^{key} = ") as err:
            RewardWeights(**{key: bad})
        assert err.value.args[0].startswith(opt(key))  # the option place cli.py spells --alpha-par


def test_gq_scale_defaults_are_the_papers_and_the_ema_by_hand():
    """beta 0.97, m* 0.1 (paper): m_1 = |0.0101 - 1e-4| = 0.01 -> s = 0.1 / 0.010001; then x = 0.5:
    m_2 = 0.97 * 0.01 + 0.03 * 0.5 = 0.0247 -> s = 0.1 / 0.024701."""
    s = GqScale()
    assert s.update(0.0101) == pytest.approx(0.1 / (1e-6 + 0.01), rel=1e-9)
    assert s.update(0.5001) == pytest.approx(0.1 / (1e-6 + 0.97 * 0.01 + 0.03 * 0.5), rel=1e-9)
    assert s.m_bar == pytest.approx(0.0247, rel=1e-9)


def test_task_term_penalises_the_off_axis_speed_squared_in_either_direction():
    n = np.array([0.0, -1.0, 0.0])
    assert task_term([-2.0, 0.0, 0.0], n, 1.0, 0.3) == pytest.approx(-0.3 * 4.0)
    assert task_term([0.0, 0.0, -3.0], n, 1.0, 0.3) == pytest.approx(-0.3 * 9.0)


def test_step_reward_terms_one_by_one():
    reg = {"vel": 0.5, "pose": 2.0, "tau": 3.0, "work": 4.0}
    w = RewardWeights(drop_penalty=2.0)
    n = np.array([0.0, -1.0, 0.0])
    t = step_reward(w, 0.0 * n, n, 3e-4, GqScale(), reg)  # not dropped by default
    assert t.drop == 0.0 and t.lam == 3e-4 and t.scale == 20.0
    assert t.vel == pytest.approx(-w.lambda_vel * 0.5) and t.pose == pytest.approx(-w.lambda_pose * 2.0)
    assert t.tau == pytest.approx(-w.lambda_tau * 3.0) and t.work == pytest.approx(-w.lambda_work * 4.0)
    off = step_reward(RewardWeights(gq=False), n, n, 3e-4, None, reg)
    assert off.scale == 0.0 and off.gq == 0.0 and off.lam == 3e-4
    assert t.to_dict() == {  # the names curves.csv and the env's info["terms"] use
        "task": t.task,
        "gq": t.gq,
        "vel": t.vel,
        "pose": t.pose,
        "tau": t.tau,
        "work": t.work,
        "drop": 0.0,
        "lambda": 3e-4,
        "gq_scale": 20.0,
        "total": t.total,
    }
    assert off.to_dict()["gq_scale"] == 0.0 and off.to_dict()["total"] == pytest.approx(off.total)

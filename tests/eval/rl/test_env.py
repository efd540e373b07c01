"""The Gymnasium environment over the evaluation's episode loop: checker, spaces, determinism, vector forms."""

from dataclasses import replace

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from eval.rl.env import RotationEnv
from eval.rl.settings import N_PRIVILEGED, EnvSettings, PushSettings
from eval.rl.vec import BatchEnv, ProcBatchEnv
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.runner import Episode, muted_warnings
from eval.sim.scene import Scene


def test_gymnasium_env_checker_passes(small_settings, grasps):
    check_env(RotationEnv(small_settings, grasps), skip_render_check=True)


def test_observations_rewards_and_determinism(small_settings, grasps):
    env = RotationEnv(small_settings, grasps)
    obs, info = env.reset(seed=3)
    assert obs["policy"].shape == (32,) and obs["privileged"].shape == (N_PRIVILEGED,)
    assert np.all(np.abs(obs["policy"]) <= 1.05)  # normalised joints and targets
    mass = obs["privileged"][19]
    assert 0.01 <= mass <= 0.25  # the paper's mass range, seen by the critic only
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (20, 16))
    rewards = []
    for a in acts:
        obs, r, te, tr, info = env.step(a)
        rewards.append(r)
        assert set(info["terms"]) >= {"task", "gq", "vel", "pose", "tau", "work", "total"}
        assert info["terms"]["total"] == pytest.approx(r)
        if te or tr:
            assert info["episode"]["termination"] in ("timeout", "fell", "displaced", "unstable")
            break
    env.reset(seed=3)
    again = [env.step(a)[1] for a in acts[: len(rewards)]]
    assert again == rewards  # same seed, same actions: same rewards


def test_orientation_bound_turns_gravity(small_settings, grasps):
    env = RotationEnv(small_settings, grasps)
    env.reset(seed=0)
    np.testing.assert_allclose(env.scene.model.opt.gravity, [0, 0, -9.81])
    env.set_max_angle(180.0)
    env.reset(seed=0)
    assert np.linalg.norm(env.scene.model.opt.gravity) == pytest.approx(9.81)
    assert not np.allclose(env.scene.model.opt.gravity, [0, 0, -9.81])


def test_the_episode_loop_without_recording_steps_the_same(grasps):
    scene = Scene.create("stock", PRESET_OBJECTS["cylinder"], 0.0)
    from eval.rl.env import policy_spec

    pspec = policy_spec(EnvSettings())[0]
    acts = np.random.default_rng(1).uniform(-1, 1, (10, 16))
    finals = []
    with muted_warnings():
        for record in (True, False):
            ep = Episode(scene, pspec, grasps[0], 5, data=None, record=record)
            for a in acts:
                ep.step(a)
            finals.append((ep.data.qpos.copy(), [p is not None for p in ep.last_contacts[0]]))
    np.testing.assert_array_equal(finals[0][0], finals[1][0])
    np.testing.assert_array_equal(finals[0][1], finals[1][1])


def test_batch_env_autoresets_in_the_same_step(grasps):
    settings = EnvSettings(cache_candidates=4, cap_s=0.1, push=PushSettings(probability=1.0))
    venv = BatchEnv(settings, 2, grasps)
    obs, _ = venv.reset(seed=0)
    assert obs["policy"].shape == (2, 32)
    ends = []
    for _ in range(3):
        obs, rew, term, trunc, info = venv.step(np.zeros((2, 16)))
        ends += info["episodes"]
        assert info["final_obs"]["policy"].shape == (2, 32) and info["terms"]["total"].shape == (2,)
    assert len(ends) >= 2 and {e["env"] for e in ends} == {0, 1}  # 2-step episodes, restarted in place
    venv.close()


def test_worker_processes_step_like_the_in_process_batch(grasps):
    settings = EnvSettings(cache_candidates=4, cap_s=1.0)
    acts = np.random.default_rng(2).uniform(-1, 1, (3, 2, 16))
    local = BatchEnv(settings, 2, grasps)
    procs = ProcBatchEnv(settings, 1, 2, grasps)
    try:
        a, _ = local.reset(seed=7)
        b, _ = procs.reset(seed=7)
        np.testing.assert_array_equal(a["privileged"], b["privileged"])
        for act in acts:
            ra = local.step(act)[1]
            rb = procs.step(act)[1]
            np.testing.assert_array_equal(ra, rb)
    finally:
        local.close()
        procs.close()


def test_reward_terms_are_the_papers_formulas_on_the_simulated_state(small_settings, grasps):
    """Each reward term recomputed from the simulator state with the appendix's formulas (the grasp quality in the
    hand frame, as the paper states it: the env's world-frame value must equal it, lambda_min is frame-invariant)."""
    from eval.sim.quality import grasp_quality

    env = RotationEnv(replace(small_settings, residual="builtin"), grasps)  # the gait keeps >= 3 tips on the can
    env.reset(seed=4)
    sc, d, w = env.scene, env.data, env.weights
    lams = []
    for a in np.random.default_rng(2).uniform(-0.1, 0.1, (15, 16)):
        _, _, te, tr, info = env.step(a)
        t = info["terms"]
        if "vel" not in t:  # an unstable step: the drop penalty only
            break
        b, k = sc.obj_body, sc.obj_dofadr
        vel = d.qvel[k : k + 6]
        omega = d.xmat[b].reshape(3, 3) @ vel[3:]
        on = float(omega @ env.axis_w)
        task = w.alpha_par * max(0.0, on) ** 2 - w.alpha_perp * max(0.0, float(omega @ omega) - on * on)
        mask, cp = sc.tip_contacts(d)
        lam = grasp_quality((cp[mask] - d.xipos[b]) @ sc.R_wh) if mask.sum() > 2 else 0.0
        tau, dq = d.actuator_force[sc.act_ids], d.qpos[sc.qadr] - np.asarray(env._q_cache)
        ref = {
            "task": task,
            "lambda": lam,
            "vel": -w.lambda_vel * float(vel[:3] @ vel[:3]),
            "pose": -w.lambda_pose * float(dq @ dq),
            "tau": -w.lambda_tau * float(tau @ tau),
            "work": -w.lambda_work * float(np.abs(tau) @ np.abs(d.qvel[sc.dofadr])) * env.episode.dt,
        }
        for key, value in ref.items():
            assert t[key] == pytest.approx(value, rel=1e-9, abs=1e-15), key
        lams.append(lam)
        if te or tr:
            break
    assert sum(lam > 0 for lam in lams) >= 5  # the grasp-quality path ran (three or more tips in contact)

"""Real MuJoCo rollouts: terminations, determinism, recorded quantities, randomisation."""

import numpy as np
import pytest

from eval.sim.interface import HoldPolicy, PolicySpec
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.runner import EpisodeSpec, GraspState, Randomization, run_episode
from eval.sim.scene import Scene, palm_rotation

SHORT = EpisodeSpec(cap_s=2.0)


class SinePolicy:
    """Open-loop joint wiggle around the grasp (uses the time observation; deterministic per seed)."""

    def __init__(self):
        self.spec = PolicySpec("sine", obs_fields=("time",), action_mode="default_plus_scaled", action_scale=0.05)
        self.phase = np.zeros(16)

    def reset(self, seed, q_grasp):
        self.phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, 16)

    def act(self, obs):
        return np.sin(2 * np.pi * 1.0 * obs[0] + self.phase)


def test_palm_tilt_frames():
    np.testing.assert_allclose(palm_rotation(0) @ [1, 0, 0], [0, 0, 1], atol=1e-12)  # palm up
    np.testing.assert_allclose(palm_rotation(180) @ [1, 0, 0], [0, 0, -1], atol=1e-12)  # palm down
    assert abs((palm_rotation(90) @ [1, 0, 0])[2]) < 1e-12  # palm sideways
    np.testing.assert_allclose(palm_rotation(37) @ [0, 0, 1], palm_rotation(0) @ [0, 0, 1], atol=1e-12)  # tilt axis
    # at 90 deg gravity pulls along the task axis (+y of the hand): the paper's off-axis load
    np.testing.assert_allclose(palm_rotation(90).T @ [0, 0, -1], [0, 1, 0], atol=1e-12)


def test_hold_episode_records_everything(cyl_scene, cyl_grasp):
    r = run_episode(cyl_scene, HoldPolicy(), cyl_grasp, seed=0, spec=SHORT)
    s = r.summary
    assert s["termination"] == "timeout" and s["duration"] == pytest.approx(2.0)
    n = len(r.t)
    assert n == 41 and r.t[1] == pytest.approx(0.05)  # 20 Hz control
    assert r.obj_quat_h.shape == (n, 4) and r.tip_points.shape == (n, 4, 3) and r.quality.shape == (n,)
    assert abs(s["rot_turns"]) < 0.05 and not s["success"]  # holding is not rotating
    assert r.tip_mask.sum(axis=1).min() >= 3  # the claw grasp touches with >= 3 tips
    assert s["q_mean"] > 0
    # contact points lie on the fingertip, near the tip-frame origin (stock tip radius 12 mm)
    pts = r.tip_points[r.tip_mask]
    assert np.all(np.linalg.norm(pts, axis=1) < 0.02)
    # landing: every contact is classified, fractions per finger sum to 1 where it touched
    land = s["landing"]
    assert land["regions"] == ["patch", "end", "side", "back"]
    for frac, t in zip(land["fractions"], land["contact_time"]):
        assert (abs(sum(frac) - 1.0) < 1e-6) if t > 0 else sum(frac) == 0
    assert land["patch_fraction"] > 0.5  # the claw presses the pads on the can


def test_same_seed_same_numbers_and_seed_matters(cyl_scene, cyl_grasp):
    spec = EpisodeSpec(cap_s=1.5, grasp_noise=0.02, randomization=Randomization())
    a = run_episode(cyl_scene, SinePolicy(), cyl_grasp, seed=7, spec=spec)
    b = run_episode(cyl_scene, SinePolicy(), cyl_grasp, seed=7, spec=spec)
    c = run_episode(cyl_scene, SinePolicy(), cyl_grasp, seed=8, spec=spec)
    assert a.summary == b.summary
    np.testing.assert_array_equal(a.cum_turns, b.cum_turns)
    assert a.summary["rot_turns"] != c.summary["rot_turns"]
    rnd = a.summary["randomization"]
    assert 0.01 <= rnd["mass"] <= 0.25 and 0.3 <= rnd["friction"] <= 3.0 and 2.9 <= rnd["kp"] <= 3.1
    # the model is put back to nominal at the next episode
    run_episode(cyl_scene, HoldPolicy(), cyl_grasp, seed=0, spec=EpisodeSpec(cap_s=0.1))
    assert cyl_scene.model.body_mass[cyl_scene.obj_body] == pytest.approx(0.017)


def test_drop_is_marked_fell():
    scene = Scene.create("stock", PRESET_OBJECTS["ball"], 180.0)  # palm down, fingers open: nothing holds it
    open_hand = GraspState(tuple([0.0] * 12 + [0.3, 0.0, 0.0, 0.0]), (0.05, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
    r = run_episode(scene, HoldPolicy(), open_hand, seed=0, spec=EpisodeSpec(cap_s=5.0, settle_s=0.0))
    assert r.summary["termination"] == "fell"
    assert r.summary["duration"] < 0.5 and not r.summary["success"]


def test_blow_up_is_marked_unstable_not_raised(cyl_scene, cyl_grasp):
    # object started 60 mm deep inside the palm: the stiff contact ejects it violently
    deep = GraspState(cyl_grasp.q, (cyl_scene.palm_top + 0.028 - 0.06, 0.0, -0.018), cyl_grasp.obj_quat)
    r = run_episode(cyl_scene, HoldPolicy(), deep, seed=0, spec=EpisodeSpec(cap_s=2.0, settle_s=0.0))
    assert r.summary["termination"] == "unstable"
    assert not r.summary["success"]


def test_recorded_contacts_match_the_per_state_contacts(cyl_scene, cyl_grasp):
    """The runner keeps raw contacts and classifies them once at the end: every sample's in-contact mask and mean
    contact point equal what Scene.tip_contacts returns on that state, and normals point into the object."""
    from eval.sim.interface import check_policy
    from eval.sim.runner import Episode, muted_warnings

    pol = SinePolicy()
    with muted_warnings():
        ep = Episode(cyl_scene, check_policy(pol), cyl_grasp, seed=3, spec=EpisodeSpec(cap_s=1.0))
        pol.reset(ep.policy_seed, ep.policy_grasp)
        live = [cyl_scene.tip_contacts(ep.data)]
        while not ep.done:
            ep.step(pol.act(ep.obs))
            live.append(cyl_scene.tip_contacts(ep.data))
        r = ep.result()
    assert len(live) == len(r.t) and r.tip_mask.any()
    for k, (mask, pts) in enumerate(live):
        np.testing.assert_array_equal(r.tip_mask[k], mask)
        tip_pos_w, world_R_tip = cyl_scene.tip_frames(ep.data) if k == len(live) - 1 else (None, None)
        if tip_pos_w is not None and mask.any():  # the last sample, in its tip frames
            want = np.einsum("kji,kj->ki", world_R_tip, pts - tip_pos_w)
            np.testing.assert_allclose(r.tip_points[k][mask], want[mask], atol=1e-12)
    steps, tips, pos_w, normal_w = ep._tip_contacts()
    np.testing.assert_allclose(np.linalg.norm(normal_w, axis=1), 1.0, atol=1e-9)  # unit, into the object
    centre = np.asarray([ep._rec["com"][k] for k in steps])
    assert np.all(np.einsum("ni,ni->n", centre - pos_w, normal_w) > 0)


def test_one_state_and_a_recording_average_contacts_with_the_same_bits(cyl_scene, cyl_grasp):
    """Scene.tip_contacts (one state, Python floats) and per_sample_contacts (a recording, np.bincount) are one
    arithmetic: equal bits on every state of an episode, NaN where a fingertip has no contact."""
    from eval.sim.interface import check_policy
    from eval.sim.runner import Episode, muted_warnings
    from eval.sim.scene import per_sample_contacts

    pol = SinePolicy()
    seen = 0
    with muted_warnings():
        ep = Episode(cyl_scene, check_policy(pol), cyl_grasp, seed=5, spec=EpisodeSpec(cap_s=1.0))
        pol.reset(ep.policy_seed, ep.policy_grasp)
        while not ep.done:
            d = ep.data
            mask, pts = cyl_scene.tip_contacts(d)
            con = d.contact
            keep, tips, _ = cyl_scene.tip_object_rows(con.geom, con.frame)
            want_mask, want_pts = per_sample_contacts(1, np.zeros(len(tips), np.int64), tips, con.pos[keep])
            np.testing.assert_array_equal(mask, want_mask[0])
            np.testing.assert_array_equal(pts, want_pts[0])  # NaN == NaN here
            seen += int(mask.sum() >= 2)
            ep.step(pol.act(ep.obs))
    assert seen > 0


def test_per_sample_contacts_means_by_hand():
    from eval.sim.runner import per_sample_contacts

    steps = np.array([0, 0, 2, 2, 2])
    tips = np.array([1, 1, 0, 3, 3])
    pos = np.array([[0, 0, 0], [2, 4, 6], [1, 1, 1], [1, 0, 0], [0, 1, 0]], float)
    mask, pts = per_sample_contacts(3, steps, tips, pos)
    assert mask.tolist() == [[False, True, False, False], [False] * 4, [True, False, False, True]]
    np.testing.assert_array_equal(pts[0, 1], [1, 2, 3])
    np.testing.assert_array_equal(pts[2, 3], [0.5, 0.5, 0])
    assert np.isnan(pts[1]).all() and np.isnan(pts[0, 0]).all()


class _ListSine(SinePolicy):
    """SinePolicy returning Python lists (the loop's fast path) or lists of ints (the array path)."""

    def __init__(self, as_ints: bool = False):
        super().__init__()
        self.as_ints = as_ints

    def act(self, obs):
        a = super().act(obs)
        return [int(round(x)) for x in a] if self.as_ints else a.tolist()


def test_list_actions_run_the_same_episode_as_arrays(cyl_scene, cyl_grasp):
    """An action given as a list of floats skips the array conversion; ints and arrays take it. Same numbers."""
    spec = EpisodeSpec(cap_s=1.0)
    a = run_episode(cyl_scene, SinePolicy(), cyl_grasp, seed=3, spec=spec)
    b = run_episode(cyl_scene, _ListSine(), cyl_grasp, seed=3, spec=spec)
    assert a.summary == b.summary
    np.testing.assert_array_equal(a.obj_pos_h, b.obj_pos_h)

    class _IntArray(SinePolicy):
        def act(self, obs):
            return np.round(super().act(obs)).astype(int)

    c = run_episode(cyl_scene, _ListSine(as_ints=True), cyl_grasp, seed=3, spec=spec)
    d = run_episode(cyl_scene, _IntArray(), cyl_grasp, seed=3, spec=spec)
    assert c.summary == d.summary and c.summary != a.summary

"""The shipped built-in gait policy: it loads, respects the joint limits and rotates the can palm up, both ways.

Runs real MuJoCo episodes through the eval runner on the embedded stock-fingertip Allegro (no Menagerie files).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from eval import EvalError
from eval.objects import PRESET_OBJECTS
from eval.policies import builtin, load_policy
from eval.policy import JOINT_NAMES, check_policy
from eval.runner import EpisodeSpec, run_episode
from eval.scene import Q_CANONICAL, Scene
from eval.grasp_cache import canonical_grasp, grasp_set
from eval import tune

CAP_S = 10.0
SEEDS = (0, 1, 2)
# Measured with the shipped file on these seeds: +1.72 / +1.97 / +1.89 turns (direction +1) and
# -1.51 / -1.66 / -1.57 (direction -1) in 10 s. The threshold sits well inside both that and the bar
# (>= 1 turn per 35 s episode on average, ~0.29 turns per 10 s).
MIN_TURNS_10S = 0.5
MIN_CUBOID_TURNS = 0.15


@pytest.fixture(scope="module")
def scene():
    return Scene.create("stock", PRESET_OBJECTS["cylinder"], 0.0)


def _episodes(scene, policy, direction=1):
    grasp = canonical_grasp(scene)
    spec = EpisodeSpec(cap_s=CAP_S, direction=direction, grasp_noise=0.02)
    return [run_episode(scene, policy, grasp, seed, spec).summary for seed in SEEDS]


def test_file_is_complete_and_frozen_around_the_canonical_grasp():
    d = json.loads(builtin.DEFAULT_PATH.read_text())
    assert d["version"] in builtin.READS_VERSIONS and d["control_hz"] == 20.0
    assert d["joint_order"] == list(JOINT_NAMES)
    assert np.allclose(d["q0_rad"], Q_CANONICAL)
    assert set(d["gaits"]) == {"+1", "-1"}
    prov = d["provenance"]
    assert prov["seed"] == 0 and prov["fingertip"] == "stock" and prov["reproducible"] is True
    assert [r["direction"] for r in prov["directions"]] == [1, -1]
    for r in prov["directions"]:
        assert r["evaluations"] == prov["evals_per_direction"]
    # the cuboid runs the +1 gait plus the corner reflex, picked by the proprioceptive classifier (no stage 2)
    assert set(d["object_gaits"]) == {"+1"} and set(d["object_gaits"]["+1"]) == {"cuboid"}
    box = builtin.Gait.from_dict(d["object_gaits"]["+1"]["cuboid"])
    plus = builtin.Gait.from_dict(d["gaits"]["+1"])
    assert box.reflex_gain == tune.REFLEX_GAIN and box.reflex_threshold == tune.REFLEX_THRESHOLD
    assert box.to_vector().tolist() == plus.to_vector().tolist() and not box.stiffness
    assert set(d["classifier"]["labels"]) == {"cylinder", "cuboid", "ball"}
    (rec,) = prov["object_gaits"]
    assert rec["object"] == "cuboid" and rec["reflex_gain"] == tune.REFLEX_GAIN


def test_interface_and_registry():
    pol = load_policy("builtin")  # the eval registry's default policy, shape-checked
    assert isinstance(pol, builtin.GaitPolicy) and pol.direction == 1
    spec = check_policy(pol)
    assert spec.action_mode == "absolute" and spec.control_hz == 20.0
    assert builtin.load(direction=-1).gait != pol.gait


def test_outputs_stay_within_joint_limits(scene):
    assert np.allclose(builtin.JOINT_RANGES[:, 0], scene.q_low)
    assert np.allclose(builtin.JOINT_RANGES[:, 1], scene.q_high)
    rng = np.random.default_rng(0)
    starts = [Q_CANONICAL, scene.q_low, scene.q_high, rng.uniform(scene.q_low, scene.q_high)]
    for direction in (1, -1):
        pol = builtin.load(direction=direction)
        for q in starts:
            pol.reset(0, q)
            out = np.array([pol.act(np.zeros(pol.spec.n_obs)) for _ in range(int(35 * pol.control_hz))])
            assert out.shape[1] == 16 and np.isfinite(out).all()
            assert (out >= scene.q_low - 1e-12).all() and (out <= scene.q_high + 1e-12).all()
            assert np.ptp(out, axis=0).max() > 0.05  # it does move


def test_rotates_the_can_palm_up_in_the_commanded_direction(scene):
    fwd = _episodes(scene, builtin.load(direction=1))
    rev = _episodes(scene, builtin.load(direction=-1))
    rot_f = np.array([s["rot_turns"] for s in fwd])  # about +x (the runner's direction +1 axis)
    rot_r = np.array([s["rot_turns"] for s in rev])
    assert rot_f.mean() > MIN_TURNS_10S, rot_f
    assert rot_r.mean() < -MIN_TURNS_10S, rot_r
    assert sum(s["termination"] == "timeout" for s in fwd) >= 2


@pytest.fixture(scope="module")
def cached_grasps():
    """The eval grid's start states (stock tip, palm up) for the can and the cuboid."""
    out = {}
    for obj in ("cylinder", "cuboid"):
        sc = Scene.create("stock", PRESET_OBJECTS[obj], 0.0)
        out[obj] = (sc, grasp_set("stock", sc.obj, (0.0, 45.0, 90.0, 180.0), sc.physics).for_tilt(0.0))
    return out


def test_object_gaits_are_chosen_from_joint_positions_only(cached_grasps, tmp_path):
    """The stage-2 mechanism through the eval runner (observation = joint positions + step): with a classifier
    recorded on the stock tip's grasp cache, the cuboid's grasps run the cuboid gait, the can's the default."""
    shipped = load_policy("builtin")
    scenes = tune.Scenes()
    clf = tune.object_classifier(scenes, tilts=(0.0, 90.0))
    basis = tune.tip_basis(scenes.get("cylinder", 0.0)[0])
    stage1 = tune.CartesianGait.from_dict(shipped.meta["directions"][0]["cartesian_gait"])
    box_gait = tune.object_base(stage1, tune.ObjectTuneConfig()).joint_gait(basis, 1)
    pol = builtin.GaitPolicy(shipped.gaits, object_gaits={1: {"cuboid": box_gait}}, classifier=clf)
    check_policy(pol)
    for obj, (sc, grasps) in cached_grasps.items():
        seen = []
        for i, g in enumerate(grasps[:6]):
            run_episode(sc, pol, g, i, EpisodeSpec(cap_s=0.2))
            seen.append(pol.identified)
            assert (pol._active is box_gait) == (pol.identified == "cuboid")
        assert seen.count(obj) >= 5, (obj, seen)
    pol.reset(0, None)
    pol.act(None)
    assert pol.identified is None and pol._active is pol.gait  # no observation: the default gait, open loop
    # the file round trip keeps it
    d = builtin.policy_dict(pol.gaits, {"seed": 0}, object_gaits=pol.object_gaits, classifier=clf)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(d))
    back = builtin.load(path)
    assert back.classifier == clf and back.object_gaits[1]["cuboid"] == box_gait


def test_rotates_the_cuboid_palm_up(cached_grasps):
    """The shipped policy on the eval grid's own start states (cuboid, palm up): identified as the cuboid, the
    corner reflex turns it (grasps 0-5, measured: 0.35 0.38 0.02 0.08 0.27 0.18 turns, mean 0.21)."""
    sc, grasps = cached_grasps["cuboid"]
    pol = load_policy("builtin")
    rot = []
    for i in range(6):
        rot.append(run_episode(sc, pol, grasps[i], 20 + i, EpisodeSpec(cap_s=35.0)).summary["rot_turns"])
        assert pol.identified == "cuboid"
    assert np.mean(rot) > MIN_CUBOID_TURNS, rot


def test_the_reflex_pushes_only_when_a_finger_is_pushed_out():
    pol = load_policy("builtin")
    box = pol.object_gaits[1]["cuboid"]
    prev = Q_CANONICAL.copy()
    assert np.array_equal(builtin.reflex_push(box, prev, prev), np.zeros(16))  # tracking: no push
    rad = np.asarray(box.reflex_radial).reshape(4, 4)
    out = prev.copy()
    out[:4] += 0.01 * rad[0] / np.linalg.norm(rad[0]) ** 2  # ff pushed 10 mm radially outward
    push = builtin.reflex_push(box, out, prev)
    assert np.abs(push[4:]).max() == 0.0 and np.abs(push[:4]).max() > 0.0
    expect = box.reflex_gain * (0.01 - box.reflex_threshold) * np.asarray(box.reflex_tangential[:4])
    assert np.allclose(push[:4], expect)
    assert np.array_equal(builtin.reflex_push(box, 2 * prev - out, prev), np.zeros(16))  # pulled in: none


def test_v1_files_still_load(tmp_path):
    d = json.loads(builtin.DEFAULT_PATH.read_text())
    v1 = {k: v for k, v in d.items() if k not in ("object_gaits", "classifier")}
    v1["version"] = 1
    (tmp_path / "v1.json").write_text(json.dumps(v1))
    pol = builtin.load(tmp_path / "v1.json")
    assert pol.classifier is None and not pol.object_gaits
    pol.reset(0, Q_CANONICAL)
    assert np.allclose(pol.act(np.zeros(17)), Q_CANONICAL)  # t = 0: the grasp itself


def test_bad_input_is_one_clear_error(tmp_path):
    with pytest.raises(EvalError, match="direction"):
        builtin.load(direction=2)
    with pytest.raises(EvalError, match="cannot read"):
        builtin.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "other"}))
    with pytest.raises(EvalError, match="not a tipcast builtin gait"):
        builtin.load(bad)
    d = json.loads(builtin.DEFAULT_PATH.read_text())
    d["gaits"]["+1"]["stiffness_scale"] = [1.5] * 16
    bad.write_text(json.dumps(d))
    with pytest.raises(EvalError, match="stiffness_scale"):
        builtin.load(bad)

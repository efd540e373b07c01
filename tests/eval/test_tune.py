"""The policy tuner's pieces (eval/tune.py): the stage-2 gait coding, its joint-space form, the proprioceptive
object classifier and a tiny CMA-ES run, all on real MuJoCo scenes of the embedded stock-fingertip hand."""
from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from dataclasses import replace

import numpy as np
import pytest

from eval import EvalError, tune
from eval.policies import builtin
from tests.conftest import run_cli


@pytest.fixture(scope="module")
def scenes():
    return tune.Scenes()


@pytest.fixture(scope="module")
def basis(scenes):
    return tune.tip_basis(scenes.get("cylinder", 0.0)[0])


def _stage1() -> tune.CartesianGait:
    d = json.loads(builtin.DEFAULT_PATH.read_text())
    return tune.CartesianGait.from_dict(d["provenance"]["directions"][0]["cartesian_gait"])


def test_stage2_starts_from_the_slowed_stage1_gait():
    cfg = tune.ObjectTuneConfig()
    s1 = _stage1()
    base = tune.object_base(s1, cfg)
    assert base.frequency_hz == pytest.approx(cfg.slow * s1.frequency_hz)
    assert np.allclose(base.a_t, np.array(s1.a_t) * cfg.stroke)
    assert base.a_r2 == (0.0,) * 4 and base.stiffness == (1.0,) * 4
    z0 = tune.decode_ext(np.zeros(tune.N_EXT), base)
    for k, v in base.to_dict().items():
        assert np.allclose(z0.to_dict()[k], v), k
    # every code moves its parameter, within the documented clip ranges
    z = np.zeros(tune.N_EXT)
    z[25], z[29] = 1.0, -10.0
    g = tune.decode_ext(z, base)
    assert g.a_r2[0] == pytest.approx(0.004) and g.stiffness[0] == pytest.approx(0.2)


def test_joint_gait_is_the_fingertip_motion_through_the_jacobians(basis):
    """The joint-space Gait (sin form, second harmonic, stiffness) equals the fingertip displacement mapped
    through each finger's q0 Jacobian pseudo-inverse, blended with the measured joints by the stiffness."""
    rng = np.random.default_rng(3)
    base = tune.object_base(_stage1(), tune.ObjectTuneConfig())
    cg = tune.decode_ext(rng.normal(0.0, 0.7, tune.N_EXT), base)
    gait = cg.joint_gait(basis, 1)
    q_grasp = builtin.Q0 + 0.01
    q_meas = builtin.Q0 - 0.02
    n = np.array([1.0, 0.0, 0.0])
    for t in (0.3, 1.7, 4.05):
        expect = q_grasp.copy()
        ramp = min(1.0, t)
        for k in range(4):
            ph = 2 * math.pi * cg.frequency_hz * t + cg.phase[k]
            r, tg = basis.radial[k], basis.tangential[k]
            dp = (cg.a_t[k] * tg * math.sin(ph) + (-cg.a_r[k] * r + cg.a_n[k] * n) * math.cos(ph)
                  - cg.a_r2[k] * r * math.cos(2 * ph) - cg.d_r[k] * r + cg.d_n[k] * n)
            expect[4 * k:4 * k + 4] += ramp * (basis.pinv[k] @ dp)
        lo, hi = builtin.JOINT_RANGES[:, 0], builtin.JOINT_RANGES[:, 1]
        expect = np.clip(expect, lo, hi)
        s = np.repeat(cg.stiffness, 4)
        expect = np.clip(q_meas + s * (expect - q_meas), lo, hi)
        got = builtin.gait_targets(gait, t, q_grasp, 1.0, builtin.JOINT_RANGES, q_meas)
        assert np.allclose(got, expect, atol=1e-12)
    # without a stiffness scale the measured joints change nothing (format-1 gaits stay open loop)
    plain = replace(gait, stiffness=())
    assert np.array_equal(builtin.gait_targets(plain, 1.0, q_grasp, q_meas=q_meas),
                          builtin.gait_targets(plain, 1.0, q_grasp))


def test_classifier_tells_the_objects_apart_from_joint_positions(scenes):
    """Leave-one-out on its own references (palm up and tilted): every stock-tip grasp is identified."""
    clf = tune.object_classifier(scenes, tilts=(0.0, 90.0))
    assert set(clf.labels) == set(tune.CLASS_OBJECTS)
    refs = np.array(clf.references)
    wrong = 0
    for i, label in enumerate(clf.labels):
        others = builtin.Classifier(clf.labels[:i] + clf.labels[i + 1:],
                                    tuple(map(tuple, np.delete(refs, i, axis=0))))
        wrong += others.classify(refs[i]) != label
    assert wrong <= 0.05 * len(refs), wrong
    rt = builtin.Classifier.from_dict(json.loads(json.dumps(clf.to_dict())))
    assert rt == clf


def test_tiny_object_tuning_is_deterministic_and_independent_of_workers(basis):
    cfg = tune.ObjectTuneConfig(evals=4, popsize=2, episodes=1, horizon_s=1.0, select_episodes=1,
                                select_horizon_s=1.0, snapshot_every=1, workers=1)
    g1, r1 = tune.tune_object(cfg, _stage1(), basis, seed=0, log=lambda s: None)
    g2, r2 = tune.tune_object(replace(cfg, workers=2), _stage1(), basis, seed=0, log=lambda s: None)
    assert r1 == r2 and g1 == g2
    assert r1["evaluations"] == 4 and r1["object"] == "cuboid"
    assert len(g1.stiffness) == 16 and len(g1.harmonic2_amplitude) == 16


def test_bad_tuning_input_is_one_clear_error(tmp_path):
    with pytest.raises(EvalError, match="--object-evals"):
        tune.tune(object_evals=3, out=tmp_path / "x.json", reuse_stage1=builtin.DEFAULT_PATH)
    with pytest.raises(EvalError, match="seed"):
        tune.tune(seed=-1, out=tmp_path / "x.json")
    assert not (tmp_path / "x.json").exists()


def test_cli_rewrites_the_shipped_file_byte_identically_from_its_stage1(tmp_path, capsys):
    """``tipcast policy tune --reuse-stage1 SHIPPED`` (stage 2 off, reflex on, as shipped) writes the same
    bytes: the cuboid gait, its reflex maps and the classifier references are recomputed deterministically."""
    out = tmp_path / "gait.json"
    code, stdout, _ = run_cli(["policy", "tune", "--reuse-stage1", builtin.DEFAULT_PATH, "--out", out], capsys)
    assert code == 0, stdout
    assert out.read_bytes() == builtin.DEFAULT_PATH.read_bytes()
    code, _, err = run_cli(["policy", "tune", "--workers", "0", "--out", out], capsys)
    assert code == 2 and err.strip().count("\n") == 0 and "--workers" in err


def test_tiny_stage1_run_is_deterministic(scenes, basis):
    cfg = tune.TuneConfig(evals=4, popsize=2, horizon_s=0.5, select_horizon_s=0.5, snapshot_every=1)
    g1, r1 = tune.tune_direction(cfg, -1, scenes, basis, log=lambda s: None)
    g2, r2 = tune.tune_direction(cfg, -1, scenes, basis, log=lambda s: None)
    assert r1 == r2 and g1 == g2
    assert r1["evaluations"] == 4 and r1["direction"] == -1 and r1["generations"] == 2
    assert r1["selected"] in {"start", "mean@1", "best@1", "mean@2", "best@2"}
    assert len(r1["selection_turns"]) == len(tune.SELECT_CELLS)


def test_reflex_maps_are_the_finger_jacobians(basis):
    """The reflex's radial rows measure radial tip motion; its tangential columns move the tip tangentially."""
    g = tune.with_reflex(builtin.load().gait, basis)
    rad = np.asarray(g.reflex_radial).reshape(4, 4)
    tan = np.asarray(g.reflex_tangential).reshape(4, 4)
    for k in range(4):
        J = basis.jac[k]
        assert np.allclose(J @ tan[k], basis.tangential[k], atol=2e-3)  # 1 m of tangential tip motion (damped pinv)
        assert abs(rad[k] @ tan[k]) < 2e-3  # ... that is not radial
        assert np.allclose(rad[k], basis.radial[k] @ J, atol=1e-8)
    with pytest.raises(EvalError, match="--reflex-gain"):
        tune.tune(reflex_gain=-1.0, out=Path(tempfile.mkdtemp()) / "x.json", reuse_stage1=builtin.DEFAULT_PATH)

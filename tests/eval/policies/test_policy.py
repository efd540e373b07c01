"""Policy interface, loaders (numpy MLP, ONNX) and the refusal of mismatched policies."""

import json

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

from eval import EvalError
from eval.policies import load_policy
from eval.policies.mlp import MlpPolicy, save_mlp
from eval.sim.interface import (
    JOINT_NAMES,
    HoldPolicy,
    ObsBuilder,
    PolicySpec,
    TargetMap,
    action_to_targets,
    check_policy,
)

LOW, HIGH = -np.ones(16), 2 * np.ones(16)


def mlp(spec, n_in=None, n_out=16, seed=0):
    rng = np.random.default_rng(seed)
    n_in = spec.n_obs if n_in is None else n_in
    return MlpPolicy(
        spec,
        [rng.normal(size=(n_in, 8)) * 0.1, rng.normal(size=(8, n_out)) * 0.1],
        [np.zeros(8), np.zeros(n_out)],
        "elu",
        "tanh",
    )


def onnx_model(path, n_in, n_out=16, spec=None, rank3=None):
    w = numpy_helper.from_array(np.full((n_in, n_out), 0.01, np.float32), "W")
    b = numpy_helper.from_array(np.zeros(n_out, np.float32), "B")
    nodes = []
    shape = ["N", n_in] if rank3 is None else ["N", *rank3]
    inp = helper.make_tensor_value_info("obs", TensorProto.FLOAT, shape)
    src = "obs"
    if rank3 is not None:
        nodes.append(helper.make_node("Flatten", ["obs"], ["flat"], axis=1))
        src = "flat"
    nodes += [helper.make_node("MatMul", [src, "W"], ["mm"]), helper.make_node("Add", ["mm", "B"], ["act"])]
    out = helper.make_tensor_value_info("act", TensorProto.FLOAT, ["N", n_out])
    model = helper.make_model(
        helper.make_graph(nodes, "p", [inp], [out], [w, b]), opset_imports=[helper.make_opsetid("", 13)]
    )
    model.ir_version = 8
    if spec is not None:
        helper.set_model_props(model, {"tipcast_policy_spec": json.dumps(spec.to_dict())})
    onnx.save(model, str(path))
    return path


def test_spec_validation_and_sizes():
    s = PolicySpec("p", obs_fields=("joint_pos_normalised", "prev_targets", "time"), history=3)
    assert (s.frame_dim, s.n_obs, s.n_act) == (33, 99, 16)
    with pytest.raises(EvalError, match="obs field"):
        PolicySpec("p", obs_fields=("object_pos",))  # no object state for policies
    with pytest.raises(EvalError, match="action_mode"):
        PolicySpec("p", action_mode="torque")
    with pytest.raises(EvalError, match="joint_order"):
        PolicySpec("p", joint_order=JOINT_NAMES[:15])


def test_observation_layout_history_and_joint_order():
    order = tuple(reversed(JOINT_NAMES))
    s = PolicySpec("p", obs_fields=("joint_pos", "prev_targets_normalised", "step"), history=2, joint_order=order)
    q = np.arange(16) * 0.1
    b = ObsBuilder(s, LOW, HIGH, q)
    o0 = b(q, q, 0.0, 0)
    assert o0.shape == (s.n_obs,)
    np.testing.assert_allclose(o0[:16], o0[33:49])  # history filled with the first frame
    o1 = b(q + 0.5, q, 0.05, 1)
    np.testing.assert_allclose(o1[33:49], (q + 0.5)[::-1])  # newest frame last, policy joint order
    np.testing.assert_allclose(o1[49:65], (2 * (q - LOW) / (HIGH - LOW) - 1)[::-1])
    assert o1[-1] == 1.0 and o1[32] == 0.0


@pytest.mark.parametrize(
    "mode,scale,expect", [("absolute", 1.0, 0.3), ("delta", 0.5, 0.25), ("default_plus_scaled", 2.0, 1.6)]
)
def test_action_modes(mode, scale, expect):
    s = PolicySpec("p", action_mode=mode, action_scale=scale)
    prev, grasp = np.full(16, 0.1), np.full(16, 1.0)
    tgt = action_to_targets(s, np.full(16, 0.3), prev, grasp, LOW, HIGH)
    np.testing.assert_allclose(tgt, expect)
    big = action_to_targets(s, np.full(16, 50.0), prev, grasp, LOW, HIGH)
    np.testing.assert_allclose(big, HIGH)  # clipped to the joint ranges


def test_numpy_mlp_roundtrip(tmp_path):
    s = PolicySpec("mlp", history=2, action_mode="delta", action_scale=1 / 24)
    p = mlp(s)
    save_mlp(tmp_path / "p.npz", p)
    q = load_policy(str(tmp_path / "p.npz"))
    assert q.spec == s
    obs = np.random.default_rng(0).normal(size=s.n_obs)
    np.testing.assert_array_equal(q.act(obs), p.act(obs))


def test_onnx_policy_flat_and_history_inputs(tmp_path):
    s = PolicySpec("onnx", history=3)
    pol = load_policy(str(onnx_model(tmp_path / "a.onnx", s.n_obs, spec=s)))
    a = pol.act(np.ones(s.n_obs))
    np.testing.assert_allclose(a, 0.01 * s.n_obs, rtol=1e-5)
    (tmp_path / "b.json").write_text(json.dumps(s.to_dict()))
    pol = load_policy(str(onnx_model(tmp_path / "b.onnx", s.n_obs, rank3=[3, s.frame_dim])))  # sidecar spec
    assert pol.act(np.ones(s.n_obs)).shape == (16,)


def test_mismatched_policies_are_refused(tmp_path):
    s = PolicySpec("bad", history=2)
    with pytest.raises(EvalError, match="input size 32 does not match"):
        check_policy(mlp(s, n_in=32))
    with pytest.raises(EvalError, match="output size 12"):
        check_policy(mlp(s, n_out=12))
    save_mlp(tmp_path / "bad.npz", mlp(s, n_in=32))
    with pytest.raises(EvalError, match="does not match"):
        load_policy(str(tmp_path / "bad.npz"))
    with pytest.raises(EvalError, match="input size 50 does not match"):
        load_policy(str(onnx_model(tmp_path / "bad.onnx", 50, spec=s)))
    with pytest.raises(EvalError, match="output size 15"):
        load_policy(str(onnx_model(tmp_path / "bad2.onnx", s.n_obs, n_out=15, spec=s)))

    class WrongShape(HoldPolicy):
        def act(self, obs):
            return np.zeros(15)

    with pytest.raises(EvalError, match="action shape"):
        check_policy(WrongShape())
    with pytest.raises(EvalError, match="neither a registered name"):
        load_policy("policy.pt")
    with pytest.raises(EvalError, match="does not exist"):
        load_policy(str(tmp_path / "missing.onnx"))
    (tmp_path / "junk.onnx").write_bytes(b"not a model")
    with pytest.raises(EvalError, match="not a loadable ONNX"):
        load_policy(str(tmp_path / "junk.onnx"))


def test_registry_names():
    assert load_policy("hold").spec.obs_fields == ("grasp_q",)
    assert load_policy("zero").spec.action_mode == "default_plus_scaled"


def test_observation_and_targets_follow_the_documented_formulas():
    """Normalised fields are 2 (v - low) / span - 1, reordered into the policy's joint order; actions map to
    base + scale * action in runner order, clipped to the joint ranges."""
    rng = np.random.default_rng(3)
    order = tuple(reversed(JOINT_NAMES))
    s = PolicySpec(
        "p",
        obs_fields=("joint_pos_normalised", "prev_targets_normalised", "joint_pos", "grasp_q", "time", "step"),
        joint_order=order,
    )
    q, prev, grasp = (rng.uniform(LOW, HIGH) for _ in range(3))
    o = ObsBuilder(s, LOW, HIGH, grasp)(q, prev, 0.35, 7)
    norm = lambda v: 2.0 * (v - LOW) / (HIGH - LOW) - 1.0  # noqa: E731
    perm = s.perm
    ref = np.concatenate([norm(q)[perm], norm(prev)[perm], q[perm], grasp[perm], [0.35], [7.0]])
    np.testing.assert_allclose(o, ref, rtol=0, atol=1e-15)
    a = rng.uniform(-1.0, 1.0, 16)
    for mode, base in (("delta", prev), ("default_plus_scaled", grasp)):
        sp = PolicySpec("p", action_mode=mode, action_scale=0.37, joint_order=order)
        full = np.empty(16)
        full[sp.perm] = a
        np.testing.assert_allclose(
            action_to_targets(sp, a, prev, grasp, LOW, HIGH), np.clip(base + 0.37 * full, LOW, HIGH), rtol=0, atol=1e-15
        )


def test_target_map_in_both_joint_orders_and_every_action_mode():
    """Both orders (the policy's own and THE order) and all three action modes, with targets beyond the ranges."""
    rng = np.random.default_rng(4)
    q, prev, grasp = (rng.uniform(LOW, HIGH) for _ in range(3))
    a = rng.uniform(-3.0, 3.0, 16)  # some targets beyond the joint ranges: the clip matters
    for order in (JOINT_NAMES, tuple(reversed(JOINT_NAMES))):
        s = PolicySpec("p", obs_fields=("joint_pos", "prev_targets_normalised", "step"), joint_order=order)
        b = ObsBuilder(s, LOW, HIGH, grasp)
        ref = np.concatenate([q[s.perm], (2.0 * (prev - LOW) / (HIGH - LOW) - 1.0)[s.perm], [3.0]])
        np.testing.assert_allclose(b(q.tolist(), prev.tolist(), 0.15, 3), ref, rtol=0, atol=1e-15)
        for mode in ("absolute", "delta", "default_plus_scaled"):
            sp = PolicySpec("p", action_mode=mode, action_scale=0.29, joint_order=order)
            full = np.empty(16)
            full[sp.perm] = a
            base = {"absolute": 0.0 * prev, "delta": prev, "default_plus_scaled": grasp}[mode]
            ref = np.clip(full if mode == "absolute" else base + 0.29 * full, LOW, HIGH)
            got = TargetMap(sp, grasp, LOW, HIGH)(a, prev)
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15)
            assert (got >= LOW).all() and (got <= HIGH).all()


def test_residual_composition_clips_the_residual_and_keeps_a_nan():
    from eval.policies.residual import compose

    rng = np.random.default_rng(8)
    base, a = rng.normal(size=16), rng.uniform(-3.0, 3.0, 16)
    a[3], a[5], a[7] = np.nan, -1.0, 1.0
    ref = base + 0.3 * np.minimum(np.maximum(a, -1.0), 1.0)
    got = compose(base, a, 0.3)
    assert np.isnan(got[3]) and np.isnan(ref[3])
    np.testing.assert_allclose(np.delete(got, 3), np.delete(ref, 3), rtol=0, atol=1e-15)

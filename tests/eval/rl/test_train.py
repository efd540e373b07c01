"""A tiny PPO run end to end (train, resume, export, tipcast eval) and the trainer's refusals of bad input."""

import json
import os
import shutil

import numpy as np
import pytest

from eval.rl.ppo import PPOSettings
from eval.rl.settings import EnvSettings
from eval.rl.train import TrainConfig, read_curves, train
from tests.conftest import run_cli

TINY_PPO = PPOSettings(
    workers=0, envs_per_worker=2, rollout=4, epochs=1, minibatches=1, policy_hidden=(16,), value_hidden=(16,)
)


def tiny(steps: int, **env) -> TrainConfig:
    return TrainConfig(env=EnvSettings(cache_candidates=4, cap_s=1.0, **env), ppo=TINY_PPO, steps=steps, seed=0)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, grasps):
    out = tmp_path_factory.mktemp("rl") / "run"
    res = train(tiny(8), out)
    return out, res


@pytest.mark.slow
def test_tiny_training_writes_curves_checkpoint_and_a_policy_eval_loads(tiny_run, tmp_path, capsys):
    out, res = tiny_run
    assert res.steps == 8 and (out / "policy.npz").is_file() and (out / ".tipcast").is_file()
    rows = read_curves(out / "curves.csv")
    assert [r["env_steps"] for r in rows] == [8.0]
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["seed"] == 0 and prov["env_steps"] == 8 and prov["reward_weights"]["beta_gq"] == 10.0
    assert prov["versions"]["skrl"] and prov["versions"]["jax"] and prov["gq"] is True
    code, stdout, err = run_cli(
        [
            "eval",
            "--policy",
            out / "policy.npz",
            "--fingertips",
            "stock",
            "--objects",
            "cylinder",
            "--tilts",
            "0",
            "--episodes",
            "1",
            "--cap-s",
            "1",
            "--workers",
            "1",
            "--no-grasp-cache",
            "--out",
            tmp_path / "ev",
        ],
        capsys,
    )
    assert code == 0, err
    assert "1 episodes run" in stdout and (tmp_path / "ev" / "journal.jsonl").is_file()


@pytest.mark.slow
def test_resume_continues_the_run(tiny_run, tmp_path):
    out = tmp_path / "run"  # a copy: the shared run stays at 8 steps for the other tests
    shutil.copytree(tiny_run[0], out)
    res = train(tiny(16), out, resume=True)
    rows = read_curves(out / "curves.csv")
    assert res.steps == 16 and [r["iteration"] for r in rows] == [1.0, 2.0]


TIMING = ("wall_s", "collect_s", "update_s")  # wall-clock columns: the only ones allowed to differ


def _curves(run) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in read_curves(run / "curves.csv")]


def _weights(run) -> dict:
    with np.load(run / "policy.npz") as z:  # the actor's arrays (the provenance entry holds wall times)
        return {k: z[k] for k in z.files if z[k].dtype.kind in "fiu"}


def _close(rows_a: list[dict], rows_b: list[dict]) -> None:
    """Curve rows equal to float noise (losses ~1e-8 apart; NaN where no episode ended on both sides)."""
    assert [r.keys() for r in rows_a] == [r.keys() for r in rows_b]
    a = [[r[k] for k in r] for r in rows_a]
    b = [[r[k] for k in ra] for r, ra in zip(rows_b, rows_a)]
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6)


@pytest.mark.slow
def test_resume_against_an_unbroken_run(tiny_run, tmp_path):
    """8 steps, then --resume to 16, against 16 steps in one go (same seed): the same updates, env steps,
    curriculum and the same first update; the agent comes back exactly (a resume at the same budget exports
    the same actor) and two resumes agree (to float noise: PPO on JAX is not bit-reproducible here).
    Documented difference (docs/rl.md): a resumed run's environments start fresh episodes, so the updates
    after the break are not bit-equal to the unbroken run's."""
    broken, unbroken = tmp_path / "broken", tmp_path / "unbroken"
    shutil.copytree(tiny_run[0], broken)
    res_b = train(tiny(16), broken, resume=True)
    res_u = train(tiny(16), unbroken)
    cb, cu = _curves(broken), _curves(unbroken)
    assert res_b.steps == res_u.steps == 16 and [r["env_steps"] for r in cb] == [r["env_steps"] for r in cu]
    assert [r["iteration"] for r in cb] == [r["iteration"] for r in cu] == [1.0, 2.0]
    assert [(r["stage"], r["max_angle_deg"]) for r in cb] == [(r["stage"], r["max_angle_deg"]) for r in cu]
    # up to the break the two runs are one run (NaN where no episode ended), to float noise: PPO on JAX is not
    # bit-reproducible run to run here (measured: policy losses 0 vs -3.7e-9, -1.49e-8 vs -1.68e-8)
    _close([cb[0]], [cu[0]])
    again = tmp_path / "again"
    shutil.copytree(tiny_run[0], again)
    train(tiny(16), again, resume=True)
    _close(_curves(again), cb)
    wa, wb = _weights(again), _weights(broken)
    assert wa.keys() == wb.keys()
    worst = max(float(np.max(np.abs(wa[k] - wb[k]))) for k in wa)
    assert all(np.allclose(wa[k], wb[k], rtol=1e-5, atol=1e-6) for k in wa), f"actor weights differ by {worst:g}"
    same = tmp_path / "same"  # resuming at the budget already reached: nothing trained, the same actor
    shutil.copytree(tiny_run[0], same)
    assert train(tiny(8), same, resume=True).steps == 8
    w0, w1 = _weights(tiny_run[0]), _weights(same)
    assert w0.keys() == w1.keys() and all(np.array_equal(w0[k], w1[k]) for k in w0)  # restored bit for bit
    np.testing.assert_equal(_curves(same), _curves(tiny_run[0]))


def test_residual_policy_file_composes_the_builtin_gait(tmp_path):
    from eval.policies import load_policy
    from eval.policies.residual import ResidualPolicy, load_base
    from eval.rl.export import policy_arrays, write_policy

    _, text = load_base("builtin")
    ws = [np.zeros((32, 4)), np.zeros((4, 16))]
    bs = [np.zeros(4), np.zeros(16)]
    arrays = policy_arrays(ws, bs, "r", 0.4, {"base": "builtin", "base_json": text, "scale": 0.1}, {"x": 1})
    write_policy(tmp_path / "p.npz", arrays, {"x": 1})
    pol = load_policy(tmp_path / "p.npz")
    base = load_policy("builtin")
    assert isinstance(pol, ResidualPolicy) and pol.spec.n_obs == 32 + base.spec.n_obs
    q = np.array(base.meta["q0"]) if "q0" in (base.meta or {}) else np.zeros(16)
    pol.reset(0, q)
    base.reset(0, q)
    obs = np.zeros(pol.spec.n_obs)
    np.testing.assert_allclose(pol.act(obs), base.act(obs[32:]))  # a zero residual leaves the gait as it is


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--fingertip", "nope"], "--fingertip"),
        (["--steps", "0"], "--steps"),
        (["--steps", "-3"], "--steps"),
        (["--beta-gq", "nan"], "--beta-gq"),
        (["--lambda-tau", "nan"], "--lambda-tau"),
        (["--residual", "missing_gait.json"], "--residual"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, args, needle):
    out = tmp_path / "run"
    code, _, err = run_cli(["policy", "train", "--out", out, "--workers", "0", *args], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("tipcast: error:") and needle in err
    assert not os.path.lexists(out)


def test_resume_of_another_configuration_is_refused(tiny_run, capsys):
    out, _ = tiny_run
    before = sorted(os.listdir(out))
    stamp = (out / "checkpoint.msgpack").stat().st_mtime_ns
    code, _, err = run_cli(["policy", "train", "--out", out, "--resume", "--no-gq", "--steps", "8"], capsys)
    assert code == 2 and "--resume" in err and "env.reward.gq" in err and err.count("\n") == 1
    assert sorted(os.listdir(out)) == before and (out / "checkpoint.msgpack").stat().st_mtime_ns == stamp
    code, _, err = run_cli(["policy", "train", "--out", out, "--steps", "8"], capsys)  # no --resume
    assert code == 2 and "already holds a training run" in err


@pytest.mark.slow
def test_a_kill_at_any_moment_of_a_checkpoint_commit_leaves_a_pair_that_resumes(tiny_run, tmp_path):
    """The commit is: new state -> checkpoint.next.msgpack, metadata (naming its sha256), rename. A kill after the
    first step leaves the old pair and a stray next state; after the second, the new metadata and its state still
    named next. Both resume, from the pair the metadata names."""
    from eval.rl.train import CKPT, CKPT_NEXT, check_train, checkpoint_state

    state = (tiny_run[0] / CKPT).read_bytes()
    before_meta = tmp_path / "before"  # killed before the metadata: a next state nobody names
    shutil.copytree(tiny_run[0], before_meta)
    (before_meta / CKPT_NEXT).write_bytes(b"a newer state, never committed")
    after_meta = tmp_path / "after"  # killed after the metadata: the named state is still the next one
    shutil.copytree(tiny_run[0], after_meta)
    os.replace(after_meta / CKPT, after_meta / CKPT_NEXT)
    (after_meta / CKPT).write_bytes(b"the previous checkpoint's state")
    for run, named in ((before_meta, CKPT), (after_meta, CKPT_NEXT)):
        _out, meta = check_train(tiny(16), run, resume=True)
        assert checkpoint_state(run, meta).name == named and meta["steps"] == 8
    res = train(tiny(16), after_meta, resume=True)
    assert res.steps == 16 and not (after_meta / CKPT_NEXT).exists()
    assert [r["iteration"] for r in read_curves(after_meta / "curves.csv")] == [1.0, 2.0]
    _out, meta = check_train(tiny(16), before_meta, resume=True)
    train(tiny(16), before_meta, resume=True)
    assert not (before_meta / CKPT_NEXT).exists() and (tiny_run[0] / CKPT).read_bytes() == state

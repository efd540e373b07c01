"""The policy tuner (eval/policies/tuning): its search space, fitness and a tiny deterministic CMA-ES run through the
evaluation's own episode loop, on real MuJoCo scenes of the embedded stock-fingertip hand."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from eval import EvalError
from eval.policies import builtin, tuning
from eval.policies.tuning import search
from eval.policies.tuning.coding import N_CODE, decode
from tests.conftest import run_cli

TINY = replace(
    tuning.TuneConfig(),
    evals=4,
    popsize=4,
    horizon_s=0.6,
    select_horizon_s=0.6,
    snapshot_every=1,
    train_cells=(("cylinder", 0.0), ("ball", 180.0)),
    select_cells=(("cylinder", 90.0),),
    cache_candidates=3,
)


def test_zero_code_is_the_documented_starting_gait():
    g = decode(np.zeros(N_CODE))
    assert g.frequency_hz == pytest.approx(1.0)
    assert g.phase == pytest.approx((0.0, math.pi, 0.5 * math.pi, 1.5 * math.pi))
    assert g.a_t == pytest.approx((0.006,) * 4) and g.a_r == pytest.approx((0.003,) * 4)
    assert g.d_r == pytest.approx((0.004,) * 4)
    wild = decode(np.full(N_CODE, 50.0))  # every parameter stays inside its clip range
    assert wild.frequency_hz == 2.5 and max(wild.a_t) == 0.02 and max(wild.d_r) == 0.012
    with pytest.raises(ValueError):
        decode(np.zeros(3))


def test_clipped_turns_caps_the_rate_per_window():
    dt = 0.05
    steady = np.arange(41) * dt * 0.5 / (2 * math.pi)  # 0.5 rad/s for 2 s: under the 0.8 rad/s cap
    assert search.clipped_turns(steady, dt) == pytest.approx(steady[-1])
    flick = np.r_[np.zeros(20), np.full(21, 3.0)]  # 3 turns in one step: counted as one capped window
    assert search.clipped_turns(flick, dt) == pytest.approx(search.OMEGA_CLIP * dt * 10 / (2 * math.pi))


def test_fitness_rewards_turning_holding_and_pad_contact():
    class R:
        def __init__(self, turns, duration, term, patch):
            self.cum_turns = np.linspace(0.0, turns, 201)
            self.summary = {"duration": duration, "termination": term, "landing": {"patch_fraction": patch}}

    held = search.episode_fitness(R(0.0, 10.0, "timeout", 0.0), 10.0)
    assert held == pytest.approx(0.5)
    assert search.episode_fitness(R(0.0, 10.0, "timeout", 1.0), 10.0) == pytest.approx(0.5 + search.LANDING_WEIGHT)
    assert search.episode_fitness(R(0.0, 5.0, "fell", 0.0), 10.0) == pytest.approx(0.25 - 1.0)
    assert search.episode_fitness(R(0.5, 10.0, "timeout", 0.0), 10.0) == pytest.approx(1.0)


def test_tiny_tune_is_deterministic_and_loads(tmp_path):
    a = tuning.tune(
        seed=3, out=tmp_path / "a.json", workers=1, base=TINY, cache_dir=str(tmp_path / "c"), log=lambda s: None
    )
    b = tuning.tune(
        seed=3, out=tmp_path / "b.json", workers=2, base=TINY, cache_dir=str(tmp_path / "c"), log=lambda s: None
    )
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()  # worker count does not matter
    prov = a["provenance"]
    assert prov["seed"] == 3 and prov["fingertip"] == "stock" and prov["reproducible"] is True
    assert [r["direction"] for r in prov["directions"]] == [1, -1]
    assert all(r["evaluations"] == 4 for r in prov["directions"])
    assert str(tuning.CACHE_SEED) in prov["start_states"]  # tuned on held-out grasp caches
    pol = builtin.load(tmp_path / "a.json", direction=-1)
    assert pol.direction == -1 and pol.task_axis_h == (0.0, -1.0, 0.0)
    assert b == a


def test_bad_requests_fail_before_any_work(tmp_path, capsys):
    good = ["--out", str(tmp_path / "gait.json")]
    for args, words in (
        (["--evals", "3", *good], "--evals = 3"),
        (["--seed", "-1", *good], "--seed"),
        (["--workers", "0", *good], "--workers"),
        (["--out", "/proc/gait.json"], "--out"),
        (["--out", str(tmp_path)], "folder"),
        ([], "--out"),
    ):
        code, _, err = run_cli(["policy", "tune", *args], capsys)
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1, (args, err)
    assert not (tmp_path / "gait.json").exists()
    with pytest.raises(EvalError):
        tuning.check_request(0, 3, 1, None)


def test_the_shipped_file_is_never_written(tmp_path, capsys):
    """--out is required and may not point into tipcast's packages (the shipped policy is package data)."""
    before = builtin.DEFAULT_PATH.read_bytes()
    for out in (builtin.DEFAULT_PATH, builtin.DEFAULT_PATH.with_name("other.json")):
        code, _, err = run_cli(["policy", "tune", "--evals", "12", "--out", out], capsys)
        assert code == 2 and "inside the installed eval package" in err and len(err.strip().splitlines()) == 1, err
    with pytest.raises(EvalError, match="out is missing"):
        tuning.check_request(0, None, 1, None)
    with pytest.raises(EvalError, match="out is missing"):
        tuning.tune(seed=0, base=TINY, workers=1, log=lambda s: None)
    assert builtin.DEFAULT_PATH.read_bytes() == before
    assert not builtin.DEFAULT_PATH.with_name("other.json").exists()


def test_shipped_file_records_its_protocol():
    d = json.loads(builtin.DEFAULT_PATH.read_text())
    prov = d["provenance"]
    assert prov["config"] == tuning.TuneConfig().to_dict()
    assert prov["evals_per_direction"] == tuning.TuneConfig().evals
    assert prov["episode_loop"].startswith("eval.runner.run_episode")

"""The study's settings checks and its summary from learning curves (no simulation)."""

import json
import math

import pytest

from eval import EvalError
from eval.rl.study import ARMS, StudyConfig, write_summary
from eval.rl.train import CURVE_FIELDS, _write_csv_rows


def test_study_arms_differ_only_in_the_gq_flag():
    cfg = StudyConfig(steps=1000, seeds=(0, 1))
    a, b = cfg.train_config("vanilla", 1), cfg.train_config("gq", 1)
    assert not a.env.reward.gq and b.env.reward.gq and a.seed == b.seed == 1 and a.steps == b.steps
    ia, ib = a.identity(), b.identity()
    ia["env"]["reward"].pop("gq"), ib["env"]["reward"].pop("gq")
    assert ia == ib
    with pytest.raises(EvalError, match="fingertips"):
        StudyConfig(fingertips=("stock", "nope"))
    with pytest.raises(EvalError, match="seeds"):
        StudyConfig(seeds=(1, 1))


def test_summary_from_curves(tmp_path):
    cfg = StudyConfig(steps=300, seeds=(0, 1), fingertips=("stock",))
    for arm in ("vanilla", "gq"):
        for s in (0, 1):
            rows = [
                {k: 0.0 for k in CURVE_FIELDS}
                | {
                    "iteration": i,
                    "env_steps": 100 * i,
                    "return_mean": float(i + s),
                    "turns_mean": 0.5 * i,
                    "success_rate": 0.1 * i,
                }
                for i in (1, 2, 3)
            ]
            d = tmp_path / "runs" / f"{arm}-s{s}"
            d.mkdir(parents=True)
            _write_csv_rows(d / "curves.csv", rows)
    path = write_summary(cfg, tmp_path)
    text = path.read_text()
    assert "| stock |" in text and "Budget per run: 300 env steps" in text
    lines = (tmp_path / "summary" / "curves.csv").read_text().splitlines()
    last = [ln.split(",") for ln in lines if ln.startswith("300,gq,return_mean")][0]
    # two seeds: the mean, but no bootstrap interval below five values
    assert float(last[3]) == pytest.approx(3.5) and int(last[6]) == 2 and math.isnan(float(last[4]))
    assert (tmp_path / "summary" / "curves.png").stat().st_size > 1000


def test_summary_swap_table_with_the_base_gait(tmp_path):
    """Per arm and fingertip, SR and Rot pooled over seeds; the residual's base gait as its own columns."""
    from eval.api import make_grid
    from eval.experiment.journal import Journal
    from eval.experiment.worker import no_grasp_summary

    cfg = StudyConfig(steps=300, seeds=(0, 1), fingertips=("stock", "orth"))
    grid = make_grid(fingertips="stock,orth", objects="cylinder", tilts="0", episodes=3, policy="hold")
    rot = {"vanilla": 1.0, "gq": 1.5, "base": 0.5}
    for name in ("vanilla-s0", "vanilla-s1", "gq-s0", "gq-s1", "base"):
        arm = name.split("-")[0]
        with Journal(tmp_path / "eval" / name, grid.config(), grid.config_hash(), False) as j:
            for t in grid.tasks():
                summ = {
                    **no_grasp_summary(),
                    "rot_turns": rot[arm] + 0.1 * t.index,
                    "success": arm != "base",
                    "termination": "timeout",
                    "duration": 35.0,
                }
                j.append(
                    {
                        "key": t.key,
                        "tip": t.tip,
                        "object": t.obj,
                        "tilt": t.tilt,
                        "index": t.index,
                        "seed": t.seed,
                        "grasp_source": "cache",
                        "n_grasps": 1,
                        "policy": "hold",
                        "grasp_index": 0,
                        "summary": summ,
                    }
                )
    text = write_summary(cfg, tmp_path).read_text()
    row = [ln for ln in text.splitlines() if ln.startswith("| orth |")][0].split("|")
    assert "base gait Rot" in text and row[3].strip().startswith("100 %")
    assert row[6].strip().startswith("+0.50") and row[7].strip().startswith("0 %") and row[8].strip().startswith("0.60")
    assert "| 1 | 1.10 | 1.60 | +0.50 |" in text and "GQ above vanilla in 2 of 2 seeds" in text  # per seed, paired
    assert "vanilla 1.00, gq 1.00, base 1.00." in text  # transfer: orth turns as much as the training tip
    csv_rows = (tmp_path / "summary" / "swap.csv").read_text().splitlines()
    assert any(r.startswith("base,stock,3,") for r in csv_rows) and any(r.startswith("gq,orth,6,") for r in csv_rows)


@pytest.mark.slow
def test_tiny_study_end_to_end_from_the_cli(tmp_path, capsys):
    """``tipcast policy study`` at its smallest (one seed, one PPO update per arm, training only): both arms
    trained with the same seed and budget, differing only in the GQ flag, and the summary of their curves."""
    from tests.conftest import run_cli

    out = tmp_path / "study"
    args = ["policy", "study", "--out", out, "--steps", "8", "--seeds", "0", "--workers", "0", "--skip-eval"]
    code, stdout, err = run_cli([*args, "--fingertips", "stock", "--tilts", "0", "--episodes", "1"], capsys)
    assert code == 0, err
    assert "train vanilla-s0: done" in stdout and "train gq-s0: done" in stdout
    runs = {arm: json.loads((out / "runs" / f"{arm}-s0" / "provenance.json").read_text()) for arm in ARMS}
    assert runs["vanilla"]["gq"] is False and runs["gq"]["gq"] is True
    assert runs["vanilla"]["seed"] == runs["gq"]["seed"] == 0
    assert runs["vanilla"]["env_steps"] == runs["gq"]["env_steps"] >= 8  # one whole update at least
    text = (out / "summary" / "summary.md").read_text()
    assert "Budget per run: 8 env steps" in text
    rows = (out / "summary" / "curves.csv").read_text().splitlines()
    assert rows[0] == "env_steps,arm,metric,mean,ci_lo,ci_hi,n_seeds"
    # 40 grid points x 2 arms x 3 metrics; one update of 8 envs x 64 steps ends no 400-step episode: n_seeds 0
    cells = [r.split(",") for r in rows[1:]]
    assert len(cells) == 240 and {(c[1], c[2]) for c in cells} == {
        (arm, m) for arm in ARMS for m in ("return_mean", "turns_mean", "success_rate")
    }
    assert all(c[6] == "0" and c[3] == "nan" for c in cells)
    assert not (out / "eval").exists()  # --skip-eval

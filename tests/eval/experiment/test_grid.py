"""Grid: seeding independent of worker order, journal + resume after a killed run, CLI errors."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from eval import EvalError
from eval.api import make_grid
from eval.experiment.driver import run_grid
from eval.experiment.journal import read_journal
from eval.experiment.seeding import episode_seed
from eval.report import tables

ROOT = Path(__file__).resolve().parents[3]


def small(cache_dir, episodes=2, tilts="0,90", cap=1.0, policy="hold", **kw):
    return make_grid(
        fingertips="stock",
        objects="cylinder",
        tilts=tilts,
        episodes=episodes,
        seed=3,
        policy=policy,
        cap_s=cap,
        cache_candidates=3,
        cache_dir=str(cache_dir),
        **kw,
    )


def summaries(out):
    return {e["key"]: e["summary"] for e in read_journal(out)[1]}


def test_episode_seed_depends_on_key_only():
    s = episode_seed(0, "cylinder", 90, 3)
    assert s == episode_seed(0, "cylinder", 90.0, 3)
    assert (
        len(
            {
                s,
                episode_seed(1, "cylinder", 90, 3),
                episode_seed(0, "ball", 90, 3),
                episode_seed(0, "cylinder", 45, 3),
                episode_seed(0, "cylinder", 90, 4),
            }
        )
        == 5
    )


def test_every_fingertip_meets_the_same_draws(tmp_path):
    """Common random numbers: a preset and its KX:KY twin (the same solid under another name) give identical
    episodes, randomisation included; another tip gets the same randomisation draws."""
    g = make_grid(
        fingertips="aligned,25:0,flat",
        objects="cylinder",
        tilts="0",
        episodes=2,
        seed=3,
        policy="builtin",
        cap_s=1.0,
        cache_candidates=3,
        cache_dir=str(tmp_path / "cache"),
        randomize=True,
    )
    run_grid(g, tmp_path / "a", workers=1)
    by_tip = {}
    for key, summary in summaries(tmp_path / "a").items():
        tip, _, _, index = key.split("|")
        by_tip.setdefault(tip, {})[index] = summary
    assert by_tip["aligned"] == by_tip["kx25_ky0"]
    assert [by_tip["flat"][i]["randomization"] for i in "01"] == [by_tip["aligned"][i]["randomization"] for i in "01"]


def test_one_and_two_processes_give_identical_episodes(tmp_path):
    g = small(tmp_path / "cache", episodes=2, randomize=True)
    run_grid(g, tmp_path / "a", workers=1)
    run_grid(g, tmp_path / "b", workers=2)
    a, b = summaries(tmp_path / "a"), summaries(tmp_path / "b")
    assert len(a) == 4 and a == b
    assert (tmp_path / "cache").is_dir()  # the grasp cache was used and stored
    with pytest.raises(EvalError, match="resume"):
        run_grid(g, tmp_path / "a")  # refuses to overwrite a journal
    with pytest.raises(EvalError, match="different grid"):
        run_grid(small(tmp_path / "cache", episodes=3), tmp_path / "a", resume=True)


@pytest.mark.slow
def test_resume_after_kill_gives_the_same_table(tmp_path):
    cache = tmp_path / "cache"
    args = [
        "--fingertips",
        "stock",
        "--objects",
        "cylinder",
        "--tilts",
        "0,90",
        "--episodes",
        "6",
        "--cap-s",
        "3",
        "--policy",
        "hold",
        "--seed",
        "5",
        "--cache-candidates",
        "3",
        "--cache-dir",
        str(cache),
        "--workers",
        "1",
    ]
    full = tmp_path / "full"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "eval", "--out", str(full), *args],
        check=True,
        env=env,
        capture_output=True,
    )
    part = tmp_path / "part"
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "cli.py"), "eval", "--out", str(part), *args],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    journal = part / "journal.jsonl"
    deadline = time.time() + 120
    n_at_kill = 0
    while time.time() < deadline:
        if journal.exists():
            n_at_kill = journal.read_bytes().count(b'"type":"episode"')
            if n_at_kill >= 3:
                break
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_done = len(read_journal(part)[1])
    assert 3 <= n_done < 12, "the run must have been killed mid-grid"
    res = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "eval", "--out", str(part), *args, "--resume"],
        env=env,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    assert f"{12 - n_done} episodes run, {n_done} already in the journal" in res.stdout
    assert summaries(part) == summaries(full)
    for ta, tb in zip(tables(part), tables(full)):
        assert ta.markdown() == tb.markdown() and ta.latex() == tb.latex()
    assert (part / "report" / "swap.md").read_text() == (full / "report" / "swap.md").read_text()


def test_partial_last_line_is_ignored_and_repaired(tmp_path):
    g = small(tmp_path / "cache", episodes=1, tilts="0")
    run_grid(g, tmp_path / "r")
    j = tmp_path / "r" / "journal.jsonl"
    data = j.read_bytes()
    last = data.rstrip(b"\n").rfind(b"\n") + 1
    j.write_bytes(data[:last] + data[last : last + 40])  # killed while writing the only episode
    assert read_journal(j)[1] == []
    run = run_grid(g, tmp_path / "r", resume=True)
    assert run.n_run == 1 and len(read_journal(j)[1]) == 1
    assert all(json.loads(line) for line in j.read_text().splitlines())


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["--fingertips", "spiky"], "fingertip = 'spiky'"),
        (["--objects", "donut"], "object = 'donut'"),
        (["--tilts", "0,abc"], "tilt = 'abc'"),
        (["--episodes", "0"], "episodes = 0"),
        (["--cap-s", "0"], "cap_s = 0.0"),
        (["--policy", "nope.pt"], "neither a registered name"),
        (["--direction", "2"], "direction = 2"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(tmp_path, argv, msg):
    out = tmp_path / "o"
    res = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "eval", "--out", str(out), *argv],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert res.returncode == 2
    assert res.stderr.startswith("tipcast: error:") and msg in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (out / "journal.jsonl").exists()


def test_trajectories(tmp_path):
    import numpy as np

    from eval.api import evaluate

    g = make_grid(
        fingertips="stock",
        objects="ball",
        tilts="0",
        episodes=1,
        seed=0,
        policy="hold",
        cap_s=0.5,
        cache_candidates=3,
        cache_dir=str(tmp_path / "cache"),
    )
    evaluate(g, tmp_path / "run", workers=1, save_trajectories=True, plots=False)
    z = np.load(tmp_path / "run" / "trajectories" / "stock__ball__0__0.npz")
    assert z["tip_points"].shape == (11, 4, 3) and z["cum_turns"].shape == (11,)
    assert not (tmp_path / "run" / "videos").exists()  # videos (tests/eval/render/test_video.py) only on request


def test_the_policy_file_is_part_of_the_configuration(tmp_path):
    """A re-tuned builtin or another policy file is another run: its sha256 is in the journal's config hash."""
    import hashlib

    from eval.policies import builtin

    g = small(tmp_path / "cache", policy="builtin")
    assert g.config()["policy_sha256"] == hashlib.sha256(builtin.DEFAULT_PATH.read_bytes()).hexdigest()
    assert small(tmp_path / "cache").config()["policy_sha256"] is None  # code-only policy ("hold")
    f = tmp_path / "p.npz"
    f.write_bytes(b"one")
    h1 = small(tmp_path / "cache", policy=str(f)).config_hash()
    f.write_bytes(b"two")
    assert small(tmp_path / "cache", policy=str(f)).config_hash() != h1

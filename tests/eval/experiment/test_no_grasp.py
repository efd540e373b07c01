"""``no_grasp`` cells end to end (real CLI): a cell whose grasp cache holds no grasp stable at every checked tilt
gets one ``no_grasp`` record per episode (nothing simulated) that every report counts as a failed episode."""

from __future__ import annotations

import csv
import json

import pytest

from tests.conftest import run_cli


@pytest.mark.slow
def test_a_cell_without_a_stable_grasp_gives_no_grasp_episodes_counted_as_failures(tmp_path, capsys):
    out = tmp_path / "ev"
    args = ["eval", "--fingertips", "stock", "--objects", "sphere:50:2000", "--tilts", "0", "--episodes", "2"]
    args += ["--cache-candidates", "2", "--cap-s", "1", "--workers", "1", "--cache-dir", tmp_path / "g", "--out", out]
    code, stdout, err = run_cli(args, capsys)  # a 2 kg ball: no candidate grasp of the stock hand holds it
    assert code == 0, err
    assert "stock/sphere_50_2000: 0/2 candidates stable at all tilts" in stdout and "2 episodes run" in stdout
    recs = [json.loads(ln) for ln in (out / "journal.jsonl").read_text().splitlines()]
    eps = [r for r in recs if r.get("type") == "episode"]
    assert [r["index"] for r in eps] == [0, 1]
    for r in eps:
        s = r["summary"]
        assert r["candidate"] is None and r["n_grasps"] == 0 and r["grasp_source"] == "cache"
        assert s["termination"] == "no_grasp" and s["success"] is False and s["duration"] == 0.0
        assert s["rot_turns"] == 0.0 and s["landing"] is None and s["ttft"] is None
    with open(out / "report" / "swap.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert row["n"] == "2" and row["SR"] == "0" and row["Ended early"] == "no grasp 2"
    with open(out / "report" / "extra.csv") as f:
        (row,) = list(csv.DictReader(f))
    # both count as failed episodes: SR 0 / 2 with its Wilson interval, upper bound z^2 / (n + z^2)
    z2 = 1.959963984540054**2
    assert row["No grasp"] == "2" and float(row["SR lo"]) == 0.0
    assert float(row["SR hi"]) == pytest.approx(z2 / (2 + z2), abs=1e-5)
    assert "no grasp 2" in (out / "report" / "report.md").read_text()

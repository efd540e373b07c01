"""Perturbation metrics in ``tipcast sweep --objective`` (issue 25 item 4): parsing, then a tiny grid sweep and a
tiny search from the real CLI (1 grasp, one ramp direction, a short ramp) that run the perturbation each point
needs, journal it, resume it, show it in points.json, summary.md and the heat maps."""

from __future__ import annotations

import json
import math

import pytest

from eval import EvalError
from eval.perturb.journal import read_perturb
from eval.sweep import make_sweep, parse_objective
from tests.conftest import run_cli

TINY = [
    *("--objects", "cylinder", "--tilts", "90", "--episodes", "1", "--cap-s", "1", "--cache-candidates", "3"),
    *("--perturb-grasps", "1", "--perturb-max-force-n", "3", "--perturb-rate-n-per-s", "10"),
]


def test_perturbation_terms_parse_alone_and_weighed():
    o = parse_objective("slip_Y_90")
    (t,) = o.perturb_terms
    assert t.name == "slip_Y_90" and t.directions == ("+Y", "-Y") and t.tilt == 90 and t.unit == "N"
    assert o.rotation_terms == () and not o.binary
    o = parse_objective("sr + 0.5*threshold_pY_90 - 2*stiffness_RZ_0")
    assert [m for _w, m in o.terms] == ["sr", "threshold_pY_90", "stiffness_RZ_0"]
    assert o.perturb_terms[0].directions == ("+Y",) and o.perturb_terms[1].unit == "N m/rad"
    assert o.weight("stiffness_RZ_0") == -2.0 and "Y_c" not in o.describe() and "+Y at tilt 90" in o.describe()
    assert parse_objective("dropped_2_90").binary and parse_objective("kept_2_90").perturb_terms[0].test == "push"
    assert parse_objective("slip_t30_0").perturb_terms[0].directions == ("t30",)
    for bad, needle in (
        ("slip_Q_90", "is not a metric; valid:"),
        ("slip_Y", "is not a metric; valid:"),
        ("grip_Y_90", "slip_Y_90"),
        ("slip_Y_400", "tilt 400"),
        ("kept_0_90", "0 < M <= 100 N"),
        ("slip_Y_90+slip_y_90", "twice"),
    ):
        with pytest.raises(EvalError, match=needle):
            parse_objective(bad)
    with pytest.raises(EvalError, match="perturb_max_force_n"):
        make_sweep(kx="0", ky="0", objective="slip_Y_90", perturb={"max_force": -1.0})
    with pytest.raises(EvalError, match="perturb_grasps = 0"):
        make_sweep(kx="0", ky="0", objective="slip_Y_90", perturb={"grasps": 0})


@pytest.mark.slow
def test_grid_sweep_with_a_perturbation_objective_runs_journals_and_resumes(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["sweep", "--kx", "0:20:2", "--ky", "0", *TINY, "--cache-dir", str(tmp_path / "g"), "--workers", "1"]
    args += ["--out", str(out)]
    code, stdout, err = run_cli([*args, "--objective", "threshold_pY_90"], capsys)
    assert code == 0, err
    assert "perturbation: 2 test records run, 0 already in the journals" in stdout
    doc = json.loads((out / "report" / "points.json").read_text())
    rows = {r["name"]: r for r in doc["points"]}
    for name, r in rows.items():
        header, recs = read_perturb(out / "points" / name / "perturb")
        assert header["config"]["perturb"]["tests"] == ["ramp"] and header["config"]["tilts"] == [90.0]
        assert [(x["test"], x["direction"], x["tilt"]) for x in recs] == [("ramp", "+Y", 90.0)]
        ep = json.loads((out / "points" / name / "journal.jsonl").read_text().splitlines()[1])
        assert recs[0]["candidate"] == ep["candidate"]  # the same start grasp as the point's episode: paired
        v = recs[0]["summary"]
        want = v["slip_load"] if v.get("slip_load") is not None else v.get("drop_load") or v["max_load"]
        assert math.isclose(r["threshold_pY_90"], want) and r["threshold_pY_90_n"] == 1
        assert math.isclose(r["objective"], want) and r["objective_n"] == 1
        assert r["values"]["threshold_pY_90"] == [r["threshold_pY_90"]]  # n < 5: the values, no interval
        assert r["objective_ci"] == [None, None]  # NaN in JSON: no interval
        assert 0 < r["sr_ci"][1] and r["sr_ci"][0] < r["sr_ci"][1]  # exact binomial, never [1, 1] at n = 1
    md = (out / "report" / "summary.md").read_text()
    assert "Perturbation measurement" in md and "threshold_pY_90 (N)" in md and "Ranking rule:" in md
    assert "(n 1: " in md and "ties go to the higher Rot" in md
    assert "threshold_pY_90" in (out / "report" / "points.csv").read_text().splitlines()[0]
    assert (out / "report" / "heatmaps.png").stat().st_size > 10000
    # resumed and re-weighed with the rotation metrics: the journaled perturbation is reused, nothing re-run
    code, stdout, err = run_cli([*args, "--resume", "--no-plots", "--objective", "rot+0.5*threshold_pY_90"], capsys)
    assert code == 0, err
    assert "perturbation: 0 test records run, 2 already in the journals" in stdout
    rows2 = {r["name"]: r for r in json.loads((out / "report" / "points.json").read_text())["points"]}
    for name, r in rows2.items():
        assert math.isclose(r["objective"], r["rot"] + 0.5 * rows[name]["threshold_pY_90"])
    # other perturbation settings: refused before anything runs, one line
    before = (out / "points" / "kx0_ky0" / "perturb" / "perturb.jsonl").read_bytes()
    code, _o, err = run_cli([*args, "--resume", "--objective", "threshold_pY_90", "--perturb-max-force-n", "4"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "other perturbation settings" in err
    assert (out / "points" / "kx0_ky0" / "perturb" / "perturb.jsonl").read_bytes() == before


@pytest.mark.slow
def test_search_with_a_perturbation_objective(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["sweep", "--search", "--kx", "0:20", "--ky", "0:10", *TINY, "--trials", "2", "--batch", "2"]
    args += ["--workers", "1", "--cache-dir", str(tmp_path / "g"), "--objective", "threshold_pY_90", "--out", str(out)]
    code, stdout, err = run_cli(args, capsys)
    assert code == 0, err
    cfg = json.loads((out / "sweep.json").read_text())["config"]
    assert cfg["objective"] == "threshold_pY_90" and cfg["perturb"]["grasps"] == 1
    rows = json.loads((out / "report" / "points.json").read_text())["points"]
    done = [r for r in rows if r.get("n")]
    assert done and all(math.isfinite(r["threshold_pY_90"]) for r in done)
    for r in done:
        assert [t["value"] for t in r["trials"] if t["state"] == "complete"] == [pytest.approx(r["objective"])]
    code, stdout, err = run_cli([*args, "--resume", "--no-plots"], capsys)
    assert code == 0, err and "perturbation: 0 test records run" in stdout

"""tipcast perturb (issue #25): the contact-frame mapping, ramps, impulses and pushes on real MuJoCo scenes, the
journal (resume after a kill, validation), determinism across workers, the paired tables on a known answer, and
bad input through the real CLI."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from eval.errors import EvalError
from eval.perturb.frames import contact_frame_h, direction, parse_directions
from eval.perturb.impulse import impulse
from eval.perturb.ramp import ramp
from eval.perturb.spec import ImpulseSpec, PerturbSpec, RampSpec
from eval.perturb.start import hold_start
from eval.policies import load_policy
from eval.sim.episode import EpisodeSpec
from eval.sim.runner import muted_warnings
from eval.sim.scene import palm_rotation
from tests.conftest import REPO

#: A small run of the CLI: two cast tips, the can palm up, two start grasps from 8 candidates, few tests.
SMALL = [
    "--fingertips",
    "aligned,sphere",
    "--objects",
    "cylinder",
    "--tilts",
    "0",
    "--grasps",
    "2",
    "--cache-candidates",
    "8",
    "--directions",
    "+Y,-Z",
    "--impulse-directions",
    "+Y",
    "--impulses-n-s",
    "0.1",
    "--push-n",
    "0,1",
    "--push-cap-s",
    "1",
    "--no-plots",
]


def _cli(*args, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "cli", *map(str, args)], cwd=REPO, env=env, capture_output=True, text=True, **kw
    )


# ---------------------------------------------------------------- frames
@pytest.mark.parametrize(
    "tilt, x_w, y_w, z_w",
    [
        # R_wh(0) maps palm +x -> world +z, hand y -> world -y, hand z -> world +x (Menagerie's palm quat 0 1 0 1)
        (0.0, (1, 0, 0), (0, 1, 0), (0, 0, -1)),  # palm up: Z_c (into the palm) points down, along gravity
        (90.0, (1, 0, 0), (0, 0, 1), (0, 1, 0)),  # palm sideways: Y_c points up, gravity along -Y_c
        (180.0, (1, 0, 0), (0, -1, 0), (0, 0, 1)),  # palm down: Z_c points up, gravity along -Z_c
    ],
)
def test_contact_directions_in_the_world_at_each_tilt(tilt, x_w, y_w, z_w):
    R = palm_rotation(tilt)
    ep = EpisodeSpec()
    for name, want in (("+X", x_w), ("+Y", y_w), ("+Z", z_w), ("-Y", tuple(-v for v in y_w))):
        w = direction(name).wrench_world(R, 2.0, ep)
        np.testing.assert_allclose(w[:3], 2.0 * np.array(want, float), atol=1e-12)
        assert np.all(w[3:] == 0.0)
    t = direction("+RY").wrench_world(R, 0.5, ep)
    np.testing.assert_allclose(t[3:], 0.5 * np.array(y_w, float), atol=1e-12)
    assert np.all(t[:3] == 0.0)


def test_contact_frame_follows_the_task_axis_and_tangent_angles():
    x, y, z = contact_frame_h(EpisodeSpec())
    np.testing.assert_allclose(x, [0, 0, 1])
    np.testing.assert_allclose(y, [0, -1, 0])
    np.testing.assert_allclose(z, [-1, 0, 0])
    _, y2, _ = contact_frame_h(EpisodeSpec(direction=-1))  # Y_c is the signed task axis
    np.testing.assert_allclose(y2, [0, 1, 0])
    d = direction("t45")
    np.testing.assert_allclose(d.vector_h(), (x + y) / math.sqrt(2), atol=1e-12)
    assert direction("t90").name == "+Y" and direction("t180").name == "-X"
    names = [d.name for d in parse_directions("tangent8,+Z,+Y")]
    assert names == ["+X", "t45", "+Y", "t135", "-X", "t225", "-Y", "t315", "+Z"]


@pytest.mark.parametrize("bad", ["+W", "t360", "RX", "x", "t-10"])
def test_unknown_directions_are_refused(bad):
    with pytest.raises(EvalError, match="valid"):
        parse_directions(bad)


def test_a_ramp_that_never_ends_is_refused():
    with pytest.raises(EvalError, match="never ends"):
        RampSpec(rate=0.01, max_force=40.0)
    with pytest.raises(EvalError, match="rate_n_per_s"):
        RampSpec(rate=0.0)
    with pytest.raises(EvalError, match="max_force_n"):
        RampSpec(max_force=math.inf)
    with pytest.raises(EvalError, match="torque"):
        ImpulseSpec(directions=("+RX",))


# ---------------------------------------------------------------- ramps and impulses on a real held start
@pytest.fixture(scope="module")
def held(cyl_scene, cyl_grasp):
    """The stock tip's canonical claw on the can, palm up, settled and held by the gait's hold mode."""
    policy = load_policy("builtin-hold")
    with muted_warnings():
        return hold_start(cyl_scene, policy, cyl_grasp, 0, EpisodeSpec(), 0.5, 12.0)


def test_ramp_into_the_palm_is_stiff_and_a_larger_push_ramps_further(held):
    small = RampSpec(directions=("+Z",), rate=10.0, max_force=5.0)
    large = RampSpec(directions=("+Z",), rate=10.0, max_force=20.0)
    with muted_warnings():
        a = ramp(held.fork(), direction("+Z"), small)
        b = ramp(held.fork(), direction("+Z"), large)
    assert a["outcome"] == "held" and a["end_load"] == 5.0
    assert a["stiffness"] is not None and 0.0 < a["stiffness"] < math.inf  # N/mm: the palm and the pads resist
    assert b["end_load"] > a["end_load"] and b["end_disp"] > a["end_disp"] > 0.0
    # the same prefix of the ramp gives the same curve, bit for bit
    n = len(a["curve_load"])
    assert b["curve_load"][:n] == a["curve_load"] and b["curve_disp"][:n] == a["curve_disp"]


def test_ramp_off_axis_slides_then_drops(held):
    rs = RampSpec(directions=("+Y",))
    with muted_warnings():
        s = ramp(held.fork(), direction("+Y"), rs)
    assert s["outcome"] == "dropped" and s["slip_load"] is not None and s["drop_load"] is not None
    assert 0.0 < s["slip_load"] <= s["drop_load"] < rs.max_force
    assert s["slip_rel_weight"] == pytest.approx(s["slip_load"] / s["weight_n"], rel=1e-4)
    assert s["curve_disp"][-1] > 0.0 and s["load_unit"] == "N" and s["disp_unit"] == "mm"


def test_forks_are_exact_copies(held):
    rs = RampSpec(directions=("-Y",), max_force=8.0)
    with muted_warnings():
        first = ramp(held.fork(), direction("-Y"), rs)
        ramp(held.fork(), direction("+X"), rs)  # another test in between changes nothing
        again = ramp(held.fork(), direction("-Y"), rs)
    assert first == again


def test_impulse_recovers_when_small_and_drops_when_large(held):
    spec, rs = ImpulseSpec(), RampSpec()
    with muted_warnings():
        small = impulse(held.fork(), direction("-Z"), 0.05, spec, rs)
        large = impulse(held.fork(), direction("-Z"), 3.0, spec, rs)
    assert small["outcome"] == "recovered" and small["residual_mm"] <= 2.0 and not small["dropped"]
    assert large["outcome"] == "dropped" and large["dropped"] and large["peak_mm"] > small["peak_mm"]
    assert small["force_n"] == pytest.approx(0.05 / 0.05)


def test_perturb_spec_round_trip():
    spec = PerturbSpec(tests=("push", "ramp"))
    assert spec.tests == ("ramp", "push")
    assert PerturbSpec.from_dict(spec.to_dict()) == spec
    assert spec.push.magnitudes[0] == 0.0  # the unpushed baseline is always run


# ---------------------------------------------------------------- the CLI: runs, resume, determinism
@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("perturb") / "run"
    p = _cli("perturb", *SMALL, "--workers", "1", "--out", out)
    assert p.returncode == 0, p.stderr
    return out


def _records(out: Path) -> list[dict]:
    from eval.perturb.journal import read_perturb

    return sorted(read_perturb(out)[1], key=lambda r: r["key"])


def test_a_small_run_journals_every_test_and_reports(small_run):
    recs = _records(small_run)
    # 2 tips x 2 grasps x (2 ramps + 1 impulse + 2 pushes)
    assert len(recs) == 2 * 2 * 5
    assert {r["test"] for r in recs} == {"ramp", "impulse", "push"}
    by_tip = {}
    for r in recs:
        by_tip.setdefault(r["tip"], set()).add((r["index"], r["candidate"]))
    # both tips keep the canonical claw (candidate 0) and the deal is the evaluation's
    assert all(c is not None for v in by_tip.values() for _i, c in v)
    report = (small_run / "report" / "report.md").read_text()
    assert "hypothesis" in report and (small_run / "report" / "ramps.csv").is_file()
    assert (small_run / "contact.json").is_file()


@pytest.mark.slow
def test_two_workers_give_the_same_records(small_run, tmp_path):
    out = tmp_path / "two"
    p = _cli("perturb", *SMALL, "--workers", "2", "--out", out)
    assert p.returncode == 0, p.stderr
    assert _records(out) == _records(small_run)


@pytest.mark.slow
def test_resume_after_a_kill_loses_and_repeats_nothing(small_run, tmp_path):
    out = tmp_path / "killed"
    args = ["perturb", *SMALL, "--workers", "1", "--out", out]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "cli", *map(str, args)],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    journal = out / "perturb.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (journal.exists() and journal.read_bytes().count(b'"type":"perturb"') >= 5):
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    n_before = journal.read_bytes().count(b'"type":"perturb"')
    assert 5 <= n_before < 20, "the run must have been killed mid-grid"
    with open(journal, "ab") as fh:  # a killed write leaves a partial last line
        fh.write(b'{"type":"perturb","key":"aligned|cyl')
    p = _cli(*args)
    assert p.returncode == 2 and "--resume" in p.stderr  # an existing journal needs --resume
    p = _cli(*args, "--resume")
    assert p.returncode == 0, p.stderr
    assert f"{20 - n_before} test records run, {n_before} already in the journal" in p.stdout
    lines = journal.read_bytes().splitlines()
    assert len(lines) == 21 and all(line.endswith(b"}") for line in lines)
    assert _records(out) == _records(small_run)
    other = [a if a != "0,1" else "0,2" for a in args]  # another configuration must not resume this journal
    p = _cli(*other, "--resume")
    assert p.returncode == 2 and "different grid configuration" in p.stderr


@pytest.mark.parametrize(
    "flag, value, needle",
    [
        ("--directions", "+W", "--directions: direction '+W' does not exist; valid:"),
        ("--impulses-n-s", "-0.1", "--impulses-n-s = -0.1 N s is negative"),
        ("--push-n", "1,-2", "--push-n = -2 N is negative"),
        ("--rate-n-per-s", "0.001", "the ramp never ends"),
        ("--rate-n-per-s", "0", "--rate-n-per-s = 0 N/s; valid: (0, 1000] N/s"),
        ("--max-force-n", "inf", "--max-force-n = inf N; valid"),
        ("--tests", "ramp,spin", "--tests: 'spin' is not a test; valid: ramp, impulse, push"),
        ("--bound-mm", "0", "--bound-mm = 0 mm; valid: [0.5, 80] mm"),
        ("--grasps", "0", "--grasps = 0; valid: 1..10000"),
        ("--impulse-directions", "+RX", "is a torque"),
    ],
)
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, flag, value, needle):
    out = tmp_path / "out"
    p = _cli("perturb", *SMALL, flag, value, "--out", out)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tipcast: error: ") and needle in lines[0], p.stderr
    assert not out.exists()


def test_a_damaged_journal_is_refused_naming_the_line(small_run, tmp_path):
    import shutil

    from eval.perturb.journal import read_perturb

    run = tmp_path / "run"
    shutil.copytree(small_run, run)
    with open(run / "perturb.jsonl", "ab") as fh:
        fh.write(b'{"type":"perturb","key":"x","summary":{}}\n')
    with pytest.raises(EvalError, match="line 22 is damaged"):
        read_perturb(run)


# ---------------------------------------------------------------- the paired tables on a known answer
def _synthetic(tmp_path: Path, y_thresholds: dict, x_thresholds: dict) -> Path:
    """A journal of ramps only: per tip, 6 grasps (candidates 0..5) with the given threshold along +Y / +X
    plus a grasp-specific offset shared by every tip (pairing removes it)."""
    from eval.experiment.journal import Journal
    from eval.perturb.journal import PERTURB
    from eval.perturb.keys import record_key
    from eval.perturb.options import make_perturb_grid
    from eval.perturb.spec import StartTask

    tips = ",".join(y_thresholds)
    pg = make_perturb_grid(fingertips=tips, tilts="90", grasps=6, tests="ramp", directions="+X,+Y")
    out = tmp_path / "syn"
    with Journal(out, pg.config(), pg.config_hash(), False, PERTURB) as j:
        for tip in y_thresholds:
            for i in range(6):
                offset = [0.0, 3.0, -2.0, 5.0, 1.0, -4.0][i]  # big between-grasp spread, the same on every tip
                noise = 0.01 * ((i * 7 + len(tip)) % 5 - 2)
                for dname, table in (("+X", x_thresholds), ("+Y", y_thresholds)):
                    st = StartTask(tip, "cylinder", 90.0, i)
                    s = {
                        "outcome": "dropped",
                        "slip_load": table[tip] + offset + noise,
                        "drop_load": table[tip] + offset + 1.0,
                        "max_load": 40.0,
                        "stiffness": 10.0,
                        "weight_n": 0.2,
                        "curve_load": [0.0, 1.0],
                        "curve_disp": [0.0, 0.1],
                    }
                    j.append(
                        {
                            "key": record_key(st, "ramp", dname, None),
                            "tip": tip,
                            "object": "cylinder",
                            "tilt": 90.0,
                            "index": i,
                            "candidate": 10 + i,
                            "seed": i,
                            "test": "ramp",
                            "direction": dname,
                            "magnitude": None,
                            "summary": s,
                        }
                    )
    return out


def test_paired_tables_on_a_known_answer(tmp_path):
    from eval.perturb.report import load_summary, write_report
    from eval.perturb.summary import Cell

    y = {"aligned": 15.0, "flat": 15.0, "sphere": 12.0, "orth": 12.0}
    x = {"aligned": 14.0, "flat": 14.0, "sphere": 14.0, "orth": 14.0}
    out = _synthetic(tmp_path, y, x)
    s = load_summary(out)
    cell = Cell("cylinder", 90.0, "ramp", "+Y", None)
    c = s.paired(cell, "aligned", "sphere", "threshold")
    assert c.n == 6 and c.diff == pytest.approx(3.0, abs=0.05) and c.separates
    # unpaired, the between-grasp spread (offsets of +-5 N) would swamp the 3 N difference
    assert s.mean(cell, "aligned", "threshold")[2] < s.mean(cell, "sphere", "threshold")[3]
    h = s.hypothesis("cylinder", 90.0, "+Y")
    assert h["verdict"] == "supported"
    assert s.x_similar("cylinder", 90.0, "+X")["similar"]
    files = write_report(out, with_plots=False)
    differ = (out / "report" / "differ.md").read_text()
    assert "aligned > sphere by 3" in differ and "flat > orth by 3" in differ
    assert "+X** (pairs of n 6-6): no pair differs" in differ
    report = (out / "report" / "report.md").read_text()
    assert "**Verdict: the simulation supports the hypothesis** over 1" in report
    assert any(f.name == "ramps.csv" for f in files)
    # the opposite order contradicts it
    out2 = _synthetic(tmp_path / "b", {"aligned": 10.0, "flat": 10.0, "sphere": 13.0, "orth": 13.0}, x)
    assert load_summary(out2).hypothesis("cylinder", 90.0, "+Y")["verdict"] == "contradicted"


def test_report_is_byte_identical_for_the_same_journal(small_run, tmp_path):
    import shutil

    from eval.perturb.report import write_report

    run = tmp_path / "run"
    shutil.copytree(small_run, run)
    write_report(run, with_plots=True)
    first = {p.name: p.read_bytes() for p in (run / "report").iterdir()}
    write_report(run, with_plots=True)
    assert {p.name: p.read_bytes() for p in (run / "report").iterdir()} == first
    assert json.loads((run / "contact.json").read_text())

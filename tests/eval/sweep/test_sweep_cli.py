"""Bad input to ``tipcast sweep`` and to the new ``tipcast eval --fingertips`` / ``--hand`` forms (issue 13), as
tests/test_cli_edges.py checks every command: exit code 2, one stderr line ``tipcast: error: ...`` naming the
parameter (and the valid range), no traceback, nothing on disk changed."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.conftest import REPO, run_cli
from tests.test_cli_edges import _check_refused, snapshot

SW = ["sweep", "--kx", "0:25:2", "--ky", "0", "--tilts", "0", "--episodes", "1", "--cap-s", "1"]


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory):
    """(Read-only for the tests: each checks that nothing in it changed.) OUT holds a sweep header (of the SW
    sweep) and a user's note; FOREIGN holds a user's 'report' file and a points/ folder without a sweep; DESIGN
    is a fingertip design folder (not a hand variant)."""
    from eval.sweep import make_sweep
    from eval.sweep.store import write_header

    b = tmp_path_factory.mktemp("sweep_cli") / "box"
    (b / "OUT").mkdir(parents=True)
    write_header(make_sweep(kx="0:25:2", ky="0", objects="cylinder", tilts="0", episodes=1, cap_s=1.0), b / "OUT")
    (b / "OUT" / "notes.txt").write_text("mine\n")
    (b / "FOREIGN" / "points").mkdir(parents=True)
    (b / "FOREIGN2").mkdir()
    (b / "FOREIGN2" / "report").write_text("my report\n")
    (b / "afile").write_text("precious\n")
    import fingertips as ft
    from fingertips.design import write_designs

    write_designs([ft.preset("flat")], b / "DESIGN")
    return b


CASES = [
    ("kx-empty", ["sweep", "--kx", "", "--ky", "0"], "--kx = '' is empty"),
    ("kx-reversed", ["sweep", "--kx", "10:0:3", "--ky", "0"], "reversed"),
    ("kx-n-zero", ["sweep", "--kx", "0:10:0", "--ky", "0"], "N = 0 points; valid: N >= 1"),
    ("kx-n-negative", ["sweep", "--kx", "0:10:-2", "--ky", "0"], "valid: N >= 1"),
    ("kx-n-float", ["sweep", "--kx", "0:10:2.5", "--ky", "0"], "whole number"),
    ("kx-nan", ["sweep", "--kx", "nan:10:3", "--ky", "0"], "not finite"),
    ("ky-inf", ["sweep", "--kx", "0:10:3", "--ky", "0:inf:2"], "--ky"),
    ("kx-empty-range", ["sweep", "--kx", "5:5:3", "--ky", "0"], "empty range"),
    ("kx-envelope", ["sweep", "--kx", "0:90:3", "--ky", "0"], "valid: |kx| < 83.3 1/m"),
    ("ky-envelope", ["sweep", "--kx", "0", "--ky", "-75:0:2"], "valid: |ky| < 74.3 1/m"),
    ("objective-unknown", [*SW, "--objective", "speed"], "--objective = 'speed'"),
    ("objective-bad-weight", [*SW, "--objective", "sr+0*rot"], "--objective"),
    ("objective-perturb-dir", [*SW, "--objective", "slip_Q_90"], "'slip_q_90' is not a metric; valid: sr, rot"),
    ("objective-perturb-form", [*SW, "--objective", "sr+slip_Y"], "slip_Y_90"),  # the error lists the forms
    ("objective-perturb-tilt", [*SW, "--objective", "slip_Y_400"], "tilt 400 deg; valid: -360 < tilt < 360"),
    ("perturb-grasps", [*SW, "--objective", "slip_Y_90", "--perturb-grasps", "0"], "--perturb-grasps = 0"),
    ("perturb-force", [*SW, "--objective", "slip_Y_90", "--perturb-max-force-n", "-1"], "--perturb-max-force-n = -1"),
    ("search-with-n", ["sweep", "--search", "--kx", "0:10:3", "--ky", "0:5"], "N is for grid sweeps"),
    ("search-one-value", ["sweep", "--search", "--kx", "5", "--ky", "0:5"], "--kx"),
    ("sampler", ["sweep", "--search", "--kx", "0:10", "--ky", "0:5", "--sampler", "random"], "--sampler"),
    ("trials-zero", ["sweep", "--search", "--kx", "0:10", "--ky", "0:5", "--trials", "0"], "--trials = 0"),
    (
        "min-episodes",
        ["sweep", "--search", "--kx", "0:10", "--ky", "0:5", "--episodes", "2", "--min-episodes", "3"],
        "--min-episodes = 3; valid: 1..2",
    ),
    ("eta", ["sweep", "--search", "--kx", "0:10", "--ky", "0:5", "--eta", "1"], "--eta = 1"),
    ("episodes-zero", [*SW[:7], "--episodes", "0"], "--episodes = 0"),
    ("bed", [*SW, "--bed-mm", "180,,"], "--bed-mm"),
    ("tilts", [*SW[:5], "--tilts", "0,"], "--tilts"),
    ("objects", [*SW, "--objects", "cube"], "object"),
    ("address-no-ray", [*SW, "--address", "127.0.0.1:6379"], "--address"),
    ("executor", [*SW, "--executor", "slurm"], "executor"),
    ("workers", [*SW, "--workers", "0"], "workers"),
    ("resume-nothing", [*SW, "--resume", "--out", "{BOX}/new"], "holds no sweep"),
    ("resume-another", [*SW[:2], "0:25:3", *SW[3:], "--resume"], "another sweep (its kx.n differs)"),
    ("exists-no-resume", [*SW], "already holds a sweep; pass --resume"),
    ("out-file", [*SW, "--out", "{BOX}/afile"], "--out"),
    ("out-foreign-points", [*SW, "--out", "{BOX}/FOREIGN"], "points exists without a sweep.json"),
    ("out-foreign-report", [*SW, "--out", "{BOX}/FOREIGN2"], "report"),
    ("cache-dir-file", [*SW, "--cache-dir", "{BOX}/afile", "--out", "{BOX}/new"], "--cache-dir"),
    # tipcast eval: the new fingertip items and --hand
    ("eval-pair-envelope", ["eval", "--fingertips", "stock,90:5", "--out", "{BOX}/new"], "|kx| < 83.3"),
    ("eval-pair-nan", ["eval", "--fingertips", "nan:5", "--out", "{BOX}/new"], "kx = nan is not a finite"),
    ("eval-pair-three", ["eval", "--fingertips", "1:2:3", "--out", "{BOX}/new"], "not a curvature pair"),
    ("eval-item-unknown", ["eval", "--fingertips", "round", "--out", "{BOX}/new"], "valid: a preset"),
    (
        "eval-design-missing",
        ["eval", "--fingertips", "{BOX}/nothing/design.json", "--out", "{BOX}/new"],
        "not a fingertip design",
    ),
    ("eval-hand-plain", ["eval", "--hand", "{BOX}/OUT", "--out", "{BOX}/new"], "not a tipcast hand variant"),
    (
        "eval-hand-design",
        ["eval", "--hand", "{BOX}/DESIGN/flat", "--out", "{BOX}/new"],
        "holds a tipcast 'fingertip design', not a hand variant",
    ),
    ("eval-hand-missing", ["eval", "--hand", "{BOX}/nothing", "--out", "{BOX}/new"], "--hand"),
    ("eval-hand-file", ["eval", "--hand", "{BOX}/afile", "--out", "{BOX}/new"], "is not a folder"),
    ("eval-hand-empty", ["eval", "--hand", "", "--out", "{BOX}/new"], "--hand = '' is empty"),
]


@pytest.mark.parametrize("args,needle", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_refused(sandbox, capsys, args, needle):
    argv = [str(a).format(BOX=sandbox) for a in args]
    if "--out" not in argv:
        argv += ["--out", str(sandbox / "OUT")]
    before = snapshot(sandbox)
    code, _out, err = run_cli(argv, capsys)
    _check_refused(code, err, needle, before, snapshot(sandbox))


def test_as_a_user_would(tmp_path):  # noqa: D103
    """One case as a separate process, as a user types it."""
    proc = subprocess.run(
        [sys.executable, "-m", "cli", "sweep", "--kx", "10:0:3", "--ky", "0", "--out", str(tmp_path / "o")],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and proc.stderr.startswith("tipcast: error: --kx = '10:0:3' is reversed")
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()

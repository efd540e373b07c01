"""The fingertip and analyze commands end to end: files, determinism, one-line errors, no partial output."""

import json
import subprocess
import sys

import pytest

from tests.conftest import REPO, run_cli


def test_fingertip_preset_writes_meshes_and_design(tmp_path, capsys):
    code, out, err = run_cli(["fingertip", "--preset", "aligned", "--out", tmp_path], capsys)
    assert code == 0, err
    d = tmp_path / "aligned"
    for part in ("outer", "skin", "core"):
        assert (d / f"{part}.stl").stat().st_size > 1000
        assert (d / f"{part}.obj").stat().st_size > 1000
    rec = json.loads((d / "design.json").read_text())
    assert rec["spec"]["kx"] == 25.0 and rec["units"]["mesh_files"] == "mm"
    assert abs(rec["measured_curvature"]["kx"] - 25.0) < 0.5
    assert rec["masses"]["skin"] > 0.005 and rec["masses"]["core"] > 0.002
    assert set(rec["analysis"]) == {"cylinder", "sphere", "cuboid"}


def test_custom_pair_and_all_presets(tmp_path, capsys):
    code, _, err = run_cli(["fingertip", "--kx", "25", "--ky", "10", "--out", tmp_path], capsys)
    assert code == 0, err
    assert (tmp_path / "kx25_ky10" / "design.json").exists()  # the name eval and sweep give the pair too
    code, _, err = run_cli(["fingertip", "--all-presets", "--out", tmp_path / "all"], capsys)
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "all").iterdir()) == sorted(
        ["stock", "flat", "sphere", "aligned", "orth"]
    )


@pytest.mark.slow
def test_two_runs_in_separate_processes_are_byte_identical(tmp_path):
    outs = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        subprocess.run(
            [sys.executable, "-m", "cli", "fingertip", "--preset", "sphere", "--out", str(out)],
            cwd=REPO,
            check=True,
            capture_output=True,
        )
        outs.append({p.name: p.read_bytes() for p in (out / "sphere").iterdir()})
    assert outs[0] == outs[1]


@pytest.mark.parametrize(
    "args,words",
    [
        (["--kx", "90", "--ky", "0"], "kx = 90"),
        (["--kx", "0", "--ky", "70"], "skin"),
        (["--kx", "nan"], "nan"),
        (["--preset", "sphere", "--width-mm", "-5"], "--width-mm = -5 mm"),
        (["--preset", "stock", "--width-mm", "nan"], "--width-mm = nan"),
        (["--kx", "10", "--ky", "0", "--name", "."], "--name = '.'"),
        (["--kx", "abc"], "--kx"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "out"
    code, stdout, err = run_cli(["fingertip", *args, "--out", out], capsys)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())


def test_subprocess_error_has_no_traceback(tmp_path):
    p = subprocess.run(
        [sys.executable, "-m", "cli", "fingertip", "--kx", "100", "--out", str(tmp_path / "x")],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.count("\n") == 1


def test_analyze_json(capsys):
    code, out, err = run_cli(
        ["analyze", "--all-presets", "--object", "cylinder", "--radius-mm", "28", "--json"], capsys
    )
    assert code == 0, err
    rows = {r["fingertip"]: r for r in json.loads(out)}
    assert rows["aligned"]["mobility_x"] == "high" and rows["aligned"]["mobility_y"] == "zero"
    code, out, _ = run_cli(["analyze", "--preset", "orth", "--load-n", "2"], capsys)
    assert code == 0 and "orth" in out and "nonzero" in out


def test_every_command_documents_its_flags(capsys):
    for cmd in ("fingertip", "analyze", "demo"):
        code, out, _ = run_cli([cmd, "--help"], capsys)
        assert code == 0 and "Usage" in out

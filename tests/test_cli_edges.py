"""Hostile and invalid input for every command, as a user would type it (issue #11).

Contract for every bad input: exit code 2, exactly one stderr line ``tipcast: error: ...`` naming the
parameter, no traceback, and nothing on disk changed (a snapshot of a pre-filled sandbox, bytes included,
is compared before and after). tipcast replaces only folders it wrote itself (marker ``.tipcast``).

Most cases run ``cli.main`` in-process (the same entry point and exit-code contract, milliseconds each);
:func:`test_as_a_user_would_in_subprocesses` runs a representative subset as ``python -m cli`` and
:func:`test_ctrl_c_prints_aborted_and_resume_loses_nothing` sends a real SIGINT to a running grid.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from tests.conftest import REPO, run_cli

EV = [
    "--fingertips",
    "stock",
    "--objects",
    "cylinder",
    "--tilts",
    "0",
    "--episodes",
    "2",
    "--cap-s",
    "1",
    "--workers",
    "1",
    "--no-grasp-cache",
]
LONG_NAME = "x" * 300


# ---------------------------------------------------------------- sandbox and snapshots
def snapshot(root: Path) -> dict:
    """Every entry under ``root``: files with their bytes, folders, links with their targets."""
    snap = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = p.relative_to(root).as_posix()
            if p.is_symlink():
                snap[rel] = ("link", os.readlink(p))
            elif p.is_dir():
                snap[rel] = ("dir",)
            else:
                snap[rel] = ("file", p.read_bytes())
    return snap


def _mlp_arrays(**change):
    from eval.sim.interface import PolicySpec

    spec = PolicySpec(name="t")
    arrays = {
        "spec": np.array(json.dumps(spec.to_dict())),
        "W0": np.zeros((spec.n_obs, 16)),
        "b0": np.zeros(16),
        "activation": np.array("tanh"),
        "output_activation": np.array("none"),
    }
    arrays.update(change)
    return {k: v for k, v in arrays.items() if v is not None}


def _onnx_model(path: Path, weight: np.ndarray) -> None:
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    graph = helper.make_graph(
        [helper.make_node("MatMul", ["obs", "W"], ["act"])],
        "t",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, weight.shape[0]])],
        [helper.make_tensor_value_info("act", TensorProto.FLOAT, [1, 16])],
        [numpy_helper.from_array(weight.astype(np.float32), "W")],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.save(model, str(path))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """Bad input files (read-only for the tests): meshes, policies, ONNX sidecars."""
    d = tmp_path_factory.mktemp("inputs")
    can = trimesh.creation.cylinder(radius=0.028, height=0.13, sections=16)
    (d / "garbage.stl").write_bytes(bytes(range(256)) * 8)
    (d / "empty.stl").write_bytes(b"")
    (d / "text.stl").write_text("this is not a mesh\n")
    (d / "ascii.stl").write_text(can.export(file_type="stl_ascii"))
    mm = can.copy()
    mm.apply_scale(1000.0)
    (d / "can_mm.stl").write_bytes(mm.export(file_type="stl"))
    np.savez(d / "spec_not_json.npz", **_mlp_arrays(spec=np.array("{not json")))
    np.savez(d / "spec_list.npz", **_mlp_arrays(spec=np.array("[1, 2]")))
    np.savez(d / "spec_history.npz", **_mlp_arrays(spec=np.array('{"name": "t", "history": "abc"}')))
    np.savez(d / "object_array.npz", **_mlp_arrays(W0=np.array([{"a": 1}, None], dtype=object)))
    np.savez(d / "missing_bias.npz", **_mlp_arrays(W1=np.zeros((16, 16))))
    np.savez(d / "gap.npz", **_mlp_arrays(W2=np.zeros((16, 16)), b2=np.zeros(16)))
    np.savez(d / "one_d.npz", **_mlp_arrays(W0=np.zeros(32)))
    np.savez(d / "nan.npz", **_mlp_arrays(W0=np.full((32, 16), np.nan)))
    with zipfile.ZipFile(d / "broken_member.npz", "w") as z:
        buf = d / "tmp.npz"
        np.savez(buf, **_mlp_arrays())
        with zipfile.ZipFile(buf) as src:
            for name in src.namelist():
                z.writestr(name, src.read(name) if name != "W0.npy" else b"\x93NUMPY garbage")
        buf.unlink()
    (d / "truncated.npz").write_bytes((d / "nan.npz").read_bytes()[:200])
    for name, text in (
        ("truncated", '{"name": "t", "hist'),
        ("empty", ""),
        ("list", "[1, 2]"),
        ("history", '{"name": "t", "history": "abc"}'),
        ("latin1", '{"name": "\xe9"}'),
    ):
        _onnx_model(d / f"side_{name}.onnx", np.zeros((32, 16)))
        (d / f"side_{name}.json").write_bytes(text.encode("latin-1"))
    _onnx_model(d / "nan.onnx", np.full((32, 16), np.nan))
    (d / "nan.json").write_text(json.dumps({"name": "t"}))
    return d


@pytest.fixture
def box(tmp_path) -> Path:
    """A sandbox with a user's files: OUT/ (notes, a folder named like a design, a 'report' file, a 'hands'
    folder like the demo's), and a file."""
    b = tmp_path / "box"
    out = b / "OUT"
    (out / "aligned").mkdir(parents=True)
    (out / "notes.txt").write_text("my notes\n")
    (out / "aligned" / "mine.txt").write_text("my own aligned tip\n")
    (out / "report").write_text("my report, a file\n")
    (out / "hands").mkdir()
    (out / "hands" / "mine.txt").write_text("my hand models\n")
    (b / "afile").write_text("precious\n")
    return b


def _fill(args, box: Path, inputs: Path):
    return [str(a).format(OUT=box / "OUT", NEW=box / "new", FILE=box / "afile", IN=inputs, BOX=box) for a in args]


def _check_refused(code, err, needle, before, after):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert "Traceback" not in err
    assert len(lines) == 1 and lines[0].startswith("tipcast: error: "), err
    assert needle in lines[0], lines[0]
    assert after == before, "the command changed files on disk"


# ---------------------------------------------------------------- the table of bad inputs
_OUT_CMDS = {
    "fingertip": (["fingertip", "--preset", "aligned", "--out"], "--out"),
    "mold": (["mold", "--preset", "aligned", "--out"], "--out"),
    "hand": (["hand", "--preset", "aligned", "--out"], "--out"),
    "eval": (["eval", *EV, "--out"], "--out"),
    "demo": (["demo", "--quick"], "OUT"),
    "report": (["report"], "OUT"),
}
_BAD_OUT = {
    "empty": "",
    "a-file": "{FILE}",
    "under-a-file": "{FILE}/sub",
    "proc": "/proc/tipcast-edge",
    "sys": "/sys/tipcast-edge",
    "dev-null": "/dev/null",
    "dev-full": "/dev/full",
    "name-too-long": "{NEW}/" + LONG_NAME,
    "path-too-long": "{NEW}/" + "/".join(["y" * 200] * 25),
}
CASES = [
    (f"{cmd}-out-{bad}", [*args, value], needle)
    for cmd, (args, needle) in _OUT_CMDS.items()
    for bad, value in _BAD_OUT.items()
]
CASES += [
    # cache folders
    ("hand-cache-file", ["hand", "--preset", "aligned", "--out", "{NEW}", "--cache-dir", "{FILE}"], "--cache-dir"),
    ("hand-cache-proc", ["hand", "--preset", "aligned", "--out", "{NEW}", "--cache-dir", "/proc/x"], "--cache-dir"),
    ("hand-cache-empty", ["hand", "--preset", "aligned", "--out", "{NEW}", "--cache-dir", ""], "--cache-dir"),
    ("eval-cache-file", ["eval", "--fingertips", "stock", "--out", "{NEW}", "--cache-dir", "{FILE}"], "--cache-dir"),
    ("eval-cache-long", ["eval", "--out", "{NEW}", "--cache-dir", "{NEW}/" + LONG_NAME], "--cache-dir"),
    # --name is one safe path component (data loss: '.' wrote into OUT and deleted the rest)
    *[
        (f"{cmd}-name-{label}", [cmd, "--kx", "10", "--ky", "0", "--name", name, "--out", "{OUT}"], "--name")
        for cmd in ("fingertip", "mold", "hand")
        for label, name in (
            ("dot", "."),
            ("dotdot", ".."),
            ("300-chars", LONG_NAME),
            ("tab", "a\tb"),
            ("slash", "a/b"),
            ("hidden", ".x"),
            ("dash", "-rf"),
            ("space", "a b"),
        )
    ],
    ("demo-user-stage-folder", ["demo", "--quick", "{OUT}"], "hands"),
    ("name-with-preset", ["fingertip", "--preset", "aligned", "--name", "mine", "--out", "{NEW}"], "--name"),
    # numbers in the flag's own unit; stock ignores nothing silently
    ("stock-width-nan", ["fingertip", "--preset", "stock", "--width-mm", "nan", "--out", "{NEW}"], "--width-mm = nan"),
    (
        "stock-skin-neg",
        ["fingertip", "--preset", "stock", "--skin-min-mm", "-5", "--out", "{NEW}"],
        "--skin-min-mm = -5 mm",
    ),
    ("stock-width-valid", ["fingertip", "--preset", "stock", "--width-mm", "30", "--out", "{NEW}"], "--width-mm"),
    ("width-nan-in-mm", ["mold", "--preset", "aligned", "--width-mm", "nan", "--out", "{NEW}"], "8 to 80 mm"),
    ("width-inf", ["fingertip", "--preset", "aligned", "--width-mm", "inf", "--out", "{NEW}"], "--width-mm = inf"),
    ("kx-nan", ["fingertip", "--kx", "nan", "--ky", "0", "--out", "{NEW}"], "--kx = nan"),
    ("bed-empty-item", ["mold", "--preset", "aligned", "--bed-mm", "180,,", "--out", "{NEW}"], "bed_mm"),
    ("clearance-nan", ["mold", "--preset", "aligned", "--clearance-mm", "nan", "--out", "{NEW}"], "clearance"),
    (
        "max-hulls-huge",
        ["hand", "--kx", "-10", "--ky", "0", "--max-hulls", "10" * 12, "--out", "{NEW}"],
        "max_convex_hull",
    ),
    ("friction-nan", ["hand", "--preset", "aligned", "--friction", "nan", "--out", "{NEW}"], "friction"),
    ("base-long", ["hand", "--preset", "aligned", "--base", "{NEW}/" + LONG_NAME + ".xml", "--out", "{NEW}"], "base"),
    ("base-folder", ["hand", "--preset", "aligned", "--base", "{BOX}", "--out", "{NEW}"], "base"),
    *[
        (f"task-axis-{v}", ["eval", *EV, "--task-axis", v, "--out", "{NEW}"], "--task-axis")
        for v in ("nan,0,0", "inf,0,0", "1e400,0,0", "0,0,0", "1,0", "1,,0", "1e308,1e308,0", "1e-200,0,0")
    ],
    ("seed-negative", ["eval", *EV, "--seed", "-1", "--out", "{NEW}"], "--seed = -1"),
    ("seed-2-32", ["eval", *EV, "--seed", "4294967296", "--out", "{NEW}"], "--seed = 4294967296"),
    ("fingertips-empty-item", ["eval", "--fingertips", "stock,,aligned", "--out", "{NEW}"], "--fingertips"),
    ("tilts-trailing-comma", ["eval", "--tilts", "0,", "--out", "{NEW}"], "--tilts"),
    ("objects-empty-item", ["eval", "--objects", "cylinder,,ball", "--out", "{NEW}"], "--objects"),
    ("objects-empty", ["eval", "--objects", "", "--out", "{NEW}"], "--objects"),
    ("object-size-in-mm", ["eval", *EV[2:], "--objects", "cylinder:-5x130:17", "--out", "{NEW}"], "size = -5x130 mm"),
    ("object-mass-in-g", ["eval", *EV[2:], "--objects", "sphere:50:nan", "--out", "{NEW}"], "mass = nan g"),
    ("workers-0", ["eval", *EV[:-3], "--workers", "0", "--out", "{NEW}"], "workers = 0"),
    ("executor-bad", ["eval", *EV, "--executor", "dask", "--out", "{NEW}"], "executor"),
    ("tilt-nan", ["eval", "--tilts", "nan", "--out", "{NEW}"], "tilt = nan"),
    # mesh objects: refused before the journal header is written
    *[
        (f"mesh-{n}", ["eval", *EV[:2], *EV[4:], "--objects", f"mesh:{{IN}}/{n}.stl:20", "--out", "{NEW}"], "mesh file")
        for n in ("garbage", "empty", "text", "ascii", "can_mm", "missing")
    ],
    ("mesh-folder", ["eval", *EV[:2], *EV[4:], "--objects", "mesh:{IN}:20", "--out", "{NEW}"], "object"),
    # corrupt policy files: refused before the journal header is written
    *[
        (f"policy-{n}", ["eval", *EV, "--policy", f"{{IN}}/{n}", "--out", "{NEW}"], "polic")
        for n in (
            "spec_not_json.npz",
            "spec_list.npz",
            "spec_history.npz",
            "object_array.npz",
            "missing_bias.npz",
            "gap.npz",
            "one_d.npz",
            "nan.npz",
            "broken_member.npz",
            "truncated.npz",
            "side_truncated.onnx",
            "side_empty.onnx",
            "side_list.onnx",
            "side_history.onnx",
            "side_latin1.onnx",
            "nan.onnx",
            "missing.npz",
        )
    ],
    ("policy-long", ["eval", *EV, "--policy", "{NEW}/" + LONG_NAME + ".npz", "--out", "{NEW}"], "policy"),
]


# every option of every command is checked before any work, whatever later steps the run skips (#26 item 2): a
# missing policy file when no sweep point is feasible, --tilts of a study that skips its evaluation, video settings
# without --video, search settings without --search; each names the flag the user typed (eval.commands)
SW = ["sweep", "--kx", "0", "--ky", "0", "--tilts", "0", "--episodes", "1", "--out", "{NEW}"]
ST = ["policy", "study", "--skip-eval", "--out", "{NEW}"]
TR = ["policy", "train", "--out", "{NEW}"]
PT = ["perturb", "--fingertips", "stock", "--tilts", "0", "--out", "{NEW}"]
OPTION_CASES = [
    ("sweep-policy-missing", [*SW, "--policy", "{IN}/missing.npz"], "polic"),
    ("sweep-policy-garbage", [*SW, "--policy", "{IN}/truncated.npz"], "polic"),
    ("sweep-policy-nan", [*SW, "--policy", "{IN}/nan.npz"], "NaN"),
    ("sweep-bed-impossible", [*SW, "--bed-mm", "30"], "--bed-mm"),
    ("sweep-bed-flat", [*SW, "--bed-mm", "300,300,1"], "--bed-mm"),
    ("sweep-trials-without-search", [*SW, "--trials", "0"], "--trials = 0"),
    ("sweep-sampler-without-search", [*SW, "--sampler", "grid"], "--sampler = 'grid'"),
    ("sweep-eta-without-search", [*SW, "--eta", "1"], "--eta = 1"),
    ("sweep-seed-negative", [*SW, "--seed", "-1"], "--seed = -1"),
    ("sweep-kx-nan", ["sweep", "--kx", "nan", "--ky", "0", "--out", "{NEW}"], "--kx = 'nan'"),
    ("sweep-address-without-ray", [*SW, "--address", "127.0.0.1:1"], "--address"),
    ("study-skip-eval-tilt-nan", [*ST, "--tilts", "nan"], "tilt = nan"),
    ("study-skip-eval-duplicate-tips", [*ST, "--fingertips", "stock,stock"], "appears twice"),
    ("study-skip-eval-unknown-tip", [*ST, "--fingertips", "stock,nosuch"], "--fingertips"),
    ("study-skip-eval-episodes-0", [*ST, "--episodes", "0"], "--episodes = 0"),
    ("study-residual-missing", [*ST, "--residual", "{IN}/missing.json"], "--residual"),
    ("study-residual-garbage", [*ST, "--residual", "{IN}/side_truncated.json"], "--residual"),
    ("study-seeds-negative", [*ST, "--seeds", "-1"], "--seeds = -1"),
    ("study-seeds-2-32", [*ST, "--seeds", "0,4294967296"], "--seeds = 4294967296"),
    ("study-seeds-twice", [*ST, "--seeds", "1,1"], "--seeds"),
    ("study-seeds-not-numbers", [*ST, "--seeds", "a"], "--seeds"),
    ("study-steps-0", [*ST, "--steps", "0"], "--steps = 0"),
    ("train-residual-missing", [*TR, "--residual", "{IN}/missing.json"], "--residual"),
    ("train-seed-negative", [*TR, "--seed", "-1"], "--seed = -1"),
    ("train-weight-nan", [*TR, "--beta-gq", "nan"], "--beta-gq = nan"),
    ("train-cap-negative", [*TR, "--cap-s", "-1"], "--cap-s = -1"),
    ("train-fingertip-unknown", [*TR, "--fingertip", "nosuch"], "--fingertip"),
    ("train-object-bad", [*TR, "--object", "cylinder:-5x130:17"], "size = -5x130 mm"),
    ("tune-seed-negative", ["policy", "tune", "--seed", "-1", "--out", "{NEW}/p.json"], "--seed = -1"),
    ("tune-workers-0", ["policy", "tune", "--workers", "0", "--out", "{NEW}/p.json"], "--workers = 0"),
    ("eval-width-without-video", ["eval", *EV, "--width-px", "5", "--out", "{NEW}"], "--width-px = 5"),
    ("eval-views-without-video", ["eval", *EV, "--views", "top", "--out", "{NEW}"], "--views"),
    ("eval-strip-without-video", ["eval", *EV, "--strip-frames", "0", "--out", "{NEW}"], "--strip-frames = 0"),
    ("eval-video-grasp-without-video", ["eval", *EV, "--video-grasp", "-1", "--out", "{NEW}"], "--video-grasp = -1"),
    ("eval-cache-seed-negative", ["eval", *EV, "--cache-seed", "-1", "--out", "{NEW}"], "--cache-seed = -1"),
    ("eval-replicates-0", ["eval", *EV, "--replicates", "0", "--out", "{NEW}"], "--replicates = 0"),
    ("eval-hand-not-a-variant", ["eval", *EV, "--hand", "{BOX}", "--out", "{NEW}"], "--hand"),
    ("perturb-push-policy-missing", [*PT, "--push-policy", "{IN}/missing.npz"], "polic"),
    ("perturb-seed-negative", [*PT, "--seed", "-1"], "--seed = -1"),
    ("perturb-ramp-rate-without-ramps", [*PT, "--tests", "push", "--rate-n-per-s", "nan"], "--rate-n-per-s"),
    ("perturb-push-n-without-pushes", [*PT, "--tests", "ramp", "--push-n", "-1"], "--push-n"),
]
CASES += OPTION_CASES


@pytest.mark.parametrize("args,needle", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_changes_nothing(box, inputs, capsys, args, needle):
    before = snapshot(box)
    code, _, err = run_cli(_fill(args, box, inputs), capsys)
    _check_refused(code, err, needle, before, snapshot(box))
    assert not (box / "new").exists()


@pytest.mark.parametrize("args", [c[1] for c in OPTION_CASES], ids=[c[0] for c in OPTION_CASES])
def test_options_are_refused_before_any_work_is_reported(box, inputs, capsys, args):
    """A refused option prints nothing but its error: no training or evaluation line comes first."""
    code, out, _err = run_cli(_fill(args, box, inputs), capsys)
    assert code == 2 and out.strip() == "", out


def test_named_files_in_errors(box, inputs, capsys):
    """Errors about a file name that file (1-D weight, NaN weights, the sidecar)."""
    for name, words in (
        ("one_d.npz", ["one_d.npz", "W0"]),
        ("nan.npz", ["nan.npz", "NaN"]),
        ("side_history.onnx", ["side_history.json", "history"]),
        ("nan.onnx", ["nan.onnx", "NaN"]),
    ):
        code, _, err = run_cli(["eval", *EV, "--policy", inputs / name, "--out", box / "new"], capsys)
        assert code == 2 and all(w in err for w in words), err


def test_executor_ray_without_ray_writes_nothing(box, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as on a machine without Ray: import ray raises ImportError
    before = snapshot(box)
    code, _, err = run_cli(["eval", *EV, "--executor", "ray", "--out", box / "OUT" / "run"], capsys)
    _check_refused(code, err, "--executor", before, snapshot(box))


# ---------------------------------------------------------------- data loss: tipcast replaces only its own folders
@pytest.mark.parametrize("cmd", ["fingertip", "mold", "hand"])
def test_existing_user_folder_is_never_replaced(box, capsys, cmd):
    before = snapshot(box)
    code, _, err = run_cli([cmd, "--preset", "aligned", "--out", box / "OUT"], capsys)
    _check_refused(code, err, "tipcast did not write", before, snapshot(box))
    code, _, err = run_cli([cmd, "--kx", "10", "--ky", "0", "--name", ".", "--out", box / "OUT"], capsys)
    _check_refused(code, err, "--name", before, snapshot(box))


def test_own_folder_is_replaced_but_not_with_user_files_or_by_another_kind(tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(["fingertip", "--preset", "flat", "--out", out], capsys)[0] == 0
    first = snapshot(out)
    assert (out / "flat" / ".tipcast").is_file()
    assert run_cli(["fingertip", "--preset", "flat", "--out", out], capsys)[0] == 0  # its own output: replaced
    assert snapshot(out) == first  # byte-identical, no leftovers
    (out / "flat" / "notes.txt").write_text("mine")
    before = snapshot(out)
    code, _, err = run_cli(["fingertip", "--preset", "flat", "--out", out], capsys)
    _check_refused(code, err, "notes.txt", before, snapshot(out))
    (out / "flat" / "notes.txt").unlink()
    (out / "flat" / "design.json").write_text("{}\n")  # the user edited a file tipcast wrote
    before = snapshot(out)
    code, _, err = run_cli(["fingertip", "--preset", "flat", "--out", out], capsys)
    _check_refused(code, err, "design.json", before, snapshot(out))
    code, _, err = run_cli(["mold", "--preset", "flat", "--out", out], capsys)  # a mold set over a design
    _check_refused(code, err, "not a mold set", before, snapshot(out))
    (out / "link").symlink_to(out / "flat")
    code, _, err = run_cli(["fingertip", "--kx", "0", "--ky", "0", "--name", "link", "--out", out], capsys)
    _check_refused(code, err, "symbolic link", before | {"link": ("link", str(out / "flat"))}, snapshot(out))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    """A finished tiny eval run (journal + report), built once in this process."""
    out = tmp_path_factory.mktemp("run") / "run"
    code, _, _ = run_cli(["eval", *EV, "--out", out])
    assert code == 0 and (out / "report" / ".tipcast").is_file()
    return out


def test_report_replaces_only_its_own_report(small_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(small_run, run, symlinks=True)
    assert run_cli(["report", run], capsys)[0] == 0  # its own report: replaced
    (run / "report" / "my_plot.png").write_bytes(b"mine")
    before = snapshot(run)
    code, _, err = run_cli(["report", run], capsys)
    _check_refused(code, err, "my_plot.png", before, snapshot(run))
    shutil.rmtree(run / "report")
    (run / "report").write_text("my report, a file\n")  # used to be renamed to .report.old, exit 1
    before = snapshot(run)
    for argv in (["report", run], ["eval", *EV, "--out", run, "--resume"]):
        code, _, err = run_cli(argv, capsys)
        _check_refused(code, err, "is a file", before, snapshot(run))


def test_eval_into_a_folder_with_a_user_report_is_refused_before_any_episode(box, capsys):
    before = snapshot(box)
    code, _, err = run_cli(["eval", *EV, "--out", box / "OUT"], capsys)
    _check_refused(code, err, "report", before, snapshot(box))
    assert not (box / "OUT" / "journal.jsonl").exists()


def _corrupt(lines: list[bytes]) -> dict[str, tuple[list[bytes], str]]:
    """Damaged journals (name -> (lines, words in the error)) from a good one (header, 2 episodes)."""
    head, ep = lines[0], json.loads(lines[1])

    def with_(**kw):
        e = json.loads(lines[1])
        for k, v in kw.items():
            if v is KeyError:
                e.pop(k)
            else:
                e[k] = v
        return json.dumps(e).encode() + b"\n"

    def summary(**kw):
        s = dict(ep["summary"])
        for k, v in kw.items():
            if v is KeyError:
                s.pop(k)
            else:
                s[k] = v
        return with_(summary=s)

    return {
        "not-utf8": ([head, b'{"type": "episode", "key": "\xff\xfe"}\n'], "UTF-8"),
        "nul-bytes": ([head, lines[1][:20] + b"\0\0" + lines[1][20:]], "NUL"),
        "list-line": ([head, b"[1, 2, 3]\n"], "list"),
        "scalar-line": ([head, b"42\n"], "int"),
        "not-json": ([head, b"{broken\n"], "not JSON"),
        "no-key": ([head, with_(key=KeyError)], "key"),
        "no-duration": ([head, summary(duration=KeyError)], "duration"),
        "summary-null": ([head, with_(summary=None)], "summary"),
        "string-metric": ([head, summary(rot_turns="1.5")], "rot_turns"),
        "string-tilt": ([head, with_(tilt="0")], "tilt"),
        "no-header": ([lines[1]], "before the header"),
        "header-not-object": ([b'{"type": "header", "config": [], "config_hash": "x"}\n'], "config"),
        "unknown-type": ([head, b'{"type": "note"}\n'], "type"),
    }


def test_corrupt_journal_under_resume_and_report(small_run, tmp_path, capsys):
    lines = (small_run / "journal.jsonl").read_bytes().splitlines(keepends=True)
    assert len(lines) == 3
    for name, (body, words) in _corrupt(lines).items():
        run = tmp_path / name
        shutil.copytree(small_run, run, symlinks=True)
        (run / "journal.jsonl").write_bytes(b"".join(body))
        before = snapshot(run)
        for argv in (["report", run], ["eval", *EV, "--out", run, "--resume"]):
            code, _, err = run_cli(argv, capsys)
            _check_refused(code, err, "journal", before, snapshot(run))
            assert words in err and "line " in err, (name, err)


# ---------------------------------------------------------------- as a user would: subprocesses
def _cli(*args, **kw):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "cli", *map(str, args)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        **kw,
    )


@pytest.mark.slow
def test_as_a_user_would_in_subprocesses(box, inputs, small_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(small_run, run, symlinks=True)
    with open(run / "journal.jsonl", "ab") as fh:
        fh.write(b'{"type": "episode", "key": "stock|cylinder|0|9", "summary": null}\n')
    cases = [
        (box, ["fingertip", "--kx", "10", "--ky", "0", "--name", ".", "--out", box / "OUT"], "--name"),
        (box, ["mold", "--preset", "aligned", "--out", box / "OUT"], "tipcast did not write"),
        (box, ["hand", "--preset", "aligned", "--out", "/dev/full"], "--out"),
        (box, ["eval", *EV, "--out", box / "OUT"], "report"),
        (box, ["eval", *EV, "--objects", f"mesh:{inputs / 'garbage.stl'}:20", "--out", box / "new"], "mesh file"),
        (box, ["demo", box / "afile"], "OUT"),
        (run, ["report", run], "line 4"),
    ]
    for root, argv, needle in cases:
        before = snapshot(root)
        p = _cli(*argv)
        _check_refused(p.returncode, p.stderr, needle, before, snapshot(root))


@pytest.mark.slow
def test_ctrl_c_prints_aborted_and_resume_loses_nothing(tmp_path):
    """SIGINT to the whole process group (as Ctrl-C does) mid-grid: one line, exit 130, no worker tracebacks;
    --resume then finishes the grid with every episode exactly once."""
    out = tmp_path / "run"
    n = 16
    args = [
        "eval",
        "--fingertips",
        "stock",
        "--objects",
        "cylinder",
        "--tilts",
        "0",
        "--episodes",
        str(n),
        "--cap-s",
        "3",
        "--workers",
        "2",
        "--no-grasp-cache",
        "--out",
        out,
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    # a terminal's child gets Python's default SIGINT handler; a test run started in the background (`cmd &`)
    # has SIGINT ignored, and the CLI rightly keeps an ignored SIGINT ignored, so the child installs the default
    # itself before running the CLI as `python -m cli` would (no preexec_fn: unsafe next to JAX's threads)
    boot = (
        "import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "runpy.run_module('cli', run_name='__main__', alter_sys=True)"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", boot, *map(str, args)],
        cwd=REPO,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    journal = out / "journal.jsonl"
    deadline = time.time() + 90
    while time.time() < deadline and not (journal.exists() and journal.read_bytes().count(b'"type":"episode"') >= 2):
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip() == "tipcast: aborted", err
    keys = [json.loads(line)["key"] for line in journal.read_bytes().splitlines()[1:] if line.endswith(b"}")]
    assert 2 <= len(keys) < n and len(keys) == len(set(keys)), "the run must have been interrupted mid-grid"
    assert not (out / "report").exists()
    res = _cli(*args, "--resume")
    assert res.returncode == 0, res.stderr
    assert f"{n - len(keys)} episodes run, {len(keys)} already in the journal" in res.stdout
    from eval.experiment.journal import read_journal

    lines = journal.read_bytes().splitlines()
    assert len(lines) == n + 1 and len(read_journal(out)[1]) == n


def test_failed_write_leaves_nothing_behind(tmp_path):
    """A write that fails half-way leaves neither its temporary folder nor the folders made for it, and
    an existing output it was replacing stays as it was."""
    from fingertips.common import atomic_dir

    with pytest.raises(RuntimeError):
        with atomic_dir(tmp_path / "new" / "deeper" / "design", kind="test") as tmp:
            (tmp / "half.stl").write_bytes(b"half")
            raise RuntimeError("disk full")
    assert list(tmp_path.iterdir()) == []
    with atomic_dir(tmp_path / "design", kind="test") as tmp:
        (tmp / "a.stl").write_bytes(b"first")
    first = snapshot(tmp_path)
    with pytest.raises(RuntimeError):
        with atomic_dir(tmp_path / "design", kind="test") as tmp:
            (tmp / "a.stl").write_bytes(b"second")
            raise RuntimeError("interrupted")
    assert snapshot(tmp_path) == first


# ---------------------------------------------------------------- files read back (issue #26)
def _refused_everywhere(argvs, root: Path, needle: str, capsys) -> None:
    before = snapshot(root)
    for argv in argvs:
        code, _, err = run_cli(argv, capsys)
        _check_refused(code, err, needle, before, snapshot(root))


def _landing(**change):
    land = {
        "regions": ["patch", "rim", "outside"],
        "fractions": [[1.0, 0.0, 0.0]] * 4,
        "contact_time": [1.0, 1.0, 1.0, 1.0],
        "normal": [[0.0, 0.0, 1.0]] * 4,
        "patch_fraction": 1.0,
        "samples": [[0, 1.0, 2.0, 3.0]],
    }
    land.update(change)
    return land


def _records(lines: list[bytes]) -> dict[str, tuple[list[bytes], str]]:
    """Journals whose lines parse but do not fit the run or the runner's landing record."""
    head, ep = lines[0], json.loads(lines[1])

    def ep_with(summary=None, **kw):
        e = {**ep, **kw}
        if summary is not None:
            e["summary"] = {**ep["summary"], **summary}
        e["key"] = f"{e['tip']}|{e['object']}|{float(e['tilt']):g}|{e['index']}"
        return json.dumps(e).encode() + b"\n"

    return {
        "foreign-tip": ([head, ep_with(tip="orth")], "not a fingertip of the run"),
        "foreign-object": ([head, ep_with(object="ball")], "not an object of the run"),
        "foreign-tilt": ([head, ep_with(tilt=45.0)], "not a tilt of the run"),
        "index-outside": ([head, ep_with(index=99)], "outside the run's 0..1"),
        "landing-string": ([head, ep_with(summary={"landing": "x"})], "summary.landing"),
        "landing-rows": ([head, ep_with(summary={"landing": _landing(fractions=[[1.0]])})], "landing.fractions"),
        "landing-time": ([head, ep_with(summary={"landing": _landing(contact_time="1")})], "landing.contact_time"),
        "landing-patch": ([head, ep_with(summary={"landing": _landing(patch_fraction=7)})], "patch_fraction"),
        "landing-samples": ([head, ep_with(summary={"landing": _landing(samples=[[9, 0, 0, 0]])})], "samples"),
    }


def test_journal_records_the_run_does_not_have_are_refused_by_report_resume_and_video(small_run, tmp_path, capsys):
    lines = (small_run / "journal.jsonl").read_bytes().splitlines(keepends=True)
    table = {**_records(lines), **{k: v for k, v in _corrupt(lines).items() if k in ("nul-bytes", "list-line")}}
    for name, (body, words) in table.items():
        run = tmp_path / name
        shutil.copytree(small_run, run, symlinks=True)
        (run / "journal.jsonl").write_bytes(b"".join(body))
        argvs = (["report", run], ["eval", *EV, "--out", run, "--resume"], ["video", run])
        before = snapshot(run)
        for argv in argvs:
            code, _, err = run_cli(argv, capsys)
            _check_refused(code, err, words, before, snapshot(run))
            assert "line 2" in err, (name, err)


def test_video_refuses_what_the_journal_cannot_render_before_rendering(small_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(small_run, run, symlinks=True)
    for argv, needle in (
        (["video", run, "--grasp", "99999"], "--grasp = 99999"),
        (["video", run, "--episode", "5"], "--episode = 5"),
        (["video", run, "--fingertips", "orth"], "--fingertips"),
    ):
        _refused_everywhere([argv], run, needle, capsys)
    (run / "journal.jsonl").write_bytes((small_run / "journal.jsonl").read_bytes().splitlines(keepends=True)[0])
    _refused_everywhere([["video", run]], run, "no finished episode", capsys)
    shutil.copytree(small_run, tmp_path / "mine", symlinks=True)
    (tmp_path / "mine" / "videos").mkdir()
    (tmp_path / "mine" / "videos" / "stock__cylinder__0__0.mp4").write_bytes(b"my own video")
    _refused_everywhere([["video", tmp_path / "mine"]], tmp_path / "mine", "videos", capsys)


def test_typed_fields_of_design_files(tmp_path, capsys):
    code, _, err = run_cli(["fingertip", "--preset", "aligned", "--out", tmp_path / "tips"], capsys)
    assert code == 0, err
    design = tmp_path / "tips" / "aligned" / "design.json"
    good = json.loads(design.read_text())
    for field_, value, needle in (
        ("kx", "30", "spec.kx"),
        ("width", True, "spec.width"),
        ("name", 5, "spec.name"),
        ("bogus", 1.0, "spec.bogus"),
        ("core", [], "spec.core"),
    ):
        doc = json.loads(json.dumps(good))
        doc["spec"][field_] = value
        design.write_text(json.dumps(doc))
        _refused_everywhere(
            [["eval", *EV[2:], "--fingertips", design.parent, "--out", tmp_path / "new"]], tmp_path, needle, capsys
        )
        assert not (tmp_path / "new").exists()


def test_typed_fields_of_hand_manifests_and_gait_files(tmp_path, capsys):
    from fingertips.common import read_marker, write_marker

    code, _, err = run_cli(["hand", "--preset", "aligned", "--out", tmp_path / "hands"], capsys)
    assert code == 0, err
    hand = tmp_path / "hands" / "aligned"
    man = json.loads((hand / "manifest.json").read_text())
    man["fingertip"]["kx"] = "30"
    (hand / "manifest.json").write_text(json.dumps(man))
    write_marker(hand, read_marker(hand)["tipcast"])  # as if tipcast had written it: only the types are wrong
    _refused_everywhere(
        [["eval", *EV[2:], "--hand", hand, "--out", tmp_path / "new"]], tmp_path, 'spec.kx = "30"', capsys
    )
    gait = json.loads((REPO / "eval" / "policies" / "builtin_gait.json").read_text())
    for change, needle in (
        (lambda g: g.update(control_hz="20"), "control_hz"),
        (lambda g: g.update(ramp_s=-1), "ramp_s"),
        (lambda g: g["gaits"]["+1"].update(frequency_hz="1.6"), "frequency_hz"),
        (lambda g: g.update(task_axis_h=[0, True, 0]), "task_axis_h"),
    ):
        g = json.loads(json.dumps(gait))
        change(g)
        (tmp_path / "gait.json").write_text(json.dumps(g))
        argv = ["policy", "train", "--workers", "0", "--residual", tmp_path / "gait.json", "--out", tmp_path / "new"]
        _refused_everywhere([argv], tmp_path, needle, capsys)


# the tiny training run of these tests: one update of 64 env steps, 1 s episodes, in this process
TRAIN = ["policy", "train", "--workers", "0", "--envs-per-worker", "1", "--cap-s", "1"]


@pytest.fixture(scope="module")
def train_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("train") / "run"
    code, _, _ = run_cli([*TRAIN, "--steps", "64", "--out", out])
    assert code == 0 and (out / "policy.npz").is_file() and (out / "checkpoint.msgpack").is_file()
    return out


def _edit_json(path: Path, **change) -> None:
    doc = json.loads(path.read_text())
    for k, v in change.items():
        if v is KeyError:
            doc.pop(k)
        else:
            doc[k] = v
    path.write_text(json.dumps(doc))


def _as_folder(path: Path) -> None:
    path.unlink()
    path.mkdir()
    (path / "x").write_text("a folder where a file should be\n")


TRAIN_DAMAGE = {
    "steps-1e99": (lambda r: _edit_json(r / "checkpoint.json", steps=1e99), "steps = 1e+99"),
    "steps-string": (lambda r: _edit_json(r / "checkpoint.json", steps="64"), "steps"),
    "steps-more-than-run": (lambda r: _edit_json(r / "checkpoint.json", steps=128, iteration=2), "records 64"),
    "steps-not-updates": (lambda r: _edit_json(r / "checkpoint.json", steps=65), "steps = 65"),
    "no-curriculum": (lambda r: _edit_json(r / "checkpoint.json", curriculum=KeyError), "curriculum"),
    "curriculum-stage": (
        lambda r: _edit_json(r / "checkpoint.json", curriculum={"stage": 9, "ema": None, "stage_steps": 0}),
        "curriculum.stage",
    ),
    "meta-list": (lambda r: (r / "checkpoint.json").write_text("[1]"), "checkpoint.json"),
    "meta-folder": (lambda r: _as_folder(r / "checkpoint.json"), "not a regular file"),
    "state-folder": (lambda r: _as_folder(r / "checkpoint.msgpack"), "not a regular file"),
    "state-damaged": (lambda r: (r / "checkpoint.msgpack").write_bytes(b"\x93garbage"), "checkpoint.msgpack"),
    "curves-garbage": (lambda r: (r / "curves.csv").write_bytes(bytes(range(256))), "curves.csv"),
    "curves-text": (lambda r: (r / "curves.csv").write_text("iteration,env_steps\n1,x\n"), "curves.csv line 1"),
    "curves-number": (
        lambda r: (r / "curves.csv").write_text(
            (r / "curves.csv").read_text().replace("\n1,64,", "\n1,sixty-four,", 1)
        ),
        "env_steps = 'sixty-four'",
    ),
    "run-list": (lambda r: (r / "run.json").write_text("[]"), "run.json"),
    "user-policy": (lambda r: (r / "policy.npz").write_bytes(b"my own policy"), "policy.npz"),
    "no-checkpoint": (lambda r: [(r / n).unlink() for n in ("checkpoint.json", "checkpoint.msgpack")], "never lowers"),
}


@pytest.mark.slow  # the module's tiny training run (a grasp cache and JAX's start) comes first
@pytest.mark.parametrize("name", sorted(TRAIN_DAMAGE))
def test_training_run_files_are_checked_before_any_work(train_run, tmp_path, capsys, name):
    run = tmp_path / "run"
    shutil.copytree(train_run, run, symlinks=True)
    damage, needle = TRAIN_DAMAGE[name]
    damage(run)
    t0 = time.perf_counter()
    _refused_everywhere([[*TRAIN, "--steps", "128", "--resume", "--out", run]], tmp_path, needle, capsys)
    assert time.perf_counter() - t0 < 5.0, "refused only after work"


def test_policy_study_never_replaces_a_users_summary(tmp_path, capsys):
    out = tmp_path / "study"
    (out / "summary").mkdir(parents=True)
    (out / "summary" / "summary.md").write_text("my own summary\n")
    argv = ["policy", "study", "--out", out, "--steps", "64", "--seeds", "0", "--workers", "0", "--skip-eval"]
    _refused_everywhere([argv], tmp_path, "summary", capsys)


def _search_args(out: Path, trials: int = 2) -> list:
    return [
        "sweep",
        "--search",
        "--kx",
        "0:30",
        "--ky",
        "0:30",
        "--objects",
        "cylinder",
        "--tilts",
        "0",
        "--episodes",
        "2",
        "--cap-s",
        "1",
        "--cache-candidates",
        "3",
        "--trials",
        str(trials),
        "--workers",
        "1",
        "--objective",
        "rot",
        "--no-plots",
        "--out",
        out,
    ]


@pytest.fixture(scope="module")
def study_folder(tmp_path_factory) -> Path:
    """A search's folder as a killed search leaves it: sweep.json and a study with one running trial (made
    through Optuna itself, no simulation)."""
    from eval.sweep import make_sweep, search
    from eval.sweep.store import write_header

    out = tmp_path_factory.mktemp("search") / "s"
    spec = make_sweep(
        kx="0:30",
        ky="0:30",
        objects="cylinder",
        tilts="0",
        episodes=2,
        cap_s=1.0,
        cache_candidates=3,
        objective="rot",
        search=True,
        trials=2,
    )
    write_header(spec, out)
    t = search.open_study(spec, out).ask(search.distributions(spec))
    t.set_user_attr("owner", search.owner())
    return out


STUDY_DAMAGE = {
    "garbage": (b"garbage\n", "not JSON"),
    "nul": (b'{"op_code": 4,\0 "worker_id": "w"}\n', "NUL"),
    "list": (b"[1, 2]\n", "list"),
    "not-utf8": (b'{"op_code": "\xff"}\n', "UTF-8"),
    "unknown-op": (b'{"op_code": 99, "worker_id": "w"}\n', "op_code = 99"),
    "op-string": (b'{"op_code": "4", "worker_id": "w"}\n', "op_code"),
    "no-worker": (b'{"op_code": 4, "study_id": 0}\n', "worker_id"),
    "no-field": (b'{"op_code": 5, "worker_id": "w", "trial_id": 0}\n', "param_name"),
    "replay": (b'{"op_code": 0, "worker_id": "w", "study_name": "x", "directions": [7]}\n', "cannot replay"),
}


@pytest.mark.parametrize("name", sorted(STUDY_DAMAGE))
def test_damaged_study_journal_is_refused_in_one_line(study_folder, tmp_path, capsys, name):
    out = tmp_path / "s"
    shutil.copytree(study_folder, out, symlinks=True)
    line, needle = STUDY_DAMAGE[name]
    good = (out / "study.journal").read_bytes()
    n = good.count(b"\n") + 1
    (out / "study.journal").write_bytes(good + line + b'{"op_code": 4, "worker_id": "w", "study_id": 0}\n')
    _refused_everywhere([[*_search_args(out), "--resume"]], tmp_path, f"line {n} is damaged", capsys)
    _refused_everywhere([[*_search_args(out), "--resume"]], tmp_path, needle, capsys)


def test_study_journal_folder_is_refused(study_folder, tmp_path, capsys):
    out = tmp_path / "s"
    shutil.copytree(study_folder, out, symlinks=True)
    _as_folder(out / "study.journal")
    _refused_everywhere([[*_search_args(out), "--resume"]], tmp_path, "not a regular file", capsys)


# ---------------------------------------------------------------- Ray addresses
ADDRESS_CMDS = {
    "eval": ["eval", *EV, "--out", "{NEW}"],
    "perturb": ["perturb", *EV[:6], "--grasps", "1", "--out", "{NEW}"],
    "sweep": ["sweep", "--kx", "0", "--ky", "0", "--tilts", "0", "--episodes", "1", "--out", "{NEW}"],
    "policy-study": ["policy", "study", "--steps", "64", "--seeds", "0", "--out", "{NEW}"],
}


@pytest.mark.parametrize("cmd", sorted(ADDRESS_CMDS))
def test_dead_ray_address_is_refused_within_seconds_before_anything_is_written(box, inputs, capsys, cmd):
    import socket

    with socket.socket() as s:  # a port where nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    argv = _fill(ADDRESS_CMDS[cmd], box, inputs)
    t0 = time.perf_counter()
    _refused_everywhere([[*argv, "--executor", "ray", "--address", f"127.0.0.1:{port}"]], box, "--address", capsys)
    assert time.perf_counter() - t0 < 10.0
    for bad in ("", "nohost", "127.0.0.1:99999"):
        _refused_everywhere([[*argv, "--executor", "ray", "--address", bad]], box, "--address", capsys)
    _refused_everywhere([[*argv, "--address", f"127.0.0.1:{port}"]], box, "--executor ray", capsys)
    assert not (box / "new").exists()


# ---------------------------------------------------------------- SIGKILL + resume (issue #26)
def _popen(args) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [sys.executable, "-m", "cli", *map(str, args)],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the kill reaches its pool workers too
    )


def _kill_when(proc: subprocess.Popen, ready, timeout_s: float = 240.0) -> None:
    deadline = time.time() + timeout_s
    while not ready():
        assert proc.poll() is None, "the run ended before it could be killed"
        assert time.time() < deadline, "the run never got far enough to be killed"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)  # reaped: its pid is gone, so the search sees its running trial as interrupted


@pytest.mark.slow
def test_sigkill_of_a_search_then_resume_finishes_the_study(tmp_path):
    """SIGKILL mid-search (episodes journaled, a trial running), plus a partial last line in study.journal as a
    kill during an append leaves it: --resume cuts the line, closes the interrupted trial, asks its point again
    and finishes the study without repeating a journaled episode."""
    from optuna.trial import TrialState

    from eval.experiment.journal import read_journal
    from eval.sweep import make_sweep, search
    from eval.sweep.study_file import read_logs

    out = tmp_path / "s"
    args = [*_search_args(out, trials=2), "--cache-dir", tmp_path / "grasps"]
    proc = _popen(args)
    _kill_when(proc, lambda: any(p.stat().st_size > 2000 for p in out.glob("points/*/journal.jsonl")))
    with open(out / "study.journal", "ab") as fh:
        fh.write(b'{"op_code": 8, "worker_id": "killed", "trial_id": 0, "user_at')
    res = _cli(*args, "--resume")
    assert res.returncode == 0, res.stderr
    assert (out / "study.journal").read_bytes().endswith(b"\n") and read_logs(out / "study.journal")
    spec = make_sweep(
        kx="0:30",
        ky="0:30",
        objects="cylinder",
        tilts="0",
        episodes=2,
        cap_s=1.0,
        cache_candidates=3,
        cache_dir=str(tmp_path / "grasps"),
        objective="rot",
        search=True,
        trials=2,
    )
    trials = search.open_study(spec, out).get_trials()
    assert search.counts(search.open_study(spec, out)) == (2, 0)
    assert any(t.state == TrialState.FAIL and not t.user_attrs.get("infeasible") for t in trials)  # interrupted
    for journal in out.glob("points/*/journal.jsonl"):
        keys = [json.loads(line)["key"] for line in journal.read_bytes().splitlines()[1:]]
        assert len(keys) == len(set(keys)) == len(read_journal(journal)[1])  # no episode run twice


@pytest.mark.slow
def test_sigkill_of_training_then_resume_continues_from_its_checkpoint(tmp_path):
    """A run checkpointed at 128 env steps, continued to 1280 and SIGKILLed mid-way, resumes from its checkpoint
    (never from less), drops the curve rows after it and ends with every update exactly once."""
    from eval.rl.train import read_curves

    out = tmp_path / "run"
    first = _cli(*TRAIN, "--steps", "128", "--out", out)
    assert first.returncode == 0, first.stderr
    ckpt = json.loads((out / "checkpoint.json").read_text())
    assert ckpt["steps"] == 128
    proc = _popen([*TRAIN, "--steps", "1280", "--resume", "--out", out])
    _kill_when(proc, lambda: (out / "curves.csv").read_bytes().count(b"\n") >= 5)  # header + 4 updates
    assert json.loads((out / "checkpoint.json").read_text())["steps"] >= 128
    res = _cli(*TRAIN, "--steps", "1280", "--resume", "--out", out)
    assert res.returncode == 0, res.stderr
    rows = read_curves(out / "curves.csv")
    assert [r["iteration"] for r in rows] == list(range(1, 21)) and [r["env_steps"] for r in rows] == [
        64.0 * i for i in range(1, 21)
    ]
    assert json.loads((out / "checkpoint.json").read_text())["steps"] == 1280
    assert json.loads((out / "provenance.json").read_text())["env_steps"] == 1280

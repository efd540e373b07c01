"""Videos, time-lapse strips and frames (issue #15): rendering never changes an episode, frames are
deterministic, they change when the object turns and stay still when it is held, and the report's strips need
no GL. Offscreen rendering runs in child processes with MUJOCO_GL=egl (the GL backend is fixed at import)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from eval import EvalError
from eval.api import evaluate, make_grid, report
from eval.render.overlay import Caption, FrameInfo, Overlay, evenly_spaced, split_views, strip
from eval.render.render_frames import FrameSettings
from eval.render.render_view import parse_views
from eval.render.video import VideoSettings

ROOT = Path(__file__).resolve().parents[3]


def _env(**kw):
    return {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl", **kw}


@pytest.fixture(scope="module")
def probe():
    """Measurements of tests/eval/render/video_probe.py: a 3 s episode of the built-in policy and of `hold` on the
    cylinder (stock tip, palm up, canonical grasp), 160 x 120 px frames."""
    res = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "eval" / "render" / "video_probe.py"), "3", "160", "120"],
        capture_output=True,
        text=True,
        env=_env(),
        cwd=str(ROOT),
    )
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_rendering_does_not_change_the_episode(probe):
    for name in ("builtin", "hold"):
        assert probe[name]["same_summary"], name  # run_episode with and without the renderer: equal summaries
        assert probe[name]["n_frames"] == probe[name]["n_steps"]  # one frame per recorded step


def test_frames_are_deterministic(probe):
    assert probe["builtin"]["deterministic"]


def test_frames_change_as_the_object_turns_and_not_when_held(probe):
    b, h = probe["builtin"], probe["hold"]
    assert b["turns"] > 0.2 and abs(h["turns"]) < 0.01
    assert b["diff_first_last"] > 5.0, b  # mean |difference| in grey levels, first vs last frame
    assert h["diff_first_last"] < 1.5, h
    # the markings carry the rotation: the object turned 30 deg about its own axis, the hand still
    assert probe["turned_marked"] > 2.0 and probe["turned_plain"] < 0.5
    assert probe["turned_marked"] > 5 * probe["turned_plain"]


def test_default_view_shows_the_patch_and_the_contacts(probe):
    """The default ``pads`` view (palm cut away, object see-through) shows the teal designed patch and the red
    contact discs in most frames while the can turns; the old ``palm`` view, whose can hides the pads, does
    not show the patch (the measure can fail)."""
    c = probe["contact_view"]
    assert c["turns"] > 0.1 and c["n_frames"] == 61
    pads, palm = c["pads"], c["palm"]
    assert np.mean(np.asarray(pads["teal"]) >= 20) >= 0.9, pads["teal"]
    assert np.mean(np.asarray(pads["contact"]) >= 3) >= 0.9, pads["contact"]
    assert np.mean(np.asarray(palm["teal"]) >= 20) < 0.5  # the palm view hides the patch behind the can
    assert np.median(pads["teal"]) > 10 * max(1.0, np.median(palm["teal"]))


def test_overlay_states_q_in_mm2_and_the_touching_tips():
    from eval.render.overlay import quality_text, touching_text

    assert quality_text(0.0) == "q  0 mm\u00b2" and quality_text(float("nan")) == "q  0 mm\u00b2"
    assert quality_text(8.3e-5) == "q  83 mm\u00b2" and quality_text(2.5e-6) == "q  2.5 mm\u00b2"
    assert touching_text(FrameInfo(0, 0, 0, touching=("ff", "th"))) == "touch  ff th"
    assert touching_text(FrameInfo(0, 0, 0, touching=())) == "touch  -" and touching_text(FrameInfo(0, 0, 0)) == ""


def test_replay_is_labelled_on_every_frame_and_the_header_quotes_the_journal():
    from eval.render.overlay import strip_title
    from eval.render.video import provenance

    img = np.full((120, 160, 3), 90, np.uint8)
    ov = Overlay(Caption("t", legend=False), 160, 120)
    plain, replay = ov(img, FrameInfo(1.0, 0.1, 0.0)), ov(img, FrameInfo(1.0, 0.1, 0.0, replay=True))
    red = lambda a: int(np.sum((a[..., 0] > 120) & (a[..., 1] < 40) & (a[..., 2] < 40)))  # noqa: E731
    assert red(replay) > 200 and red(plain) == 0  # the REPLAY banner
    summary = {"termination": "timeout", "rot_turns": 0.97, "duration": 35.0}
    record = {"seed": 5, "candidate": 2, "summary": summary}
    assert provenance(record, 5, 2, summary) == "journal"
    assert provenance(record, 6, 2, summary) == "differs" and provenance(record, 5, 3, summary) == "differs"
    assert provenance(record, 5, 2, {**summary, "rot_turns": 2.62}) == "differs"
    assert provenance(None, 5, 2, summary) == "replay"
    assert "journal: timeout, +0.97 turns in 35.0 s" in strip_title("aligned", "can", 0, 0, 2, summary, "journal")
    assert "REPLAY (not in the journal)" in strip_title("aligned", "can", 0, 9, 2, summary, "replay")
    assert "REPLAY (differs from the journal)" in strip_title("aligned", "can", 0, 0, 2, summary, "differs")


def test_overlay_and_strip_without_gl():
    img = np.full((120, 320, 3), 90, np.uint8)
    ov = Overlay(
        Caption("stock · cylinder", ((0.0, 1.0), (0.5, 0.5)), ("palm view", "end view"), True, "10 mm/N"), 320, 120, 160
    )
    a, b = ov(img, FrameInfo(0.0, 0.0, 1e-4)), ov(img, FrameInfo(12.5, 1.25, 2e-4, ended="fell"))
    assert a.shape == img.shape and a.dtype == np.uint8 and not np.array_equal(a, img)
    assert np.abs(a.astype(int) - b).mean() > 0.5  # the numbers and the banner differ
    assert np.array_equal(ov(img, FrameInfo(1.0, 0.1, 1e-4)), ov(img, FrameInfo(1.0, 0.1, 1e-4)))
    assert split_views(a, 2).shape == (240, 160, 3)
    s = strip([a, b], ["t 0 s", "t 12.5 s"], title="strip")
    assert s.shape[1] == 2 * 320 + 4 and s.shape[0] > 120
    assert evenly_spaced(701, 6) == [0, 140, 280, 420, 560, 700] and evenly_spaced(3, 6) == [0, 1, 2]


def test_settings_are_checked():
    assert VideoSettings(fps=10.0).stride(20.0) == 2
    with pytest.raises(EvalError, match="fps = 7"):
        VideoSettings(fps=7.0).stride(20.0)
    with pytest.raises(EvalError, match="views"):
        parse_views("palm,top")
    with pytest.raises(EvalError, match="frame size"):
        FrameSettings(width_px=8)
    with pytest.raises(EvalError, match="strip_frames"):
        VideoSettings(strip_frames=0)


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["--fps", "7"], "--fps = 7"),
        (["--views", "top"], "--views = 'top'"),
        (["--width-px", "8"], "--width-px = 8"),
        (["--strip-frames", "99"], "--strip-frames"),
    ],
)
def test_cli_video_flags_are_one_line_exit_2(tmp_path, capsys, argv, msg):
    from tests.conftest import run_cli

    out = tmp_path / "o"
    code, _out, err = run_cli(
        [
            "eval",
            "--out",
            out,
            "--fingertips",
            "stock",
            "--objects",
            "ball",
            "--tilts",
            "0",
            "--episodes",
            "1",
            "--video",
            *argv,
        ],
        capsys,
    )
    assert code == 2, err
    assert err.startswith("tipcast: error:") and msg in err and len(err.strip().splitlines()) == 1
    assert not (out / "journal.jsonl").exists()


@pytest.mark.slow
def test_eval_video_writes_mp4_strip_sidecar_and_report_strips(tmp_path):
    import imageio.v2 as imageio

    g = make_grid(
        fingertips="stock,aligned",
        objects="ball",
        tilts="90",
        episodes=1,
        seed=0,
        policy="hold",
        cap_s=0.5,
        cache_candidates=3,
        cache_dir=str(tmp_path / "cache"),
    )
    settings = VideoSettings(
        FrameSettings(width_px=128, height_px=96, views=("palm", "end")), strip_frames=3, hold_end_s=0.5
    )
    lines, files = evaluate(g, tmp_path / "run", workers=1, video=settings, plots=False)
    from eval.experiment.journal import read_journal

    journal = {e["key"]: e for e in read_journal(tmp_path / "run")[1]}
    vids = tmp_path / "run" / "videos"
    sides = sorted(vids.glob("*.json"))
    assert len(sides) == 2 and sum("video: " in line for line in lines) == 2
    starts = {json.loads(side.read_text())["candidate"] for side in sides}
    assert len(starts) == 1 and None not in starts  # both tips rendered from the same shared start grasp
    for side in sides:
        rec = json.loads(side.read_text())
        assert rec["metrics_unchanged"] and rec["render_s"] > 0
        assert rec["in_journal"] and journal[rec["key"]]["candidate"] == rec["candidate"]
        assert rec["provenance"] == "journal" and rec["seed"] == journal[rec["key"]]["seed"]
        if rec["in_journal"]:
            assert rec["summary"] == journal[rec["key"]]["summary"]  # the video is the journal's episode
            assert rec["matches_journal"] is True
        reader = imageio.get_reader(vids / f"{rec['stem']}.mp4")
        n = reader.count_frames()
        frame = reader.get_data(0)
        reader.close()
        assert n == rec["n_frames"] == 11 + 10  # 11 recorded steps at 20 fps, the last held 0.5 s
        assert frame.shape == (96, 256, 3) and frame.std() > 5
        png = imageio.imread(vids / f"{rec['stem']}.png")
        assert png.shape[1] == 3 * 128 + 2 * 4 and png.shape[0] > 2 * 96  # 3 frames, the two views stacked
    strips = tmp_path / "run" / "report" / "strips"
    (start,) = starts
    compare = f"compare_ball_90_candidate{start}.png"
    assert (strips / compare).is_file()  # both fingertips from the same candidate
    assert len(list(strips.glob("*.png"))) == 3
    assert f"strips/{compare}" in (tmp_path / "run" / "report" / "report.md").read_text()
    # the report again with GL disabled (MUJOCO_GL=disable): strips are decoded from the MP4 files
    res = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "report", str(tmp_path / "run"), "--no-plots", "--strip-frames", "2"],
        capture_output=True,
        text=True,
        env=_env(MUJOCO_GL="disable"),
    )
    assert res.returncode == 0, res.stderr
    assert imageio.imread(strips / compare).shape[1] == 2 * 128 + 4
    # tipcast video: a journal episode of the finished run again, exactly
    from eval.api import render_run

    lines = render_run(
        tmp_path / "run",
        VideoSettings(FrameSettings(width_px=96, height_px=72), strip_frames=2),
        fingertips="aligned",
        episode=0,
        cache_dir=str(tmp_path / "cache"),
    )
    rec = json.loads((vids / "aligned__ball__90__0.json").read_text())
    assert rec["in_journal"] and rec["matches_journal"] is True
    assert rec["summary"] == journal["aligned|ball|90|0"]["summary"]
    assert any("aligned__ball__90__0.mp4" in line for line in lines) and lines[-1].startswith("report: ")
    with pytest.raises(EvalError, match="object = 'cube' is not in the run"):
        render_run(tmp_path / "run", obj="cube")
    # a damaged sidecar: tipcast report refuses in one line naming the file and the field, before any strip
    side = vids / "aligned__ball__90__0.json"
    side.write_text(json.dumps({**json.loads(side.read_text()), "frame_times": "soon"}))
    before = sorted((strips).iterdir())
    res = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "report", str(tmp_path / "run"), "--no-plots"],
        capture_output=True,
        text=True,
        env=_env(MUJOCO_GL="disable"),
    )
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "aligned__ball__90__0.json" in res.stderr and "'frame_times'" in res.stderr
    assert sorted(strips.iterdir()) == before


def test_report_without_videos_writes_no_strips(tmp_path):
    g = make_grid(
        fingertips="stock",
        objects="ball",
        tilts="0",
        episodes=1,
        seed=0,
        policy="hold",
        cap_s=0.3,
        cache_candidates=3,
        cache_dir=str(tmp_path / "cache"),
    )
    evaluate(g, tmp_path / "run", workers=1, plots=False)
    _table, files = report(tmp_path / "run", plots=False)
    assert not (tmp_path / "run" / "report" / "strips").exists()
    assert all(f.name != "strips" for f in files)

"""Video sidecars read back by the report's strips: every field they read is checked (eval.report.strips)."""

import json

import pytest

from eval import EvalError
from eval.report.strips import check_sidecar, video_records

GOOD = {
    "version": 1,
    "stem": "aligned__cylinder__0__0",
    "tip": "aligned",
    "object": "cylinder",
    "tilt": 0.0,
    "index": 0,
    "candidate": 3,
    "frame_times": [0.0, 0.05, 0.1],
    "summary": {"termination": "timeout", "rot_turns": 0.5, "duration": 0.1},
    "settings": {"frames": {"views": ["pads"], "force_m_per_n": 0.01}},
}


def _with(path: str, value):
    rec = json.loads(json.dumps(GOOD))
    *head, last = path.split(".")
    d = rec
    for k in head:
        d = d[k]
    d[last] = value
    return rec


def test_a_good_sidecar_passes_and_a_missing_mp4_is_left_out(tmp_path):
    assert check_sidecar(GOOD) is None
    assert check_sidecar(_with("candidate", None)) is None
    vids = tmp_path / "videos"
    vids.mkdir()
    (vids / "a.json").write_text(json.dumps(GOOD))
    assert video_records(tmp_path) == []  # its MP4 is not there (a render that failed): no strip, no error
    (vids / f"{GOOD['stem']}.mp4").write_bytes(b"")
    assert video_records(tmp_path) == [GOOD]


@pytest.mark.parametrize(
    "path,value,needle",
    [
        ("version", 2, "version 2"),
        ("stem", "", "'stem'"),
        ("stem", "../x", "file name"),
        ("tip", 3, "'tip'"),
        ("tilt", "90", "'tilt'"),
        ("tilt", float("nan"), "'tilt'"),
        ("index", -1, "'index'"),
        ("index", True, "'index'"),
        ("candidate", 1.5, "'candidate'"),
        ("frame_times", [], "'frame_times'"),
        ("frame_times", [0.0, "x"], "'frame_times'"),
        ("frame_times", [0.2, 0.1], "time order"),
        ("summary", [], "'summary'"),
        ("summary.termination", None, "'summary.termination'"),
        ("summary.rot_turns", "1", "'summary.rot_turns'"),
        ("settings.frames", 1, "'settings.frames'"),
        ("settings.frames.views", [], "'settings.frames.views'"),
        ("settings.frames.force_m_per_n", 0.0, "force_m_per_n"),
    ],
)
def test_each_damaged_field_is_named(tmp_path, path, value, needle):
    rec = _with(path, value)
    assert needle in check_sidecar(rec)
    vids = tmp_path / "videos"
    vids.mkdir()
    (vids / "a.json").write_text(json.dumps(rec))
    with pytest.raises(EvalError, match="a.json") as err:
        video_records(tmp_path)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_not_json_and_not_an_object_are_refused(tmp_path):
    vids = tmp_path / "videos"
    vids.mkdir()
    (vids / "a.json").write_bytes(b"\x00{")
    with pytest.raises(EvalError, match="not readable JSON"):
        video_records(tmp_path)
    (vids / "a.json").write_text("[1, 2]")
    with pytest.raises(EvalError, match="JSON list, not an object"):
        video_records(tmp_path)

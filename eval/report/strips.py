"""Time-lapse strips of the rendered episodes of a run (``OUT/videos/``), for the report; no GL needed.

The videos (:mod:`eval.render.video`) already carry the overlay; their JSON sidecars give each video frame's
simulated time. From them the report draws, into ``report/strips/``:

- ``<stem>.png``: ``n`` frames evenly spaced over the episode, one per column (views stacked);
- ``compare_<object>_<tilt>_grasp<g>.png``: one row per fingertip for the episodes of the same cell that
  started from the same grasp index ``g`` (each fingertip's own grasp cache, same slot), at common times
  evenly spaced over the longest of them (an episode that ended earlier shows its last frame, which carries
  its termination banner).

Frames are decoded from the MP4 files with imageio-ffmpeg (lossy H.264, as watched).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..render.overlay import legend_note, split_views, stack, strip, strip_title, title_row

VIDEO_DIR = "videos"


def video_records(out_dir) -> list[dict]:
    """The sidecar records of ``out_dir/videos/*.json`` whose MP4 exists, in file-name order ([] if none).
    ``videos/`` is tipcast's own folder (marked), so a sidecar that is not JSON or lacks a field the strips read
    is damage: EvalError naming the file and the field, before any strip is drawn."""
    folder = Path(out_dir) / VIDEO_DIR
    if not folder.is_dir():
        return []
    out = []
    for p in sorted(folder.glob("*.json")):
        if p.name.startswith("."):  # tipcast's folder marker
            continue
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise _damaged(p, f"is not readable JSON ({type(exc).__name__})") from None
        problem = check_sidecar(rec)
        if problem:
            raise _damaged(p, problem)
        if (folder / f"{rec['stem']}.mp4").is_file():
            out.append(rec)
    return out


def _damaged(path: Path, problem: str):
    from .. import EvalError

    return EvalError(
        f"{path} {problem}; valid: a video sidecar tipcast wrote (remove the videos/ folder and render again)"
    )


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_sidecar(rec) -> str | None:
    """What is wrong with one video sidecar record (None: nothing): the fields the strips read, with their types
    (times in s, tilt in deg, the force arrows' scale in m/N)."""
    if not isinstance(rec, dict):
        return f"holds a JSON {type(rec).__name__}, not an object"
    if rec.get("version") != 1:
        return f"has version {rec.get('version')!r}; expected 1"
    for key in ("stem", "tip", "object"):
        if not isinstance(rec.get(key), str) or not rec[key]:
            return f"field {key!r} = {rec.get(key)!r}; expected a non-empty string"
    if "/" in rec["stem"] or rec["stem"].startswith("."):
        return f"field 'stem' = {rec['stem']!r}; expected a file name in videos/"
    if not _num(rec.get("tilt")):
        return f"field 'tilt' = {rec.get('tilt')!r}; expected a number (deg)"
    if not isinstance(rec.get("index"), int) or isinstance(rec.get("index"), bool) or rec["index"] < 0:
        return f"field 'index' = {rec.get('index')!r}; expected an episode index >= 0"
    cand = rec.get("candidate")
    if cand is not None and (not isinstance(cand, int) or isinstance(cand, bool) or cand < 0):
        return f"field 'candidate' = {cand!r}; expected a candidate index >= 0 or null"
    times = rec.get("frame_times")
    if not isinstance(times, list) or not times or not all(_num(t) for t in times):
        return "field 'frame_times' is not a non-empty list of numbers (s)"
    if any(b < a for a, b in zip(times, times[1:])):
        return "field 'frame_times' is not in time order"
    summary = rec.get("summary")
    if not isinstance(summary, dict):
        return "field 'summary' is not an object"
    if not isinstance(summary.get("termination"), str):
        return f"field 'summary.termination' = {summary.get('termination')!r}; expected a string"
    for key in ("rot_turns", "duration"):
        if not _num(summary.get(key)):
            return f"field 'summary.{key}' = {summary.get(key)!r}; expected a number"
    frames = (rec.get("settings") or {}).get("frames") if isinstance(rec.get("settings"), dict) else None
    if not isinstance(frames, dict):
        return "field 'settings.frames' is not an object"
    views = frames.get("views")
    if not isinstance(views, list) or not views or not all(isinstance(v, str) for v in views):
        return "field 'settings.frames.views' is not a non-empty list of view names"
    if not _num(frames.get("force_m_per_n")) or frames["force_m_per_n"] <= 0:
        return f"field 'settings.frames.force_m_per_n' = {frames.get('force_m_per_n')!r}; expected a number > 0 (m/N)"
    return None


def _frames(mp4: Path, indices: list[int]) -> dict[int, np.ndarray]:
    """Decode the frames ``indices`` of ``mp4`` in one pass."""
    import imageio.v2 as imageio

    want, got = set(indices), {}
    reader = imageio.get_reader(mp4, "ffmpeg")
    try:
        for i, fr in enumerate(reader):
            if i in want:
                got[i] = np.asarray(fr)
                if len(got) == len(want):
                    break
    finally:
        reader.close()
    return got


def _frame_at(rec: dict, t: float) -> int:
    """Index of the last video frame of ``rec`` at simulated time <= t (the first frame if none)."""
    times = np.asarray(rec["frame_times"], float)
    i = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
    return max(0, min(i, len(times) - 1))


def _nviews(rec: dict) -> int:
    return len(rec["settings"]["frames"]["views"])


def _note(rec: dict) -> str:
    fr = rec["settings"]["frames"]
    return legend_note(f"{fr['force_m_per_n'] * 1e3:g} mm/N")


def episode_strip(rec: dict, folder: Path, n: int) -> np.ndarray:
    """The time-lapse strip of one rendered episode (``n`` frames over its duration)."""
    times = rec["frame_times"]
    steps = [_frame_at(rec, t) for t in _times(times[-1], n)]
    frames = _frames(folder / f"{rec['stem']}.mp4", steps)
    title = strip_title(
        rec["tip"], rec["object"], rec["tilt"], rec["index"], rec["candidate"], rec["summary"], _origin(rec)
    )
    labels = [f"t {times[i]:.1f} s" for i in steps]
    return strip([split_views(frames[i], _nviews(rec)) for i in steps], labels, title=title, note=_note(rec))


def _origin(rec: dict) -> str:
    """The sidecar's provenance (``journal``, ``differs``, ``replay``; older sidecars: from ``matches_journal``)."""
    if "provenance" in rec:
        return rec["provenance"]
    return "journal" if rec.get("matches_journal") is True else ("differs" if rec.get("in_journal") else "replay")


def compare_strip(recs: list[dict], folder: Path, n: int) -> np.ndarray:
    """Rows of fingertips (same cell, same grasp index) at common times over the longest episode."""
    times = _times(max(r["frame_times"][-1] for r in recs), n)
    rows = []
    for r in recs:
        idx = [_frame_at(r, t) for t in times]
        frames = _frames(folder / f"{r['stem']}.mp4", idx)
        s = r["summary"]
        src = "journal" if _origin(r) == "journal" else "REPLAY, not the journal's"
        title = f"{r['tip']} ({src}): {s['termination']}, {s['rot_turns']:+.2f} turns in {s['duration']:.1f} s"
        rows.append(strip([split_views(frames[i], _nviews(r)) for i in idx], title=title))
    head = title_row(
        f"{recs[0]['object']} · tilt {recs[0]['tilt']:g}° · candidate {recs[0]['candidate']}: "
        "fingertips compared at t = " + ", ".join(f"{t:.1f}" for t in times) + " s",
        _note(recs[0]),
        rows[0].shape[1],
        rows[0].shape[1] // max(n, 1),
    )
    return stack([head] + rows)


def _times(t_end: float, n: int) -> list[float]:
    """``n`` times evenly spaced over [0, t_end] (s), both ends included."""
    return [t_end * j / (n - 1) for j in range(n)] if n > 1 else [t_end]


def _tip_order(out_dir) -> dict[str, int]:
    """Fingertip name -> position in the run's grid ({} without a readable journal)."""
    from .. import EvalError
    from ..experiment.journal import read_journal

    try:
        header, _ = read_journal(out_dir)
    except EvalError:
        return {}
    tips = (header or {}).get("config", {}).get("fingertips", [])
    return {t.get("name"): i for i, t in enumerate(tips) if isinstance(t, dict)}


def write_strips(out_dir, dest, n: int = 6) -> list[Path]:
    """Write every strip of the run in ``out_dir`` into ``dest/strips/`` (nothing, and no decoding, when the run
    has no videos). Returns the files written."""
    import imageio.v3 as iio

    recs = video_records(out_dir)
    if not recs:
        return []
    folder = Path(out_dir) / VIDEO_DIR
    target = Path(dest) / "strips"
    target.mkdir(parents=True, exist_ok=True)
    files = []
    for r in recs:
        p = target / f"{r['stem']}.png"
        iio.imwrite(p, episode_strip(r, folder, n))
        files.append(p)
    groups: dict[tuple, list[dict]] = {}
    for r in recs:
        groups.setdefault((r["object"], float(r["tilt"]), r["candidate"]), []).append(r)
    order = _tip_order(out_dir)
    for (obj, tilt, g), rs in groups.items():
        tips = {}
        for r in rs:  # one episode per fingertip (the lowest episode index)
            if r["tip"] not in tips or r["index"] < tips[r["tip"]]["index"]:
                tips[r["tip"]] = r
        if len(tips) < 2:
            continue
        rows = sorted(tips.values(), key=lambda r: (order.get(r["tip"], len(order)), r["tip"]))
        p = target / f"compare_{obj}_{tilt:g}_candidate{g}.png"
        iio.imwrite(p, compare_strip(rows, folder, n))
        files.append(p)
    return files

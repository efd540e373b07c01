"""Render grid episodes to MP4 + a time-lapse strip PNG + a JSON sidecar, headless (``MUJOCO_GL=egl`` default).

Each episode is re-run exactly as the grid runs it (:func:`eval.experiment.worker.run_episode_task`: same grasp,
same seed) twice in a child process (the GL backend is fixed when MuJoCo is first imported): once without
rendering, which gives the recorded time, cumulative turns and grasp quality the overlay shows (as the grid's
``trajectories/`` would hold them), and once with the :class:`eval.render.render_frames.FrameRenderer`; the two
summaries must be equal (rendering changes nothing) or the video is refused. Frames are written as they are
drawn (memory stays flat).

Files per episode, in ``out_dir``: ``<tip>__<object>__<tilt>__<index>.mp4`` (H.264, real time at ``fps``
frames per simulated second, the last frame held ``hold_end_s`` with the termination banner), ``<stem>.png``
(``strip_frames`` frames evenly spaced over the episode, with the overlay) and ``<stem>.json`` (episode key,
grasp index, summary, settings, per-frame simulated times, rendering time). Each file is written to a temporary
name and renamed.

Which episodes: for each fingertip, the episode of the cell that starts from candidate grasp ``grasp`` (the
candidates are shared by every fingertip, :mod:`eval.sim.candidates`; :func:`episode_for_candidate`), so the
fingertips are compared from the same start; by default the first candidate of the cell's order that every
rendered fingertip played (:func:`shared_candidate`); or an explicit episode index.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import EvalError
from .overlay import strip_title
from .render_frames import FrameSettings
from .render_scene import SceneLook

SIDECAR_VERSION = 1


@dataclass(frozen=True)
class VideoSettings:
    """``frames``: image size per view (px), views, contact drawing; ``fps``: frames per simulated second (the
    control rate divided by a whole number; the video plays in real time); ``strip_frames``: frames in the
    time-lapse strip; ``hold_end_s``: how long the last frame is held (s); ``look``: the render copy's looks."""

    frames: FrameSettings = field(default_factory=FrameSettings)
    fps: float = 20.0
    strip_frames: int = 6
    hold_end_s: float = 1.0
    look: SceneLook = field(default_factory=SceneLook)

    def __post_init__(self):
        if not (0.1 <= self.fps <= 1000.0):
            raise EvalError(f"⟦fps⟧ = {self.fps:g}; valid: the control rate (20 Hz) divided by a whole number")
        if not (1 <= self.strip_frames <= 24):
            raise EvalError(f"⟦strip_frames⟧ = {self.strip_frames}; valid: 1..24")
        if not (0.0 <= self.hold_end_s <= 10.0):
            raise EvalError(f"hold_end_s = {self.hold_end_s} s; valid: 0..10 s")

    def stride(self, control_hz: float) -> int:
        """Control steps per video frame (raises EvalError unless ``control_hz / fps`` is a whole number)."""
        k = control_hz / self.fps
        if abs(k - round(k)) > 1e-6 or round(k) < 1:
            ok = ", ".join(f"{control_hz / n:g}" for n in range(1, 6))
            raise EvalError(
                f"⟦fps⟧ = {self.fps:g}; valid: the control rate {control_hz:g} Hz divided by a whole number ({ok}, ...)"
            )
        return int(round(k))

    def to_dict(self) -> dict:
        return {
            "frames": {**asdict(self.frames), "views": list(self.frames.views)},
            "fps": self.fps,
            "strip_frames": self.strip_frames,
            "hold_end_s": self.hold_end_s,
            "look": asdict(self.look),
        }

    @classmethod
    def from_dict(cls, d: dict) -> VideoSettings:
        fr = dict(d["frames"])
        fr["views"] = tuple(fr["views"])
        return cls(FrameSettings(**fr), d["fps"], d["strip_frames"], d["hold_end_s"], SceneLook(**d["look"]))


@dataclass(frozen=True)
class VideoResult:
    """Paths written for one episode and its sidecar record (``render_s``: wall time of the rendered run,
    including drawing, overlay and encoding; ``physics_s``: the plain run)."""

    mp4: Path
    strip: Path
    sidecar: Path
    record: dict

    def line(self) -> str:
        r = self.record
        fr = r["settings"]["frames"]
        where = {
            "journal": ", the journal's episode (checked: same grasp, seed and result)",
            "replay": ", a REPLAY: not in the journal (labelled so on every frame)",
            "differs": ", a REPLAY that DIFFERS from the journal's record of this episode (labelled so on every"
            " frame; its grasp cache was rebuilt differently: render with the run's --cache-dir)",
        }[r.get("provenance", "replay")]
        return (
            f"video: {self.mp4} ({r['key']}, candidate {r['candidate']}{where}, {r['n_frames']} frames "
            f"{fr['width_px'] * len(fr['views'])}x{fr['height_px']} px, rendered in {r['render_s']:.1f} s = "
            f"{r['ms_per_frame']:.0f} ms/frame; strip {self.strip.name})"
        )


def provenance(record: dict | None, seed: int, candidate, summary: dict) -> str:
    """``journal`` when the journal's ``record`` of an episode has the rendered run's seed, candidate grasp and
    summary; ``differs`` when it is in the journal with any of them different; ``replay`` when it is not."""
    if record is None:
        return "replay"
    same = (
        record.get("summary") == summary
        and record.get("seed") == seed
        and record.get("candidate", candidate) == candidate
    )
    return "journal" if same else "differs"


def episode_for_candidate(grid, tip: str, obj: str, tilt: float, candidate: int, stable) -> int:
    """The episode index of cell (tip, obj, tilt) that starts from candidate grasp ``candidate`` (``stable``: the
    tip's stable candidate indices; the grid deals them by :func:`eval.experiment.seeding.dealt`); EvalError
    where the run plays no episode from it."""
    from ..experiment.seeding import candidate_order, dealt

    if not grid.grasp_cache:
        return 0
    mine = dealt(candidate_order(grid.seed, obj, tilt, grid.cache_candidates), stable)
    mine = mine[: grid.episodes * grid.replicates]
    if candidate not in mine:
        shown = ", ".join(str(c) for c in mine[:8]) + (", ..." if len(mine) > 8 else "")
        raise EvalError(
            f"⟦video_grasp⟧ = {candidate}: {tip}/{obj} at {tilt:g} deg plays no episode from that candidate in this "
            f"run; valid: a candidate it played ({shown or 'none'})"
        )
    return mine.index(candidate)


def shared_candidate(grid, tips, obj: str, tilt: float, records) -> int | None:
    """The first candidate of cell (obj, tilt)'s order that every fingertip in ``tips`` played (journal
    ``records``), else None (the fingertips share no start grasp in this cell)."""
    from ..experiment.seeding import candidate_order

    played = {t: set() for t in tips}
    for r in records:
        if r.get("object") == obj and float(r.get("tilt", math.nan)) == tilt and r.get("tip") in played:
            if r.get("candidate") is not None:
                played[r["tip"]].add(int(r["candidate"]))
    common = set.intersection(*played.values()) if played else set()
    order = candidate_order(grid.seed, obj, tilt, grid.cache_candidates)
    return next((int(c) for c in order if int(c) in common), None)


def stem(tip: str, obj: str, tilt: float, index: int) -> str:
    """File stem of an episode's video files (its journal key with ``|`` -> ``__``)."""
    from ..experiment.keys import episode_key, key_stem

    return key_stem(episode_key(tip, obj, tilt, index))


def render_videos(
    grid,
    requests: list[dict],
    out_dir,
    settings: VideoSettings = VideoSettings(),
    gl: str | None = None,
    journal: dict | None = None,
) -> list[VideoResult | str]:
    """Render every request ``{"tip", "obj", "tilt", and "index" or "grasp"}`` of ``grid`` into ``out_dir``
    in one child process (``MUJOCO_GL`` = ``gl``, else the environment's, else ``egl``). Returns per request a
    :class:`VideoResult`, or a one-line note (``video: ...``) when that episode cannot be rendered (e.g. its
    cell has no stable grasp). Raises EvalError when rendering itself fails. ``journal``: {episode key: journal
    record} of the run; a rendered episode is checked against its record (:func:`provenance`): only one with
    the record's grasp, seed and summary is shown as the journal's episode, quoting its numbers; any other is
    labelled "replay" on every frame (``provenance`` in the sidecar)."""
    from ..policies import load_policy

    settings.stride(load_policy(grid.policy, direction=grid.episode.direction).spec.control_hz)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    from ..experiment.worker import job_config

    job = {
        **job_config(grid),
        "requests": requests,
        "out_dir": str(out_dir),
        "settings": settings.to_dict(),
        "journal": {
            k: v
            for k, v in (journal or {}).items()
            if any(k.startswith(f"{r['tip']}|{r['obj']}|{float(r['tilt']):g}|") for r in requests)
        },
    }
    backend = gl or os.environ.get("MUJOCO_GL") or "egl"
    env = {**os.environ, "MUJOCO_GL": backend}
    if backend == "egl":
        env.setdefault("PYOPENGL_PLATFORM", "egl")
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    proc = subprocess.run(
        [sys.executable, "-m", "eval.render.video"], input=json.dumps(job), text=True, env=env, capture_output=True
    )
    results = []
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            rec = json.loads(line)
            if "error" in rec:
                results.append(f"video: {rec['error']}")
                continue
            s = rec["stem"]
            results.append(VideoResult(out_dir / f"{s}.mp4", out_dir / f"{s}.png", out_dir / f"{s}.json", rec))
    if proc.returncode != 0 or len(results) != len(requests):
        msg = (proc.stderr.strip().splitlines() or ["unknown error"])[-1]
        raise EvalError(
            f"video rendering failed (MUJOCO_GL={backend}): {msg}; valid: a headless GL "
            f"(egl, or osmesa after apt-get install libosmesa6)"
        )
    return results


def render_episode_video(
    grid,
    tip: str,
    obj: str,
    tilt: float,
    index: int | None,
    out_dir,
    settings: VideoSettings = VideoSettings(),
    grasp: int | None = None,
) -> VideoResult:
    """Render one episode (by ``index``, or the one starting from grasp index ``grasp``); see the module."""
    req = {"tip": tip, "obj": obj, "tilt": float(tilt)}
    req.update({"grasp": int(grasp if grasp is not None else 0)} if index is None else {"index": int(index)})
    res = render_videos(grid, [req], out_dir, settings)[0]
    if isinstance(res, str):
        raise EvalError(res.removeprefix("video: "))
    return res


# ---------------------------------------------------------------- child process
def _write_atomic(path: Path, write) -> None:
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    write(tmp)
    os.replace(tmp, path)


def _render_one(cfg: dict, req: dict, out_dir: Path, settings: VideoSettings, journal: dict | None = None) -> dict:
    import imageio.v2 as imageio

    from ..experiment import worker
    from .overlay import Caption, FrameInfo, Overlay, evenly_spaced, legend_note, strip
    from .render_frames import FrameRenderer
    from .render_scene import render_model

    state = worker.grid_state(cfg)
    grid = state.grid
    tip, obj, tilt = req["tip"], req["obj"], float(req["tilt"])
    grasps, _source = worker.cell_grasps(state, tip, obj, tilt)
    if not grasps:
        raise EvalError(f"{tip}/{obj}: no grasp stable at every checked tilt; nothing to render")
    index = req["index"] if "index" in req else episode_for_candidate(grid, tip, obj, tilt, req["grasp"], grasps)
    task = grid.task(tip, obj, tilt, int(index))
    # pass 1: the plain episode and its recorded arrays (as the grid's trajectories/ holds them: float32)
    t0 = time.perf_counter()
    plain, res = worker.run_episode_task(cfg, task)
    z = worker.trajectory_arrays(res.arrays())
    t, turns, quality = z["t"].astype(float), z["cum_turns"].astype(float), z["quality"].astype(float)
    physics_s = time.perf_counter() - t0
    n = len(t)
    control_hz = state.policy.spec.control_hz
    dt = float(t[1] - t[0]) if n > 1 else 1.0 / control_hz
    stride = settings.stride(control_hz)
    video_steps = list(range(0, n, stride))
    if video_steps[-1] != n - 1:
        video_steps.append(n - 1)
    strip_steps = evenly_spaced(n, settings.strip_frames)
    video_set, strip_set = set(video_steps), set(strip_steps)
    wanted = video_set | strip_set
    termination = plain["summary"]["termination"]
    grasp_index = plain["candidate"]
    origin = provenance((journal or {}).get(task.key), plain["seed"], grasp_index, plain["summary"])
    replay = origin != "journal"
    mask = np.asarray(z.get("tip_mask", np.zeros((n, 0))), bool)
    from hand_models.kinematics import FINGERS

    tspec = next(s for s in grid.fingertips if s.name == tip)
    ospec = next(o for o in grid.objects if o.name == obj)
    rscene = render_model(tspec, ospec, tilt, grid.physics, settings.look)
    frames = FrameRenderer(rscene, settings.frames)
    fps = control_hz / stride
    name = stem(tip, obj, tilt, task.index)
    mp4 = out_dir / f"{name}.mp4"
    tmp_mp4 = mp4.with_name(name + ".tmp.mp4")
    writer = imageio.get_writer(
        tmp_mp4,
        fps=fps,
        codec="libx264",
        quality=8,
        macro_block_size=8,
        pixelformat="yuv420p",
        ffmpeg_log_level="error",
        output_params=["-preset", "faster"],
    )
    caption = {}
    kept: dict[int, np.ndarray] = {}
    times: list[float] = []
    counter = {"k": 0, "draw_s": 0.0}

    def renderer(model, data):
        k = counter["k"]
        counter["k"] += 1
        if k not in wanted or k >= n:
            return None
        t1 = time.perf_counter()
        raw = img = frames(model, data)
        if "c" not in caption:
            views = tuple(v.label for v in frames.views) if len(frames.views) > 1 else ()
            cap = Caption(
                f"{tip} · {obj} · tilt {tilt:g}° · episode {task.index} (grasp {grasp_index})"
                + (" · REPLAY" if replay else " · journal"),
                frames.gravity_px(),
                views,
                True,
                settings.frames.force_label,
            )
            caption["c"] = Overlay(cap, img.shape[1], img.shape[0], settings.frames.width_px)
        info = FrameInfo(
            float(t[k]),
            float(turns[k]),
            float(quality[k]),
            termination if k == n - 1 else None,
            tuple(f for f, on in zip(FINGERS, mask[k]) if on) if len(mask) else None,
            replay,
        )
        img = caption["c"](img, info)
        if k in video_set:
            reps = 1 + (int(round(settings.hold_end_s * fps)) if k == n - 1 else 0)
            for _ in range(reps):
                writer.append_data(img)
                times.append(float(t[k]))
        if k in strip_set:
            kept[k] = (raw, info)
        counter["draw_s"] += time.perf_counter() - t1
        return None

    t0 = time.perf_counter()
    try:
        rendered, _res = worker.run_episode_task(cfg, task, renderer=renderer)
    except BaseException:
        writer.close()
        tmp_mp4.unlink(missing_ok=True)
        raise
    finally:
        frames.close()
    writer.close()
    render_s = time.perf_counter() - t0
    if rendered["summary"] != plain["summary"]:
        tmp_mp4.unlink(missing_ok=True)
        raise EvalError(
            f"{task.key}: the rendered run's summary differs from the plain run's (rendering must not "
            "change the episode); please report this"
        )
    os.replace(tmp_mp4, mp4)
    png = out_dir / f"{name}.png"
    labels = [f"t {t[k]:.1f} s · {turns[k]:+.2f} turns" for k in strip_steps]
    title = strip_title(tip, obj, tilt, task.index, grasp_index, plain["summary"], origin)
    nv = len(settings.frames.views)
    small = [
        Overlay(Caption("", (g,), (), False), settings.frames.width_px, settings.frames.height_px)
        for g in frames.gravity_px()
    ]
    tiles = []
    for k in strip_steps:
        raw, info = kept[k]
        tiles.append(np.concatenate([ov(v, info) for ov, v in zip(small, np.split(raw, nv, axis=1))], axis=0))
    img = strip(tiles, labels, title=title, note=legend_note(settings.frames.force_label))
    import imageio.v3 as iio

    _write_atomic(png, lambda p: iio.imwrite(p, img))
    n_drawn = len(wanted)
    record = {
        "version": SIDECAR_VERSION,
        "stem": name,
        "key": task.key,
        "tip": tip,
        "object": obj,
        "tilt": tilt,
        "index": task.index,
        "seed": plain["seed"],
        "candidate": grasp_index,
        "in_journal": task.key in (journal or {}),
        "provenance": origin,
        "summary": plain["summary"],
        "matches_journal": (origin == "journal") if task.key in (journal or {}) else None,
        "settings": settings.to_dict(),
        "fps": fps,
        "dt": dt,
        "n_frames": len(times),
        "frame_times": [round(x, 6) for x in times],
        "strip_steps": strip_steps,
        "metrics_unchanged": True,
        "physics_s": round(physics_s, 3),
        "render_s": round(render_s, 3),
        "ms_per_frame": round(1e3 * counter["draw_s"] / max(n_drawn, 1), 2),
        "gl": os.environ.get("MUJOCO_GL", ""),
    }
    side = out_dir / f"{name}.json"
    _write_atomic(side, lambda p: p.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n"))
    return record


def _main(job: dict) -> None:
    from ..sim.scene import PhysicsSpec  # noqa: F401  (imports mujoco with the GL backend of this process)

    cfg = {k: job[k] for k in ("config", "hash", "cache_dir")}
    settings = VideoSettings.from_dict(job["settings"])
    out_dir = Path(job["out_dir"])
    for req in job["requests"]:
        try:
            rec = _render_one(cfg, req, out_dir, settings, job.get("journal"))
        except EvalError as exc:
            print(json.dumps({"error": " ".join(str(exc).splitlines())}), flush=True)
            continue
        keys = (
            "stem",
            "key",
            "candidate",
            "in_journal",
            "provenance",
            "matches_journal",
            "n_frames",
            "render_s",
            "physics_s",
            "ms_per_frame",
            "settings",
            "summary",
        )
        print(json.dumps({k: rec[k] for k in keys}), flush=True)


if __name__ == "__main__":
    _main(json.loads(sys.stdin.read()))

"""One-call entry points used by the CLI and the demo: build a grid from plain options, run it, report.

Every option is checked here or in the grid before anything is written; errors are one line naming the
CLI flag, the value and the valid range (EvalError / fingertips.common.PathError, exit 2 in the CLI).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from .errors import EvalError, opt
from .experiment.checks import check_run
from .experiment.driver import run_grid
from .experiment.options import parse_axis, parse_list, parse_tilts
from .experiment.spec import GridSpec
from .sim.hands import parse_fingertip
from .sim.objects import parse_object
from .sim.runner import EpisodeSpec, Randomization
from .sim.scene import PhysicsSpec
from .sim.variants import hand_ref

#: The fingertips ``tipcast eval`` evaluates when neither ``--fingertips`` nor ``--hand`` is given.
DEFAULT_FINGERTIPS = "stock,aligned,orth,sphere,flat"


def make_grid(
    *,
    fingertips: str | None = DEFAULT_FINGERTIPS,
    objects: str = "cylinder,cuboid,ball",
    tilts: str = "0,45,90,180",
    episodes: int = 10,
    seed: int = 0,
    policy: str = "builtin",
    cap_s: float = 35.0,
    direction: int = 1,
    task_axis: str = "0,-1,0",
    randomize: bool = False,
    grasp_cache: bool = True,
    cache_candidates: int = 1000,
    cache_dir: str | None = None,
    physics: PhysicsSpec = PhysicsSpec(),
    hands=(),
    cache_seed: int = 0,
    replicates: int = 1,
) -> GridSpec:
    """A GridSpec from comma-separated CLI-style options, by keyword (tilts in degrees, cap in s, axis in F_h, seed
    0..2^32-1). ``fingertips``: items of the fingertip grammar (:func:`eval.sim.hands.parse_fingertip`: presets,
    ``KX:KY`` pairs in 1/m, design folders, hand variant folders; None = the five presets unless ``hands`` are
    given); ``hands``: more ``tipcast hand`` variant folders (``--hand``), each evaluated as written. Nothing is
    written; a bad option raises EvalError naming its option (:func:`eval.errors.opt`)."""
    if cache_dir is not None:
        from fingertips.common import check_out_dir

        check_out_dir(cache_dir, opt("cache_dir"))
    if fingertips is None and not hands:
        fingertips = DEFAULT_FINGERTIPS
    items = [parse_fingertip(t) for t in parse_list(fingertips, "fingertips")] if fingertips is not None else []
    for h in hands:  # --hand: the grammar's variant folders only
        ref, spec = hand_ref(h, "hand")
        items.append((spec, ref))
    tips = tuple(spec for spec, _ref in items)
    names = [t.name for t in tips]
    for n in names:
        if names.count(n) > 1:
            raise EvalError(
                f"{opt('fingertips')}/{opt('hand')}: {n!r} appears twice; valid: each fingertip or hand once"
            )
    objs = tuple(parse_object(o) for o in parse_list(objects, "objects"))
    axis = parse_axis(task_axis)
    ep = EpisodeSpec(
        cap_s=cap_s, task_axis_h=axis, direction=direction, randomization=Randomization() if randomize else None
    )
    return GridSpec(
        fingertips=tips,
        objects=objs,
        tilts=parse_tilts(tilts),
        episodes=episodes,
        seed=seed,
        policy=policy,
        episode=ep,
        physics=physics,
        grasp_cache=grasp_cache,
        cache_candidates=cache_candidates,
        cache_dir=cache_dir,
        cache_seed=cache_seed,
        replicates=replicates,
        hands=tuple(ref for _spec, ref in items if ref is not None),
    )


def check_evaluate(
    grid: GridSpec,
    out,
    resume: bool = False,
    workers: int = 2,
    executor: str = "process",
    video=False,
    save_trajectories: bool = False,
    address: str | None = None,
) -> Path:
    """Check everything :func:`evaluate` will write before any work: the grid's own checks
    (:func:`eval.experiment.checks.check_run`), ``report/`` (absent, empty or an unchanged report tipcast wrote),
    ``videos/`` (a folder if present) and the video settings (``video``: False, True or
    :class:`eval.render.video.VideoSettings`; its fps must divide the policy's control rate). Returns ``out``."""
    from fingertips.common import check_replaceable

    from .report import REPORT_KIND

    out = check_run(grid, out, workers, executor, save_trajectories, address)
    check_replaceable(out / "report", REPORT_KIND, "⟦out⟧")
    videos = out / "videos"
    if video and os.path.lexists(videos) and (os.path.islink(videos) or not os.path.isdir(videos)):
        raise EvalError(f"⟦out⟧: {videos} is not a folder; valid: a folder for the videos (move it away)")
    if video:
        from .policies import load_policy
        from .render.video import VideoSettings

        check_replaceable(videos, VIDEOS_KIND, "--out")

        settings = video if isinstance(video, VideoSettings) else VideoSettings()
        settings.stride(load_policy(grid.policy, direction=grid.episode.direction).spec.control_hz)
    return out


def evaluate(
    grid: GridSpec,
    out,
    resume: bool = False,
    workers: int = 2,
    executor: str = "process",
    video=False,
    save_trajectories: bool = False,
    on_episode: Callable[[dict], None] | None = None,
    on_cache: Callable[[str], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    plots: bool = True,
    video_grasp: int | None = None,
    address: str | None = None,
) -> tuple[list[str], list[Path]]:
    """Run the grid into ``out`` (journal + optional videos/ + report/). Returns (summary lines, report files).
    ``video`` (True or a :class:`eval.render.video.VideoSettings`): per fingertip, render the episode of the first
    object and tilt that starts from candidate grasp ``video_grasp`` (default: the first candidate every
    fingertip played, :func:`eval.render.video.shared_candidate`) (MP4, strip PNG, sidecar; see
    :mod:`eval.render.video`) before the report, whose strips then include them. ``address``: the Ray cluster of
    ``executor="ray"``. Paths and options are checked first (:func:`check_evaluate`), so a refused run writes
    nothing."""
    from .report import tables, write_report

    out = check_evaluate(grid, out, resume, workers, executor, video, save_trajectories, address)
    run = run_grid(
        grid,
        out,
        resume=resume,
        workers=workers,
        executor=executor,
        on_episode=on_episode,
        on_cache=on_cache,
        on_start=on_start,
        save_trajectories=save_trajectories,
        address=address,
    )
    lines = list(run.cache_lines)
    lines.append(
        f"eval: {run.n_run} episodes run, {run.n_skipped} already in the journal -> {Path(out) / 'journal.jsonl'}"
    )
    strip_frames = 6
    if video:
        from .render.video import VideoSettings, render_videos

        settings = video if isinstance(video, VideoSettings) else VideoSettings()
        strip_frames = settings.strip_frames
        from .experiment.journal import read_journal

        records = read_journal(out)[1]
        obj0, tilt0 = grid.objects[0].name, float(grid.tilts[0])
        reqs = _video_requests(grid, [t.name for t in grid.fingertips], obj0, tilt0, video_grasp, None, records)
        journal = {e["key"]: e for e in records}
        from fingertips.common import write_marker

        try:
            results = render_videos(grid, reqs, Path(out) / "videos", settings, journal=journal)
        finally:  # checked clean first, so what is in videos/ now is this run's (also after a failed render)
            if os.path.isdir(Path(out) / "videos"):
                write_marker(Path(out) / "videos", VIDEOS_KIND)
        lines += [res if isinstance(res, str) else res.line() for res in results]
    files = write_report(out, with_plots=plots, strip_frames=strip_frames)
    lines.insert(len(run.cache_lines) + 1, tables(out)[0].markdown())
    lines.append(f"report: {Path(out) / 'report'} ({len(files)} files)")
    return lines, files


#: The kind of ``OUT/videos/`` (marker ``.tipcast``): its files are replaced only while tipcast wrote them.
VIDEOS_KIND = "videos"


def _check_rendered(tips, obj: str, tilt: float, grasp, episode, records, out) -> None:
    """Refuse (before rendering) what cannot be rendered from the journal: a fingertip without a finished
    episode in cell (``obj``, ``tilt``), an ``episode`` index or a candidate ``grasp`` it did not play."""
    cell = {t: [r for r in records if r["tip"] == t and r["object"] == obj and float(r["tilt"]) == tilt] for t in tips}
    for t, recs in cell.items():
        if not recs:
            raise EvalError(
                f"the journal in {out} has no finished episode of fingertip {t!r}, object {obj!r}, tilt {tilt:g}; "
                "valid: a cell the run finished episodes of (tipcast eval --resume finishes it)"
            )
        if episode is not None and episode not in {r["index"] for r in recs}:
            done = sorted(r["index"] for r in recs)
            raise EvalError(
                f"--episode = {episode}: fingertip {t!r} has no finished episode {episode} in this cell; valid: "
                f"{_span(done)}"
            )
        if grasp is not None:
            played = sorted({r["candidate"] for r in recs if r.get("candidate") is not None})
            if played and grasp not in played:
                raise EvalError(
                    f"--grasp = {grasp}: fingertip {t!r} played no episode from that candidate in this cell; "
                    f"valid: {_span(played)}"
                )


def _span(values: list[int], n: int = 8) -> str:
    shown = ", ".join(str(v) for v in values[:n])
    return shown + (f", ... ({len(values)} in all)" if len(values) > n else "")


def _video_requests(grid, tips, obj: str, tilt: float, grasp, episode, records) -> list[dict]:
    """Render requests per fingertip: episode ``episode``, or the one from candidate ``grasp``, or (both None)
    from the first candidate every fingertip played (each tip's episode 0 where they share none)."""
    from .render.video import shared_candidate

    if episode is not None:
        return [{"tip": t, "obj": obj, "tilt": tilt, "index": int(episode)} for t in tips]
    if grasp is None and grid.grasp_cache:
        grasp = shared_candidate(grid, tips, obj, tilt, records)
    if grasp is None:
        return [{"tip": t, "obj": obj, "tilt": tilt, "index": 0} for t in tips]
    return [{"tip": t, "obj": obj, "tilt": tilt, "grasp": int(grasp)} for t in tips]


def report(out, plots: bool = True, strip_frames: int = 6) -> tuple[str, list[Path]]:
    """``tipcast report OUT``: check that ``out`` is a folder holding a valid journal and that ``out/report``
    may be (re)written, then write the report. Returns (the swap table as Markdown, report files)."""
    from fingertips.common import check_out_dir, check_replaceable

    from .experiment.journal import read_journal
    from .report import REPORT_KIND, tables, write_report

    if not (1 <= strip_frames <= 24):
        raise EvalError(f"⟦strip_frames⟧ = {strip_frames}; valid: 1..24")
    out = check_out_dir(out, "OUT")
    read_journal(out)  # no folder or no journal: "no results journal at ..."
    check_replaceable(out / "report", REPORT_KIND, "OUT")
    files = write_report(out, with_plots=plots, strip_frames=strip_frames)
    return tables(out)[0].markdown(), files


def render_run(
    out,
    settings=None,
    fingertips: str | None = None,
    obj: str | None = None,
    tilt: float | None = None,
    episode: int | None = None,
    grasp: int | None = None,
    cache_dir: str | None = None,
) -> list[str]:
    """``tipcast video OUT``: render episodes of the finished run in ``out`` again (exactly: the grid is rebuilt
    from the journal's configuration, which must still hash the same, i.e. same policy file and MuJoCo) into
    ``out/videos/``, then rewrite ``out/report/``. Per fingertip (default: all of the run's), the episode
    ``episode`` of (``obj``, ``tilt``) (default: the run's first), or the one starting from candidate grasp
    ``grasp`` (default: the first candidate every rendered fingertip played). Returns the output lines."""
    from fingertips.common import check_out_dir, check_replaceable, write_marker

    from .experiment.journal import read_journal
    from .experiment.spec import grid_from_config
    from .render.video import VideoSettings, render_videos
    from .report import REPORT_KIND

    settings = settings or VideoSettings()
    out = check_out_dir(out, "OUT")
    header, eps = read_journal(out)
    if header is None:
        raise EvalError(f"journal in {out} has no header line")
    if cache_dir is not None:
        check_out_dir(cache_dir, "⟦cache_dir⟧")
    grid = grid_from_config(header["config"], cache_dir)
    if grid.config_hash() != header["config_hash"]:
        raise EvalError(
            f"the run in {out} was made with another policy file or MuJoCo version than this tipcast "
            "has (its configuration hash differs); valid: the tipcast that ran it"
        )
    names = [s.name for s in grid.fingertips]
    tips = parse_list(fingertips, "fingertips") if fingertips is not None else names
    for t in tips:
        if t not in names:
            raise EvalError(f"⟦fingertips⟧: {t!r} is not in the run; valid: {', '.join(names)}")
    objs = [o.name for o in grid.objects]
    obj = obj if obj is not None else objs[0]
    if obj not in objs:
        raise EvalError(f"⟦object⟧ = {obj!r} is not in the run; valid: {', '.join(objs)}")
    tilt = float(tilt) if tilt is not None else float(grid.tilts[0])
    if tilt not in [float(t) for t in grid.tilts]:
        raise EvalError(f"⟦tilt⟧ = {tilt:g} is not in the run; valid: {', '.join(f'{t:g}' for t in grid.tilts)}")
    if episode is not None and not (0 <= episode <= 100000):
        raise EvalError(f"⟦episode⟧ = {episode}; valid: 0..100000")
    if grasp is not None and not (0 <= grasp < grid.cache_candidates):
        raise EvalError(f"⟦grasp⟧ = {grasp}; valid: a candidate index 0..{grid.cache_candidates - 1}")
    videos = out / "videos"
    if os.path.lexists(videos) and (os.path.islink(videos) or not os.path.isdir(videos)):
        raise EvalError(f"OUT: {videos} is not a folder; valid: a folder for the videos (move it away)")
    check_replaceable(out / "report", REPORT_KIND, "OUT")
    check_replaceable(videos, VIDEOS_KIND, "OUT")
    _check_rendered(tips, obj, tilt, grasp, episode, eps, out)
    reqs = _video_requests(grid, tips, obj, tilt, grasp, episode, eps)
    journal = {e["key"]: e for e in eps}
    try:
        results = render_videos(grid, reqs, videos, settings, journal=journal)
    finally:  # checked clean above, so what is in videos/ now is this run's (also after a failed render)
        if os.path.isdir(videos):
            write_marker(videos, VIDEOS_KIND)
    lines = [r if isinstance(r, str) else r.line() for r in results]
    _table, files = report(out, strip_frames=settings.strip_frames)
    lines.append(f"report: {out / 'report'} ({len(files)} files)")
    return lines

"""``tipcast eval``'s options (:class:`EvalOptions`) and the video options it shares with ``tipcast video``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import EvalError, check_int, opt


def video_settings(width_px: int = 480, height_px: int = 360, fps: float = 20.0, views: str = "palm", strip_frames=6):
    """:class:`eval.render.video.VideoSettings` from the video options (frame size in px, frames per simulated
    second, camera views, strip frames); raises EvalError naming the option."""
    from ..render.render_frames import FrameSettings
    from ..render.render_view import parse_views
    from ..render.video import VideoSettings

    check_int(width_px, opt("width_px"), 32, 3840, "px")
    check_int(height_px, opt("height_px"), 32, 2160, "px")
    names = tuple(v.name for v in parse_views(views))
    return VideoSettings(FrameSettings(width_px, height_px, names), fps=fps, strip_frames=strip_frames)


@dataclass(frozen=True)
class EvalOptions:
    """``tipcast eval``: the grid (fingertip items of the grammar, :func:`eval.sim.hands.parse_fingertip`; objects;
    tilts in deg; episodes; policy; seeds; cap in s; task axis in F_h; grasp-cache settings), the run (``out``,
    ``resume``, ``workers``, ``executor``, trajectories) and the videos (size in px, fps, views, strip frames,
    checked with or without ``video``). The constructor checks all of it and every path the run writes
    (:func:`eval.api.check_evaluate`); nothing is written."""

    out: str
    fingertips: str | None = None
    hand: tuple[str, ...] = ()
    objects: str = "cylinder,cuboid,ball"
    tilts: str = "0,45,90,180"
    episodes: int = 10
    policy: str = "builtin"
    seed: int = 0
    replicates: int = 1
    workers: int = 2
    resume: bool = False
    cap_s: float = 35.0
    direction: int = 1
    task_axis: str = "0,-1,0"
    randomize: bool = False
    no_grasp_cache: bool = False
    cache_candidates: int = 1000
    cache_seed: int = 0
    cache_dir: str | None = None
    executor: str = "process"
    address: str | None = None
    video: bool = False
    video_grasp: int | None = None
    width_px: int = 480
    height_px: int = 360
    fps: float = 20.0
    views: str = "pads"
    strip_frames: int = 6
    save_trajectories: bool = False
    grid: object = field(init=False, repr=False, compare=False)
    videos: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from ..api import check_evaluate, make_grid

        object.__setattr__(self, "hand", tuple(self.hand or ()))
        grid = make_grid(
            fingertips=self.fingertips,
            objects=self.objects,
            tilts=self.tilts,
            episodes=self.episodes,
            seed=self.seed,
            policy=self.policy,
            cap_s=self.cap_s,
            direction=self.direction,
            task_axis=self.task_axis,
            randomize=self.randomize,
            grasp_cache=not self.no_grasp_cache,
            cache_candidates=self.cache_candidates,
            cache_dir=self.cache_dir,
            hands=self.hand,
            cache_seed=self.cache_seed,
            replicates=self.replicates,
        )
        if self.video_grasp is not None and not (0 <= self.video_grasp < grid.cache_candidates):
            raise EvalError(
                f"{opt('video_grasp')} = {self.video_grasp}; valid: a candidate index 0..{grid.cache_candidates - 1}"
            )
        videos = video_settings(self.width_px, self.height_px, self.fps, self.views, self.strip_frames)
        check_evaluate(
            grid,
            self.out,
            self.resume,
            self.workers,
            self.executor,
            videos if self.video else False,
            self.save_trajectories,
            self.address,
        )
        object.__setattr__(self, "grid", grid)
        object.__setattr__(self, "videos", videos)

    def run(
        self,
        on_start: Callable[[int, int], None] | None = None,
        on_cache: Callable[[str], None] | None = None,
        on_episode: Callable[[dict], None] | None = None,
    ) -> tuple[list[str], list[Path]]:
        """Run the grid into ``out``, then its videos and report (:func:`eval.api.evaluate`)."""
        from ..api import evaluate

        return evaluate(
            self.grid,
            self.out,
            resume=self.resume,
            workers=self.workers,
            executor=self.executor,
            address=self.address,
            save_trajectories=self.save_trajectories,
            video=self.videos if self.video else False,
            video_grasp=self.video_grasp,
            on_start=on_start,
            on_cache=on_cache,
            on_episode=on_episode,
        )

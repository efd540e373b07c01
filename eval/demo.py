"""``tipcast demo OUT``: the whole pipeline on the embedded defaults.

Stages, each writing one sub-folder of OUT: fingertips/ -> molds/ -> hands/ -> eval/ (+ report) -> perturb/ (a small
``tipcast perturb`` run and its report) -> sweep/ (a small (kx, ky) sweep with its heat maps and best design).
Every stage function takes (out_dir, quick, progress) and returns summary lines; each stage folder is
written whole (atomically) and replaces only a folder an earlier demo wrote (see :mod:`fingertips.common`).
Every stage folder is checked before the first stage runs, so a refused OUT leaves nothing behind.
"""

from __future__ import annotations

from pathlib import Path

#: Stage folder -> kind of folder (ownership marker).
FOLDERS = {
    "fingertips": "demo fingertips stage",
    "molds": "demo molds stage",
    "hands": "demo hands stage",
    "eval": "demo eval stage",
    "perturb": "demo perturb stage",
    "sweep": "demo sweep stage",
}


def _stage_dir(out: Path, name: str):
    from fingertips.common import atomic_dir

    return atomic_dir(out / name, kind=FOLDERS[name], what="OUT")


def _fingertips(out: Path, quick: bool, progress) -> list[str]:
    import fingertips as ft
    from fingertips import analysis
    from fingertips.design import write_designs
    from fingertips.preview import render_png

    specs = ft.all_presets()
    task = progress.add_task("fingertips", total=len(specs)) if progress else None
    with _stage_dir(out, "fingertips") as tmp:
        write_designs(specs, tmp, on_done=(lambda _n: progress.advance(task)) if progress else None, what="OUT")
        (tmp / "analysis.md").write_bytes(analysis.markdown(specs).encode())
        render_png([ft.build(s) for s in specs], tmp / "preview.png")
    return [f"fingertips: {len(specs)} designs, analysis.md, preview.png -> {out / 'fingertips'}"]


def _hands(out: Path, quick: bool, progress) -> list[str]:
    from fingertips.presets import all_presets
    from hand_models import CoacdParams
    from hand_models.variant import write_variants

    specs = all_presets()
    task = progress.add_task("hand variants", total=len(specs)) if progress else None
    with _stage_dir(out, "hands") as tmp:
        write_variants(
            specs,
            tmp,
            coacd=CoacdParams.quick() if quick else None,
            on_done=(lambda _n: progress.advance(task)) if progress else None,
            what="OUT",
        )
    return [f"hands: {len(specs)} variants (MJCF + URDF) -> {out / 'hands'}"]


def _molds(out: Path, quick: bool, progress) -> list[str]:
    import fingertips as ft
    from molds import write_molds

    specs = [ft.preset(n) for n in ft.CAST_PRESETS]
    task = progress.add_task("molds", total=len(specs)) if progress else None
    with _stage_dir(out, "molds") as tmp:
        write_molds(specs, tmp, on_done=(lambda _n: progress.advance(task)) if progress else None, what="OUT")
    return [f"molds: {len(specs)} mold sets (base, core, 2 cavity halves, fabrication.md) -> {out / 'molds'}"]


def _eval(out: Path, quick: bool, progress) -> list[str]:
    """Small fixed-policy swap evaluation (5 fingertips x cylinder) and its report -> out/eval/."""
    import fingertips as ft
    from eval.api import evaluate, make_grid

    grid = make_grid(
        fingertips=",".join(ft.PRESET_NAMES),
        objects="cylinder",
        tilts="0" if quick else "0,90",
        episodes=2 if quick else 3,
        policy="builtin",
        cap_s=12.0 if quick else 35.0,
        cache_candidates=8 if quick else 40,
    )
    task = progress.add_task("swap evaluation", total=len(grid.tasks())) if progress else None
    with _stage_dir(out, "eval") as tmp:
        lines, _ = evaluate(grid, tmp, workers=2, on_episode=(lambda _r: progress.advance(task)) if progress else None)
    return [line.replace(str(tmp), str(out / "eval")) for line in lines if not line.startswith("**")] + [
        f"eval: swap table -> {out / 'eval' / 'report' / 'swap.md'}"
    ]


def _perturb(out: Path, quick: bool, progress) -> list[str]:
    """A small perturbation run (``tipcast perturb``: ramps, impulses and random pushes on the held can) of the five
    fingertips and its report -> out/perturb/. Same tilts and grasp candidates as the eval stage, so it reuses its
    grasp caches; quick: one start grasp, four ramp directions, one impulse, two short pushed episodes."""
    import fingertips as ft
    from eval.perturb.api import make_perturb_grid, perturb

    pgrid = make_perturb_grid(
        fingertips=",".join(ft.PRESET_NAMES),
        objects="cylinder",
        tilts="0" if quick else "0,90",
        grasps=1 if quick else 2,
        directions="+X,+Y,-Y,+Z" if quick else "tangent8,+Z,-Z,+RX",
        impulse_directions="+Y" if quick else "+X,+Y,-Y,-Z",
        impulses_n_s="0.4" if quick else "0.2,0.8",
        push_n="0,2",
        push_cap_s=2.0 if quick else 5.0,
        cache_candidates=8 if quick else 40,
    )
    task = progress.add_task("perturbation starts", total=len(pgrid.starts())) if progress else None
    per = len(pgrid.record_keys(pgrid.starts()[0]))
    with _stage_dir(out, "perturb") as tmp:
        lines, _ = perturb(
            pgrid,
            tmp,
            workers=2,
            on_record=(lambda _r: progress.advance(task, 1.0 / per)) if progress else None,
            plots=not quick,
            contact=not quick,
        )
    return [
        line.replace(str(tmp), str(out / "perturb"))
        for line in lines
        if not line.endswith("stable at all tilts (read from the disk cache)")
    ]


def _sweep(out: Path, quick: bool, progress) -> list[str]:
    """A small (kx, ky) grid sweep -> out/sweep/: the four cast presets' corners (kx, ky in {0, 25} 1/m; quick:
    ky = 0 only) x cylinder at the eval stage's tilts, short episodes, with heat maps, summary and best/
    (fingertip, molds, hand). Its points are the presets' numeric twins with the eval stage's tilts and grasp
    candidates, so they reuse its grasp caches."""
    from eval.sweep import Hooks, make_sweep, sweep

    spec = make_sweep(
        kx="0:25:2",
        ky="0" if quick else "0:25:2",
        objects="cylinder",
        tilts="0" if quick else "0,90",
        episodes=1 if quick else 2,
        cap_s=2.0 if quick else 10.0,
        cache_candidates=8 if quick else 40,
    )
    n = len(spec.points()) * len(spec.grid.tilts) * spec.grid.episodes
    task = progress.add_task("(kx, ky) sweep episodes", total=n) if progress else None
    hooks = Hooks(episode=(lambda _r: progress.advance(task)) if progress else None)
    with _stage_dir(out, "sweep") as tmp:
        lines, _run = sweep(spec, tmp, workers=1, hooks=hooks)  # short episodes: no pool to start
    return [line.replace(str(tmp), str(out / "sweep")) for line in lines[:2] + lines[-3:]]


#: The pipeline, in order: fingertips -> molds -> hand variants -> swap evaluation + report -> perturbation tests +
#: report -> (kx, ky) sweep.
STAGES = [_fingertips, _molds, _hands, _eval, _perturb, _sweep]


def check_demo_out(out) -> Path:
    """Check, before any work, that ``out`` can hold the demo: a folder (new or existing) whose stage
    folders are absent, empty or written by an earlier demo. Raises PathError; returns ``out``."""
    from fingertips.common import check_out_dir, check_replaceable

    out = check_out_dir(out, "OUT")
    for name, kind in FOLDERS.items():
        check_replaceable(out / name, kind, "OUT")
    return out


def run_demo(out: str | Path, quick: bool = False, progress=None) -> list[str]:
    """Run every stage into ``out`` (SI units inside; print files in mm); returns the summary lines."""
    out = check_demo_out(out)
    lines: list[str] = []
    for stage in STAGES:
        lines += stage(out, quick, progress)
    return lines

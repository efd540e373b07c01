"""tipcast command line: parse, call one package, print. Console command: ``tipcast``.

Units: curvature flags are in 1/m (SI); length flags say their unit in their name (``--width-mm``).
Every user error is one line on stderr (``tipcast: error: ...``) and exit code 2, checked before
anything is written; Ctrl-C prints ``tipcast: aborted`` and exits 130. Output folders are replaced only
when tipcast wrote them (see :mod:`fingertips.common`).
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from eval import EvalError
from fingertips import FingertipError
from fingertips.common import PathError
from hand_models import HandModelError
from molds import MoldError

USER_ERRORS = (FingertipError, MoldError, HandModelError, EvalError, PathError)


class EnvironmentProblem(Exception):
    """An installed dependency outside the range tipcast supports (one line, exit 2)."""


class Interrupted(BaseException):
    """Raised by the SIGINT handler (typer turns a KeyboardInterrupt into a silent exit code)."""


try:  # typer >= 0.20 vendors its own click; older versions use click itself
    from typer._click import exceptions as _clickx
except ImportError:  # pragma: no cover
    from click import exceptions as _clickx

app = typer.Typer(
    name="tipcast",
    help="Fingertip co-design and fabrication for the Allegro Hand V4: design (kx, ky) fingertips, "
    "cast them, splice them into hand models and evaluate them under a fixed policy.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
out_console = Console(width=120) if not sys.stdout.isatty() else Console()


def _print_version(value: bool) -> None:
    if value:
        from fingertips.common.versions import version_report

        for line in version_report():
            out_console.print(line, highlight=False)
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(
        False,
        "--version",
        is_eager=True,
        callback=_print_version,
        help="Print tipcast's version and its scientific dependencies' and exit.",
    ),
) -> None:
    """Fingertip co-design and fabrication for the Allegro Hand V4."""


def progress() -> Progress:
    """A rich progress bar (to stderr) for long work."""
    console = Console(stderr=True)
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
        disable=not console.is_terminal,
    )


# ---------------------------------------------------------------- shared fingertip options
PresetOpt = typer.Option(None, "--preset", help="Preset fingertip: stock, flat, sphere, aligned, orth.")
KxOpt = typer.Option(
    None, "--kx", help="Curvature along X_c, the task rolling direction (1/m; 25 = R 40 mm; negative = concave)."
)
KyOpt = typer.Option(None, "--ky", help="Curvature along Y_c, the off-axis direction (1/m).")
AllOpt = typer.Option(False, "--all-presets", help="All five presets (stock, flat, sphere, aligned, orth).")
NameOpt = typer.Option(
    None, "--name", help="Name of a custom (--kx/--ky) design (default kx<kx>_ky<ky>, the name eval and sweep give it)."
)
WidthOpt = typer.Option(None, "--width-mm", help="Envelope width along the tip y axis (mm; default 26.9).")
DepthOpt = typer.Option(
    None, "--depth-mm", help="Envelope depth along the tip x axis, dorsal to palmar (mm; default 21.8)."
)
LengthOpt = typer.Option(
    None, "--length-mm", help="Envelope length along the finger from the mount face (mm; default 23)."
)
SkinOpt = typer.Option(None, "--skin-min-mm", help="Minimum silicone skin thickness over the core (mm; default 2).")
RollOpt = typer.Option(
    None,
    "--rolling-axis",
    help="Tip axis that is X_c, the rolling direction: +z (default, along the finger), -z, +y, -y.",
)
SkinRhoOpt = typer.Option(None, "--skin-density", help="Silicone density (kg/m^3; default 1080, Dragon Skin 30).")
CoreRhoOpt = typer.Option(None, "--core-density", help="Core density (kg/m^3; default 1240, PLA).")


def fingertip_specs(
    preset_name,
    kx,
    ky,
    all_presets,
    name=None,
    width_mm=None,
    depth_mm=None,
    length_mm=None,
    skin_min_mm=None,
    rolling_axis=None,
    skin_density=None,
    core_density=None,
    default_all=False,
):
    """Specs selected by the shared fingertip options (see :func:`fingertips.presets.specs_from_options`)."""
    from fingertips.presets import specs_from_options

    flags = {
        "--width-mm": width_mm,
        "--depth-mm": depth_mm,
        "--length-mm": length_mm,
        "--skin-min-mm": skin_min_mm,
        "--skin-density": skin_density,
        "--core-density": core_density,
    }
    return specs_from_options(preset_name, kx, ky, all_presets, name, flags, rolling_axis, default_all)


# ---------------------------------------------------------------- fingertips (stage 1)
@app.command("fingertip")
def fingertip_cmd(
    out: str = typer.Option(
        ..., "--out", help="Output folder; one sub-folder per design (replaced only if tipcast wrote it)."
    ),
    preset_name: str | None = PresetOpt,
    kx: float | None = KxOpt,
    ky: float | None = KyOpt,
    all_presets: bool = AllOpt,
    name: str | None = NameOpt,
    width_mm: float | None = WidthOpt,
    depth_mm: float | None = DepthOpt,
    length_mm: float | None = LengthOpt,
    skin_min_mm: float | None = SkinOpt,
    rolling_axis: str | None = RollOpt,
    skin_density: float | None = SkinRhoOpt,
    core_density: float | None = CoreRhoOpt,
) -> None:
    """Generate fingertip meshes (outer, skin, core; STL and OBJ in mm) and design.json."""
    from fingertips.design import write_designs

    specs = fingertip_specs(
        preset_name,
        kx,
        ky,
        all_presets,
        name,
        width_mm,
        depth_mm,
        length_mm,
        skin_min_mm,
        rolling_axis,
        skin_density,
        core_density,
    )
    with progress() as bar:
        task = bar.add_task("fingertips", total=len(specs))
        designs = write_designs(specs, out, on_done=lambda _n: bar.advance(task), what="--out")
    for d in designs:
        m, k = d["masses"], d["measured_curvature"]
        parts = (
            f"skin {m['skin'] * 1e3:5.2f} g + core {m['core'] * 1e3:4.2f} g"
            if "core" in m
            else f"{m['total'] * 1e3:5.2f} g (stock)"
        )
        out_console.print(
            f"{d['spec']['name']:>10}  {parts}  measured kx {k['kx']:6.2f}, ky {k['ky']:6.2f} 1/m"
            f"  -> {Path(out) / d['spec']['name']}",
            soft_wrap=True,
        )


@app.command("analyze")
def analyze_cmd(
    preset_name: str | None = PresetOpt,
    kx: float | None = KxOpt,
    ky: float | None = KyOpt,
    all_presets: bool = AllOpt,
    name: str | None = NameOpt,
    obj: str = typer.Option(
        "cylinder", "--object", help="Object: cylinder (axis along Y_c), sphere, cuboid (flat face)."
    ),
    radius_mm: float = typer.Option(
        28.0, "--radius-mm", help="Cylinder or sphere radius (mm; default 28, the paper's can)."
    ),
    load_n: float | None = typer.Option(None, "--load-n", help="Normal load for Hertz contact-patch semi-axes (N)."),
    modulus_mpa: float = typer.Option(
        0.593, "--modulus-mpa", help="Silicone Young's modulus (MPa; default 0.593, Dragon Skin 30)."
    ),
    poisson: float = typer.Option(0.49, "--poisson", help="Silicone Poisson ratio (default 0.49)."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
    sim: bool = typer.Option(
        False,
        "--sim",
        help="Also run the MuJoCo rolling probe on the cylinder and the sphere "
        "(press at --load-n, default 1 N; roll +-20 deg along X_c and Y_c) beside the analysis, and the "
        "perturbation ramps of tipcast perturb on the same probe (the can; contact level: no hand, no policy).",
    ),
    theta_deg: float = typer.Option(20.0, "--theta-deg", help="Roll angle of the --sim probe (deg)."),
    skin: str = typer.Option(
        "rigid",
        "--skin",
        help="Skin model of --sim: rigid (collision hulls, default: the rolling probe and ramps) or flex (the pad "
        "as a MuJoCo flex of --modulus-mpa: contact patch and normal stiffness at 0.5, 1, 2 N against Hertz and "
        "the rigid skin; cast tips only; see docs/skin.md).",
    ),
) -> None:
    """Contact-geometry analysis: K_o, K_f, K, rolling mobility along X_c / Y_c, arc length per turn
    (--sim: the same measured in MuJoCo by a scripted rolling probe)."""
    from fingertips import analysis

    specs = fingertip_specs(preset_name, kx, ky, all_presets, name, default_all=True)
    if skin not in ("rigid", "flex"):
        raise EvalError(f"--skin = {skin!r}; valid: rigid, flex")
    if skin == "flex":
        if not sim:
            raise EvalError("--skin flex needs --sim; valid: --sim --skin flex")
        from eval.sim import flex_probe

        objects = (
            ("cylinder", radius_mm * 1e-3 if obj == "cylinder" else 0.028),
            ("sphere", radius_mm * 1e-3 if obj == "sphere" else 0.025),
        )
        cast = [s for s in specs if s.kind == "cast"]
        with progress() as bar:
            task = bar.add_task("flex press", total=len(cast) * len(objects))
            res = flex_probe.compare(
                cast,
                objects,
                on_done=lambda _r: bar.advance(task),
                modulus=modulus_mpa * 1e6,
                poisson=poisson,
            )
        if as_json:
            from fingertips.common import json_bytes

            sys.stdout.write(json_bytes({"press": res}).decode())
        else:
            sys.stdout.write(flex_probe.markdown(res))
        return
    if sim:
        import math

        from eval.sim import probe

        settings = probe.ProbeSettings(load=1.0 if load_n is None else load_n, theta=math.radians(theta_deg))
        objects = (
            ("cylinder", radius_mm * 1e-3 if obj == "cylinder" else 0.028),
            ("sphere", radius_mm * 1e-3 if obj == "sphere" else 0.025),
        )
        from eval.perturb import contact
        from eval.perturb.api import contact_analysis

        can = radius_mm * 1e-3 if obj == "cylinder" else 0.028
        with progress() as bar:
            task = bar.add_task("rolling probe", total=len(specs) * len(objects))
            res = probe.probe_many(specs, objects, settings, on_done=lambda _r: bar.advance(task))
            ramps_task = bar.add_task("contact-level ramps", total=len(specs) * len(contact.ContactSpec().directions))
            ramps = contact_analysis(specs, can, settings.load, on_done=lambda _r: bar.advance(ramps_task))
        if as_json:
            from fingertips.common import json_bytes

            sys.stdout.write(json_bytes({"rolling": res, "ramps": ramps}).decode())
        else:
            sys.stdout.write(probe.markdown(res))
            sys.stdout.write("\n" + contact.markdown(ramps))
        return
    result = analysis.analyze_many(
        specs,
        analysis.ObjectSurface.named(obj, radius_mm * 1e-3),
        load=load_n,
        modulus=modulus_mpa * 1e6,
        poisson=poisson,
    )
    if as_json:
        from fingertips.common import json_bytes

        sys.stdout.write(json_bytes([r.to_dict() for r in result]).decode())
    else:
        out_console.print(analysis.table(result))


# ---------------------------------------------------------------- molds (stage 2)
@app.command("mold")
def mold_cmd(
    out: str = typer.Option(
        ..., "--out", help="Output folder; one sub-folder per design (replaced only if tipcast wrote it)."
    ),
    preset_name: str | None = PresetOpt,
    kx: float | None = KxOpt,
    ky: float | None = KyOpt,
    all_presets: bool = typer.Option(
        False, "--all-presets", help="The four cast presets (stock is skipped with a note)."
    ),
    name: str | None = NameOpt,
    width_mm: float | None = WidthOpt,
    depth_mm: float | None = DepthOpt,
    length_mm: float | None = LengthOpt,
    skin_min_mm: float | None = SkinOpt,
    rolling_axis: str | None = RollOpt,
    skin_density: float | None = SkinRhoOpt,
    core_density: float | None = CoreRhoOpt,
    clearance_mm: float = typer.Option(
        0.2, "--clearance-mm", help="Printing clearance of pins in sockets and core pins (mm, radial; default 0.2)."
    ),
    wall_mm: float = typer.Option(
        3.0, "--wall-mm", help="Cavity wall around the fingertip envelope and base plate thickness (mm; default 3)."
    ),
    min_wall_mm: float = typer.Option(
        1.2, "--min-wall-mm", help="Thinnest wall the geometric check accepts in any part (mm; default 1.2)."
    ),
    shrinkage: float = typer.Option(
        0.0,
        "--shrinkage",
        help="Linear shrinkage of the silicone to compensate (fraction, 0 to 0.05; default 0, Dragon Skin 30).",
    ),
    bed_mm: str = typer.Option(
        "180", "--bed-mm", help="Print bed size (mm): one number (cube) or three as 'X,Y,Z' (default 180)."
    ),
    waste: float = typer.Option(
        0.10, "--waste", help="Extra silicone mixed beyond the cast, sprue and vents (fraction; default 0.10)."
    ),
    bolt: str = typer.Option("M3", "--bolt", help="Clamping bolts with nut traps: M2, M2.5, M3 (default) or M4."),
) -> None:
    """Casting molds (base, core, two cavity halves; STL in mm), exploded view, fabrication.md, mold.json."""
    import molds

    specs = fingertip_specs(
        preset_name,
        kx,
        ky,
        all_presets,
        name,
        width_mm,
        depth_mm,
        length_mm,
        skin_min_mm,
        rolling_axis,
        skin_density,
        core_density,
    )
    params = molds.params_from_cli(
        clearance_mm=clearance_mm,
        wall_mm=wall_mm,
        min_wall_mm=min_wall_mm,
        shrinkage=shrinkage,
        bed_mm=bed_mm,
        waste=waste,
        bolt_name=bolt,
    )
    cast, _ = molds.mold_specs(specs)
    with progress() as bar:
        task = bar.add_task("molds", total=len(cast))
        records, notes = molds.write_molds(specs, out, params, on_done=lambda _n: bar.advance(task), what="--out")
    for note in notes:
        out_console.print(f"note: {note}")
    for r in records:
        bom = r["bill_of_materials"]
        out_console.print(
            f"{r['spec']['name']:>10}  silicone A {bom['silicone']['part_a_mass'] * 1e3:5.1f} g + B "
            f"{bom['silicone']['part_b_mass'] * 1e3:5.1f} g  PLA {bom['pla']['total_mass'] * 1e3:5.1f} g  "
            f"parting x {r['parting_plane']['x'] * 1e3:5.2f} mm  -> {Path(out) / r['spec']['name']}"
        )


# ---------------------------------------------------------------- hand models (stage 3)
@app.command("hand")
def hand_cmd(
    out: str = typer.Option(
        ...,
        "--out",
        help="Output folder; one self-contained variant folder per fingertip (replaced only if tipcast wrote it).",
    ),
    preset_name: str | None = PresetOpt,
    kx: float | None = KxOpt,
    ky: float | None = KyOpt,
    all_presets: bool = AllOpt,
    name: str | None = NameOpt,
    base: str = typer.Option(
        "builtin",
        "--base",
        help="Base hand: builtin (embedded, default), menagerie (needs "
        "robot_descriptions, online), or a path to an Allegro MJCF (.xml) or URDF (.urdf).",
    ),
    threshold: float = typer.Option(
        0.05, "--coacd-threshold", help="CoACD concavity threshold (-, 0.01..1; smaller = more hulls)."
    ),
    max_hulls: int = typer.Option(-1, "--max-hulls", help="CoACD maximum number of hulls per fingertip (-1 = no cap)."),
    friction: float = typer.Option(
        1.0, "--friction", help="Sliding friction coefficient of the tip collision geoms (-)."
    ),
    cache_dir: str | None = typer.Option(
        None, "--cache-dir", help="CoACD cache folder (default $TIPCAST_CACHE/coacd or ~/.cache/tipcast/coacd)."
    ),
    render: bool = typer.Option(
        False,
        "--render",
        help=(
            "Also write hand.png: the full hand next to close-ups of the index fingertip (designed patch tinted, "
            "profiles with 10 mm scale bars; MuJoCo offscreen, headless)."
        ),
    ),
) -> None:
    """Splice fingertips into Allegro hand models: per variant hand.xml (MJCF), hand.urdf, meshes/ (m),
    manifest.json."""
    from hand_models import CoacdParams, TipContact
    from hand_models.variant import write_variants

    specs = fingertip_specs(preset_name, kx, ky, all_presets, name)
    coacd = CoacdParams(threshold=threshold, max_convex_hull=max_hulls)
    with progress() as bar:
        task = bar.add_task("hand variants", total=len(specs))
        renders: list[dict] = []
        paths = write_variants(
            specs,
            out,
            base=base,
            coacd=coacd,
            contact=TipContact().with_friction(friction),
            cache=cache_dir,
            render=render,
            on_done=lambda _n: bar.advance(task),
            what="--out",
            on_render=renders.append,
        )
    import json

    for p in paths:
        m = json.loads((p / "manifest.json").read_text())
        d = m["decomposition"]
        out_console.print(
            f"{m['variant']:>10}  {d['n_hulls']} hull(s){' (convex: single hull)' if d['convex'] else ''}"
            f"  volume {d['volume_ratio'] * 100:.2f} %  surface dist mean {d['surface_distance_mean'] * 1e3:.3f}"
            f" / max {d['surface_distance_max'] * 1e3:.3f} mm  tip {m['tip_inertial']['mass'] * 1e3:.2f} g"
            f"  -> {p}",
            soft_wrap=True,
        )
    for r in renders:
        out_console.print(
            f"render: {r['path']} ({r['width_px']}x{r['height_px']} px, {r['render_s']:.1f} s)", soft_wrap=True
        )


# ---------------------------------------------------------------- evaluation (stage 4)
AddressOpt = typer.Option(
    None, "--address", help="--executor ray: address of a running Ray cluster, HOST:PORT (default: a local runtime)."
)
VideoWidthOpt = typer.Option(480, "--width-px", help="Video frame width per view (px; default 480).")
VideoHeightOpt = typer.Option(360, "--height-px", help="Video frame height (px; default 360).")
VideoFpsOpt = typer.Option(
    20.0,
    "--fps",
    help=(
        "Video frames per simulated second, played in real time: the control rate (20 Hz) divided by a whole "
        "number (20, 10, 5, ...)."
    ),
)
VideoViewsOpt = typer.Option(
    "pads",
    "--views",
    help=(
        "Camera views, following the hand frame: one or two of pads (the pads through the see-through object, "
        "palm cut away), palm, end, side (e.g. pads,end)."
    ),
)
StripFramesOpt = typer.Option(6, "--strip-frames", help="Frames in each time-lapse strip (1..24).")


@app.command("eval")
def eval_cmd(
    ctx: typer.Context,
    out: str = typer.Option(
        ...,
        "--out",
        help="Output folder: journal.jsonl, report/, videos/ (a report/ is replaced only if tipcast wrote it).",
    ),
    fingertips: str | None = typer.Option(
        None,
        "--fingertips",
        help="Comma-separated fingertips: presets (stock, flat, sphere, aligned, "
        "orth), curvature pairs KX:KY in 1/m (30:5, -10:25; named kx30_ky5), "
        "or tipcast fingertip design folders / design.json (default: the "
        "five presets, none when --hand is given).",
    ),
    hand: list[str] | None = typer.Option(
        None,
        "--hand",
        help="A variant folder written by tipcast hand (any "
        "base), evaluated exactly as written; repeatable. Named <variant>-<base>.",
    ),
    objects: str = typer.Option(
        "cylinder,cuboid,ball",
        "--objects",
        help="Comma-separated objects: cylinder, cuboid, ball, or shape:dims_mm:mass_g[:friction] "
        "(cylinder:56x130:17, box:60x60x120:47, sphere:50:18, mesh:PATH_m:MASS_g).",
    ),
    tilts: str = typer.Option(
        "0,45,90,180",
        "--tilts",
        help=(
            "Comma-separated palm tilts (degrees): the hand rolls about its own z axis, the forearm axis "
            "(0 = palm up, 90 = palm sideways, 180 = palm down)."
        ),
    ),
    episodes: int = typer.Option(10, "--episodes", help="Episodes per (fingertip, object, tilt)."),
    policy: str = typer.Option("builtin", "--policy", help="Policy: builtin, hold, zero, or a .onnx / .npz file."),
    seed: int = typer.Option(
        0,
        "--seed",
        help="Base seed (0..4294967295): draws which candidate grasps each cell plays (a new seed is a new sample) "
        "and seeds each episode from its cell and candidate.",
    ),
    replicates: int = typer.Option(
        1,
        "--replicates",
        help="Independent samples per cell (1..100): replicate r plays the next --episodes distinct grasps; the "
        "report gives the between-replicate spread beside the within-cell CI.",
    ),
    workers: int = typer.Option(2, "--workers", help="Parallel worker processes (or Ray tasks in flight)."),
    resume: bool = typer.Option(
        False, "--resume", help="Continue an interrupted run in --out; finished episodes are kept."
    ),
    cap_s: float = typer.Option(35.0, "--cap-s", help="Episode cap (s; the paper uses 35)."),
    direction: int = typer.Option(1, "--direction", help="Rotation direction about the task axis: 1 or -1."),
    task_axis: str = typer.Option(
        "0,-1,0",
        "--task-axis",
        help=(
            "Task axis in the hand frame (unitless x,y,z; default -y, across the finger row: "
            "palm up, the object's top rolls toward the fingertips; the built-in policy turns about it)."
        ),
    ),
    randomize: bool = typer.Option(
        False, "--randomize", help="Domain randomisation (mass, friction, CoM, PD gains; paper ranges)."
    ),
    no_grasp_cache: bool = typer.Option(
        False, "--no-grasp-cache", help="Use the canonical grasp + seeded noise instead of the cache."
    ),
    cache_candidates: int = typer.Option(
        1000,
        "--cache-candidates",
        help="Start-grasp candidates per object, shared by every fingertip (1..100000); each tip keeps those "
        "stable on it, and every episode starts from a distinct one.",
    ),
    cache_seed: int = typer.Option(
        0, "--cache-seed", help="Seed of the candidate grasps (0..4294967295; the tuner and RL training use 1)."
    ),
    cache_dir: str | None = typer.Option(
        None, "--cache-dir", help="Grasp-cache folder (default $TIPCAST_CACHE/grasps, else ~/.cache/tipcast/grasps)."
    ),
    executor: str = typer.Option(
        "process", "--executor", help="process (local processes) or ray (pip install tipcast[ray])."
    ),
    address: str | None = AddressOpt,
    video: bool = typer.Option(
        False,
        "--video",
        help=(
            "Also render, per fingertip, the episode of the first object and tilt that starts from grasp index "
            "--video-grasp: MP4, time-lapse strip PNG and JSON in OUT/videos/ (headless), strips in the report."
        ),
    ),
    video_grasp: int | None = typer.Option(
        None,
        "--video-grasp",
        help="Candidate grasp the --video episodes start from (the same start on every fingertip; default: the "
        "first candidate every fingertip played).",
    ),
    width_px: int = VideoWidthOpt,
    height_px: int = VideoHeightOpt,
    fps: float = VideoFpsOpt,
    views: str = VideoViewsOpt,
    strip_frames: int = StripFramesOpt,
    save_trajectories: bool = typer.Option(
        False, "--save-trajectories", help="Write per-episode trajectories (npz) to OUT/trajectories."
    ),
) -> None:
    """Fixed-policy fingertip-swap evaluation over fingertips x objects x tilts x episodes, then its report."""
    from eval.commands import EvalOptions

    opts = EvalOptions(**ctx.params)  # every option checked before any work
    with progress() as bar:
        caches = bar.add_task("grasp caches", total=None)
        task = bar.add_task("episodes", total=len(opts.grid.tasks()))

        def start(n_caches: int, n_episodes: int) -> None:
            bar.update(caches, total=n_caches)
            bar.update(task, total=n_episodes)

        lines, _ = opts.run(
            on_start=start, on_cache=lambda _l: bar.advance(caches), on_episode=lambda _r: bar.advance(task)
        )
    for line in lines:
        out_console.print(line)


@app.command("perturb")
def perturb_cmd(
    ctx: typer.Context,
    out: str = typer.Option(
        ..., "--out", help="Output folder: perturb.jsonl, contact.json, report/ (replaced only if tipcast wrote it)."
    ),
    fingertips: str | None = typer.Option(
        None,
        "--fingertips",
        help="Comma-separated fingertips, as tipcast eval takes them: presets, KX:KY pairs (1/m), design folders "
        "(default: the five presets, none when --hand is given).",
    ),
    hand: list[str] | None = typer.Option(
        None, "--hand", help="A variant folder written by tipcast hand, tested exactly as written; repeatable."
    ),
    objects: str = typer.Option("cylinder", "--objects", help="Comma-separated objects, as tipcast eval takes them."),
    tilts: str = typer.Option("0,90,180", "--tilts", help="Comma-separated palm tilts (degrees; 0 = palm up)."),
    grasps: int = typer.Option(
        10,
        "--grasps",
        help="Distinct start grasps per (fingertip, object, tilt), dealt from the shared candidates as tipcast eval "
        "deals its episodes (tips are paired by candidate).",
    ),
    seed: int = typer.Option(0, "--seed", help="Base seed (0..4294967295): which candidates each cell plays."),
    policy: str = typer.Option(
        "builtin-hold",
        "--policy",
        help="Hold policy during ramps and impulses: builtin-hold (the built-in gait's static squeeze, no sweep; "
        "default), builtin, hold, zero, or a .onnx / .npz file.",
    ),
    push_policy: str = typer.Option(
        "builtin", "--push-policy", help="Policy that turns the object under the random pushes (default builtin)."
    ),
    tests: str = typer.Option("ramp,impulse,push", "--tests", help="Comma-separated tests: ramp, impulse, push."),
    directions: str = typer.Option(
        "tangent12,+Z,-Z,+RX,+RY,+RZ",
        "--directions",
        help="Ramp directions in the task's contact frame (X_c rolling direction along the fingers, Y_c the "
        "object's axis, Z_c into the palm): +X -X +Y -Y +Z -Z, tA (A deg from +X_c toward +Y_c), torques +RX -RX "
        "+RY -RY +RZ -RZ; groups tangent8, tangent12, axes, torques, all.",
    ),
    impulse_directions: str = typer.Option(
        "axes", "--impulse-directions", help="Impulse directions (forces only; default axes = +-X, +-Y, +-Z)."
    ),
    rate_n_per_s: float = typer.Option(15.0, "--rate-n-per-s", help="Force ramp rate (N/s)."),
    torque_rate_nm_per_s: float = typer.Option(0.4, "--torque-rate-nm-per-s", help="Torque ramp rate (N m/s)."),
    max_force_n: float = typer.Option(40.0, "--max-force-n", help="Largest ramp force (N)."),
    max_torque_nm: float = typer.Option(1.0, "--max-torque-nm", help="Largest ramp torque (N m)."),
    bound_mm: float = typer.Option(
        10.0, "--bound-mm", help="Displacement bound: a ramp ends when the object's CoM moves this far (mm)."
    ),
    bound_deg: float = typer.Option(20.0, "--bound-deg", help="Rotation bound of the ramps (deg)."),
    slip_speed_mm_per_s: float = typer.Option(
        2.0, "--slip-speed-mm-per-s", help="Slip: the grip's tangential slip speed at the fingertips (mm/s) ..."
    ),
    slip_sustain_s: float = typer.Option(0.1, "--slip-sustain-s", help="... sustained at least this long (s)."),
    hold_s: float = typer.Option(0.5, "--hold-s", help="Hold after the settle, before a ramp or impulse (s)."),
    impulses_n_s: str = typer.Option(
        "0.2,0.4,0.8", "--impulses-n-s", help="Impulse magnitudes (N s; each a 50 ms pulse at 20 Hz)."
    ),
    observe_s: float = typer.Option(1.0, "--observe-s", help="Hold after a pulse before the residual is read (s)."),
    push_n: str = typer.Option("0,1,2,4", "--push-n", help="Random-push magnitudes (N; 0 = unpushed baseline)."),
    push_cap_s: float = typer.Option(10.0, "--push-cap-s", help="Length of a pushed episode (s)."),
    push_prob: float = typer.Option(
        0.25, "--push-prob", help="Probability of a new push every 0.05 s (the paper gives none; HORA's 0.25)."
    ),
    workers: int = typer.Option(2, "--workers", help="Parallel worker processes (or Ray tasks in flight)."),
    executor: str = typer.Option("process", "--executor", help="process or ray."),
    address: str | None = AddressOpt,
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted run in --out."),
    cache_candidates: int = typer.Option(
        1000, "--cache-candidates", help="Start-grasp candidates per object, shared by every fingertip (1..100000)."
    ),
    cache_seed: int = typer.Option(0, "--cache-seed", help="Seed of the candidate grasps (0..4294967295)."),
    cache_dir: str | None = typer.Option(None, "--cache-dir", help="Grasp-cache folder."),
    no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG plots."),
) -> None:
    """Disturbance rejection: controlled wrenches on the held object (ramps, impulses, random pushes) per fingertip
    and push direction in the task's contact frame, paired over start grasps, then its report."""
    from eval.commands import PerturbOptions

    opts = PerturbOptions(**ctx.params)  # every option checked before any work
    pgrid = opts.pgrid
    with progress() as bar:
        caches = bar.add_task("grasp caches", total=None)
        task = bar.add_task("starts", total=len(pgrid.starts()))
        per = max(1, len(pgrid.record_keys(pgrid.starts()[0])))

        def start(n_caches: int, n_starts: int) -> None:
            bar.update(caches, total=n_caches)
            bar.update(task, total=n_starts)

        lines, _ = opts.run(
            on_start=start, on_cache=lambda _l: bar.advance(caches), on_record=lambda _r: bar.advance(task, 1.0 / per)
        )
    for line in lines:
        out_console.print(line)


@app.command("report")
def report_cmd(
    out: str = typer.Argument(
        ..., help="Folder of a `tipcast eval` run (holds journal.jsonl) or a `tipcast perturb` run (perturb.jsonl)."
    ),
    no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG plots."),
    strip_frames: int = typer.Option(
        6, "--strip-frames", help="Frames per time-lapse strip of the rendered episodes (1..24)."
    ),
) -> None:
    """Tables (Markdown, CSV, LaTeX) and PNG plots from a run's journal into OUT/report/ (replaced only if
    tipcast wrote it); when the run has videos (eval --video, tipcast video), time-lapse strips of each and
    side-by-side strips comparing fingertips on the same grasp index in OUT/report/strips/ (no GL needed)."""
    from eval.perturb.api import is_perturb_run

    if is_perturb_run(out):  # a tipcast perturb run: its own report
        from eval.perturb.api import report as perturb_report

        lines, files = perturb_report(out, plots=not no_plots)
        for line in lines:
            out_console.print(line)
        out_console.print(f"report: {Path(out) / 'report'} ({len(files)} files)")
        return
    from eval.api import report

    table, files = report(out, plots=not no_plots, strip_frames=strip_frames)
    out_console.print(table)
    out_console.print(f"report: {Path(out) / 'report'} ({len(files)} files)")


@app.command("sweep")
def sweep_cmd(
    ctx: typer.Context,
    out: str = typer.Option(
        ...,
        "--out",
        help="Output folder: sweep.json, points/<name>/journal.jsonl, study.journal (--search), report/, best/.",
    ),
    kx: str = typer.Option(
        ...,
        "--kx",
        help=(
            "kx range along X_c (1/m): MIN:MAX:N for a grid (one value V = V:V:1), "
            "MIN:MAX with --search; negative = concave."
        ),
    ),
    ky: str = typer.Option(..., "--ky", help="ky range along Y_c (1/m), as --kx."),
    objects: str = typer.Option("cylinder", "--objects", help="Comma-separated objects, as tipcast eval --objects."),
    tilts: str = typer.Option(
        "0,90,180",
        "--tilts",
        help="Comma-separated palm tilts (degrees, about the hand's z axis, the forearm axis; 0 = palm up).",
    ),
    episodes: int = typer.Option(
        4, "--episodes", help="Episodes per (point, object, tilt); with --search the most a point gets."
    ),
    objective: str = typer.Option(
        "sr",
        "--objective",
        help="Maximised: sr, rot, or a weighted sum like sr+0.1*rot over sr, rot, ttt, drift, quality, patch and "
        "the perturbation metrics (each point then also runs tipcast perturb's ramps or pushes it names): "
        "threshold|slip|drop|stiffness_<X|Y|Z|RX|RY|RZ|pY|mY|tA>_<tilt deg> (e.g. slip_Y_90, the Y_c slip force at "
        "90 deg), kept|dropped_<push N>_<tilt deg>.",
    ),
    perturb_grasps: int = typer.Option(
        4, "--perturb-grasps", help="Perturbation terms: start grasps per (object, tilt) (the episodes' first ones)."
    ),
    perturb_rate_n_per_s: float = typer.Option(
        15.0, "--perturb-rate-n-per-s", help="Perturbation terms: force ramp rate (N/s)."
    ),
    perturb_max_force_n: float = typer.Option(
        20.0, "--perturb-max-force-n", help="Perturbation terms: largest ramp force (N)."
    ),
    perturb_max_torque_nm: float = typer.Option(
        0.5, "--perturb-max-torque-nm", help="Perturbation terms: largest ramp torque (N m)."
    ),
    search: bool = typer.Option(
        False,
        "--search",
        help="Adaptive Optuna study instead of a grid (ask-and-tell, JournalStorage OUT/study.journal).",
    ),
    trials: int = typer.Option(16, "--trials", help="--search: points to evaluate (trials, infeasible ones included)."),
    sampler: str = typer.Option("tpe", "--sampler", help="--search: tpe or cmaes."),
    batch: int = typer.Option(2, "--batch", help="--search: points asked and evaluated together."),
    min_episodes: int = typer.Option(
        1, "--min-episodes", help="--search: episodes per cell of the first successive-halving rung."
    ),
    eta: int = typer.Option(
        2, "--eta", help="--search: successive-halving factor (episodes grow and survivors shrink by it)."
    ),
    policy: str = typer.Option("builtin", "--policy", help="Policy: builtin, hold, zero, or a .onnx / .npz file."),
    seed: int = typer.Option(0, "--seed", help="Base seed (episodes and the study's sampler)."),
    cap_s: float = typer.Option(35.0, "--cap-s", help="Episode cap (s)."),
    direction: int = typer.Option(1, "--direction", help="Rotation direction about the task axis: 1 or -1."),
    task_axis: str = typer.Option("0,-1,0", "--task-axis", help="Task axis in the hand frame (x,y,z)."),
    randomize: bool = typer.Option(False, "--randomize", help="Domain randomisation (paper ranges)."),
    cache_candidates: int = typer.Option(8, "--cache-candidates", help="Grasp-cache candidates per (point, object)."),
    cache_dir: str | None = typer.Option(
        None, "--cache-dir", help="Grasp-cache folder (default $TIPCAST_CACHE/grasps)."
    ),
    bed_mm: str = typer.Option(
        "180", "--bed-mm", help="Print bed of the mold feasibility check (mm): one number or X,Y,Z."
    ),
    workers: int = typer.Option(2, "--workers", help="Parallel worker processes (or Ray tasks in flight)."),
    executor: str = typer.Option("process", "--executor", help="process (local processes) or ray."),
    address: str | None = AddressOpt,
    resume: bool = typer.Option(
        False, "--resume", help="Continue the sweep in --out; finished episodes and cached stages are kept."
    ),
    no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG heat maps and prior maps."),
) -> None:
    """Sweep or search the fingertip curvatures (kx, ky): every point through fingertip -> mold feasibility ->
    hand variant -> grasp cache -> episodes; heat maps, prior maps, summary, and the best design in OUT/best/."""
    from rich.progress import TimeRemainingColumn

    from eval.commands import SweepOptions
    from eval.sweep import Hooks

    opts = SweepOptions(**ctx.params)  # every option checked before any work
    console = Console(stderr=True)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
        disable=not console.is_terminal,
    )
    with bar:
        t_pts = bar.add_task("points: fingertip, molds, CoACD", total=0)
        t_trials = bar.add_task("trials", total=trials) if search else None
        t_cache = bar.add_task("grasp caches", total=0)
        t_eps = bar.add_task("episodes", total=0)

        def grow(task, n):
            bar.update(task, total=(bar.tasks[task].total or 0) + n)

        def trial(info):
            bar.advance(t_trials)
            bar.console.print(
                f"trial {info['number']}: {info['name']} {info['state']}"
                + (
                    f" at {info['episodes']} episode(s) per cell, objective {info['value']:.3g}"
                    if info.get("value") is not None
                    else ""
                ),
                highlight=False,
            )

        hooks = Hooks(
            points=lambda n: grow(t_pts, n),
            point=lambda _r: bar.advance(t_pts),
            start=lambda c, e: (grow(t_cache, c), grow(t_eps, e)),
            cache=lambda _l: bar.advance(t_cache),
            episode=lambda _r: bar.advance(t_eps),
            trial=trial if search else None,
        )
        lines, _ = opts.run(hooks)
    for line in lines:
        out_console.print(line, soft_wrap=True, highlight=False)


@app.command("video")
def video_cmd(
    out: str = typer.Argument(
        ..., help="Folder of a `tipcast eval` run (holds journal.jsonl); videos go to OUT/videos/."
    ),
    fingertips: str | None = typer.Option(
        None, "--fingertips", help="Comma-separated fingertips of the run (default: all of them)."
    ),
    obj: str | None = typer.Option(None, "--object", help="Object of the run (default: its first)."),
    tilt: float | None = typer.Option(None, "--tilt", help="Palm tilt of the run (degrees; default: its first)."),
    episode: int | None = typer.Option(
        None, "--episode", help="Episode index to render (default: the one from grasp index --grasp)."
    ),
    grasp: int | None = typer.Option(
        None,
        "--grasp",
        help="Candidate grasp the rendered episodes start from (the same start on every fingertip; default: the "
        "first candidate every rendered fingertip played).",
    ),
    cache_dir: str | None = typer.Option(
        None, "--cache-dir", help="Grasp-cache folder the run used (default $TIPCAST_CACHE/grasps)."
    ),
    width_px: int = VideoWidthOpt,
    height_px: int = VideoHeightOpt,
    fps: float = VideoFpsOpt,
    views: str = VideoViewsOpt,
    strip_frames: int = StripFramesOpt,
) -> None:
    """Render episodes of a finished run again, exactly (same grasp and seed), to MP4 + time-lapse strip PNG +
    JSON (headless), then refresh OUT/report/ so its strips include them."""
    from eval.api import render_run
    from eval.commands import video_settings

    settings = video_settings(width_px, height_px, fps, views, strip_frames)
    with progress() as bar:
        bar.add_task("rendering", total=None)
        lines = render_run(
            out,
            settings,
            fingertips=fingertips,
            obj=obj,
            tilt=tilt,
            episode=episode,
            grasp=grasp,
            cache_dir=cache_dir,
        )
    for line in lines:
        out_console.print(line, soft_wrap=True)


policy_app = typer.Typer(
    help="Fixed rotation policies: tune the built-in pad gait, or train one with PPO.", no_args_is_help=True
)
app.add_typer(policy_app, name="policy")


@policy_app.command("tune")
def policy_tune_cmd(
    ctx: typer.Context,
    seed: int = typer.Option(
        0, "--seed", help="Tuning seed (CMA-ES and episode seeds); 0 reproduces the shipped file's gaits."
    ),
    evals: int | None = typer.Option(
        None, "--evals", help="Candidate evaluations per direction (default: the shipped budget)."
    ),
    workers: int = typer.Option(
        2, "--workers", help="Processes scoring candidates (the result does not depend on it)."
    ),
    out: Path = typer.Option(
        ...,
        "--out",
        help=(
            "Output policy JSON (required; the shipped eval/policies/builtin_gait.json "
            "is package data and never overwritten)."
        ),
    ),
) -> None:
    """Tune the built-in policy with CMA-ES on the stock fingertip (one gait per direction, scored through the
    evaluation's own episode loop on held-out grasp caches) and write the policy JSON."""
    from eval.commands import TuneOptions

    opts = TuneOptions(**ctx.params)  # every option checked before any work
    cfg = opts.config
    with progress() as bar:
        task = bar.add_task("tuning (candidate evaluations)", total=cfg.evals * len(cfg.directions))
        d = opts.run(log=lambda s: bar.console.print(s, highlight=False), tick=lambda: bar.advance(task))
    for rec in d["provenance"]["directions"]:
        out_console.print(
            f"direction {rec['direction']:+d}: {rec['evaluations']} evaluations, selected {rec['selected']}, "
            f"35 s selection turns {rec['selection_turns']}"
        )
    out_console.print(f"policy -> {out}")


WeightOpt = lambda flag, what: typer.Option(None, flag, help=what)  # noqa: E731


@policy_app.command("train")
def policy_train_cmd(
    ctx: typer.Context,
    out: str = typer.Option(
        ..., "--out", help="Run folder: run.json, curves.csv, checkpoint.*, policy.npz, provenance.json."
    ),
    fingertip: str = typer.Option(
        "stock", "--fingertip", help="Fingertip preset trained on (stock, flat, sphere, aligned, orth)."
    ),
    object: str = typer.Option(  # named as the field of TrainOptions
        "cylinder", "--object", help="Object trained on (cylinder, cuboid, ball or a spec string)."
    ),
    gq: bool = typer.Option(
        True, "--gq/--no-gq", help="With (default) or without the paper's grasp-quality reward term."
    ),
    steps: int = typer.Option(
        1_000_000, "--steps", help="Env-step budget, summed over all environments (20 steps = 1 simulated s)."
    ),
    seed: int = typer.Option(0, "--seed", help="Training seed (0..4294967295)."),
    residual: str | None = typer.Option(
        None, "--residual", help="Learn a residual on a base gait: builtin or a pad-gait JSON file."
    ),
    resume: bool = typer.Option(False, "--resume", help="Continue the run in --out (same options; --steps may grow)."),
    workers: int = typer.Option(
        2, "--workers", help="Environment worker processes (0 = environments in this process)."
    ),
    envs_per_worker: int = typer.Option(8, "--envs-per-worker", help="Environments per worker process."),
    cap_s: float = typer.Option(20.0, "--cap-s", help="Training episode cap (s; the paper's 400 steps = 20 s)."),
    action_scale: float = typer.Option(
        0.4, "--action-scale", help="rad per unit action around the cached grasp targets."
    ),
    residual_scale: float = typer.Option(
        0.1, "--residual-scale", help="rad per unit action of the residual (with --residual)."
    ),
    alpha_par: float | None = WeightOpt("--alpha-par", "Task reward weight on max(0, w.n)^2 (s^2/rad^2; default 1)."),
    alpha_perp: float | None = WeightOpt(
        "--alpha-perp", "Off-axis rotation penalty on |w_perp|^2 (s^2/rad^2; default 0.3)."
    ),
    beta_gq: float | None = WeightOpt("--beta-gq", "Grasp-quality term weight beta_gq (default 10)."),
    lambda_vel: float | None = WeightOpt("--lambda-vel", "Object velocity penalty on |v|^2 (s^2/m^2; default 1)."),
    lambda_pose: float | None = WeightOpt("--lambda-pose", "Pose penalty on |q - q_cache|^2 (1/rad^2; default 0.3)."),
    lambda_tau: float | None = WeightOpt("--lambda-tau", "Torque penalty on |tau|^2 (1/(N m)^2; default 0.1)."),
    lambda_work: float | None = WeightOpt("--lambda-work", "Mechanical work penalty (1/J; default 1)."),
    drop_penalty: float | None = WeightOpt("--drop-penalty", "Penalty at a drop (not in the paper; default 0)."),
) -> None:
    """Train a fixed rotation policy with PPO (skrl, JAX, CPU) on the Gymnasium environment over the
    evaluation's own episode loop, with or without the paper's grasp-quality prior; export it for tipcast eval."""
    from rich.progress import TimeRemainingColumn

    from eval.commands import TrainOptions

    opts = TrainOptions(**ctx.params)  # every option checked before any work
    cfg = opts.config
    console = Console(stderr=True)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        TextColumn("{task.fields[note]}"),
        console=console,
        disable=not console.is_terminal,
    )
    with bar:
        task = bar.add_task("env steps", total=cfg.steps, note="")

        def tick(done: int, total: int, row) -> None:
            note = (
                ""
                if row is None
                else (f"return {row['return_mean']:.1f}  turns {row['turns_mean']:.2f}  stage {int(row['stage'])}")
            )
            bar.update(task, completed=done, total=total, note=note)

        res = opts.run(on_progress=tick, log=lambda s: bar.console.print(s, highlight=False))
    last = res.last
    out_console.print(
        f"trained {res.steps} env steps ({res.steps / 20 / 3600:.2f} simulated h) in "
        f"{res.timing['train_s']:.0f} s; PPO updates "
        f"{100 * res.timing['update_s'] / max(res.timing['train_s'], 1e-9):.0f} % "
        f"of the time; last update: return {last.get('return_mean', float('nan')):.2f}, "
        f"turns {last.get('turns_mean', float('nan')):.2f}, success {last.get('success_rate', float('nan')):.2f}"
    )
    out_console.print(f"curves -> {res.out / 'curves.csv'}")
    out_console.print(f"policy -> {res.policy}  (tipcast eval --policy {res.policy} --out EVAL_DIR)")


@policy_app.command("study")
def policy_study_cmd(
    ctx: typer.Context,
    out: str = typer.Option(..., "--out", help="Study folder: runs/, eval/, summary/ (resumable)."),
    steps: int = typer.Option(
        100_000,
        "--steps",
        help="Env steps per training run (each arm x seed; 1e5 = 1.39 simulated h, about 9 min on 2 idle cores).",
    ),
    seeds: str = typer.Option("0,1,2", "--seeds", help="Comma-separated training seeds."),
    residual: str = typer.Option(
        "builtin", "--residual", help="Residual base gait (builtin or a pad-gait JSON), or none (from scratch)."
    ),
    workers: int = typer.Option(2, "--workers", help="Environment / evaluation worker processes."),
    fingertips: str = typer.Option(
        "stock,flat,sphere,aligned,orth", "--fingertips", help="Fingertips of the swap evaluation."
    ),
    tilts: str = typer.Option(
        "0,45,90,180",
        "--tilts",
        help="Palm tilts of the swap evaluation (deg, about the hand's z axis, the forearm axis; 0 = palm up).",
    ),
    episodes: int = typer.Option(10, "--episodes", help="Evaluation episodes per fingertip, tilt and policy."),
    skip_eval: bool = typer.Option(False, "--skip-eval", help="Train only (the summary then has curves only)."),
    executor: str = typer.Option("process", "--executor", help="Swap evaluation on process (local) or ray."),
    address: str | None = AddressOpt,
) -> None:
    """The paper's vanilla-vs-GQ comparison at this machine's scale: train both rewards for every seed on the
    stock tip, swap-evaluate every policy zero-shot on the fingertips (cylinder), summarise with CIs."""
    from eval.commands import StudyOptions

    opts = StudyOptions(**ctx.params)  # every option checked before any training starts
    path = opts.run(log=lambda s_: out_console.print(s_, highlight=False))
    out_console.print(f"summary -> {path}")


# ---------------------------------------------------------------- demo
@app.command("demo")
def demo_cmd(
    out: str = typer.Argument(
        ...,
        help=(
            "Output folder for the whole pipeline on embedded defaults "
            "(its stage folders are replaced only if a demo wrote them)."
        ),
    ),
    quick: bool = typer.Option(False, "--quick", help="Smallest settings (for smoke tests)."),
) -> None:
    """Run the whole pipeline on the embedded defaults: fingertips -> molds -> hand variants -> evaluation -> report."""
    from eval.demo import run_demo

    with progress() as bar:
        summary = run_demo(out, quick=quick, progress=bar)
    for line in summary:
        out_console.print(line)


def _interrupt(signum, frame) -> None:
    raise Interrupted()


def flag(name: str) -> str:
    """The one convention from an option's field name to what the user typed: ``cache_seed`` is ``--cache-seed``
    (every command's parameters are named as its options object's fields, eval.commands); an upper-case name is
    a positional argument (``OUT``)."""
    return name if name.isupper() else "--" + name.replace("_", "-")


def _flagged(exc: BaseException) -> str:
    """The message of a user error with its option places (eval.errors.opt) spelled as flags."""
    from eval.errors import render

    raw = exc.args[0] if isinstance(exc, EvalError) and exc.args and isinstance(exc.args[0], str) else str(exc)
    return render(raw, flag)


def _one_line(exc: BaseException | str) -> str:
    return " ".join(str(exc).splitlines())


def main(argv: list[str] | None = None) -> None:
    """Entry point: one-line errors and exit 2 for bad input, no traceback; SIGINT: ``tipcast: aborted``, 130."""
    command = typer.main.get_command(app)
    import threading

    previous = signal.getsignal(signal.SIGINT)
    own = previous is signal.default_int_handler and threading.current_thread() is threading.main_thread()
    if own:  # not when SIGINT is ignored (background jobs) or off the main thread
        signal.signal(signal.SIGINT, _interrupt)
    from fingertips.common.versions import unsupported

    try:
        problem = unsupported()  # a dependency outside the tested range: one line, before any command runs
        if problem:
            raise EnvironmentProblem(problem)
        rv = command.main(args=argv, prog_name="tipcast", standalone_mode=False)
    except (EnvironmentProblem, *USER_ERRORS) as exc:
        print(f"tipcast: error: {_one_line(_flagged(exc))}", file=sys.stderr)
        sys.exit(2)
    except _clickx.NoArgsIsHelpError as exc:
        print(exc.ctx.get_help() if exc.ctx else str(exc))
        sys.exit(0)
    except _clickx.ClickException as exc:
        msg = exc.format_message().replace("\n", " ")
        print(f"tipcast: error: {msg}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except (typer.Abort, KeyboardInterrupt, Interrupted):
        print("tipcast: aborted", file=sys.stderr)
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except OSError as exc:  # the machine, not the input (a disk filled up while writing): one line, exit 1
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"tipcast: error: {exc.strerror or _one_line(exc)}{where}", file=sys.stderr)
        sys.exit(1)
    finally:
        if own:
            signal.signal(signal.SIGINT, previous)
    if rv == 130:  # typer's own answer to a KeyboardInterrupt raised inside a command
        print("tipcast: aborted", file=sys.stderr)
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":
    main()

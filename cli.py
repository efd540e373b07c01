"""tipcast command line: parse, call one package, print. Console command: ``tipcast``.

Units: curvature flags are in 1/m (SI); length flags say their unit in their name (``--width-mm``).
Every user error is one line on stderr and exit code 2.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from eval import EvalError
from fingertips import FingertipError
from hand_models import HandModelError
from molds import MoldError

USER_ERRORS = (FingertipError, MoldError, HandModelError, EvalError)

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


def progress() -> Progress:
    """A rich progress bar (to stderr) for long work."""
    console = Console(stderr=True)
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=console, transient=False, disable=not console.is_terminal)


# ---------------------------------------------------------------- shared fingertip options
PresetOpt = typer.Option(None, "--preset", help="Preset fingertip: stock, flat, sphere, aligned, orth.")
KxOpt = typer.Option(None, "--kx", help="Curvature along X_c, the task rolling direction (1/m; 25 = R 40 mm; negative = concave).")
KyOpt = typer.Option(None, "--ky", help="Curvature along Y_c, the off-axis direction (1/m).")
AllOpt = typer.Option(False, "--all-presets", help="All five presets (stock, flat, sphere, aligned, orth).")
NameOpt = typer.Option(None, "--name", help="Name of a custom (--kx/--ky) design (default k<kx>_<ky>).")
WidthOpt = typer.Option(None, "--width-mm", help="Envelope width along the tip y axis (mm; default 26.9).")
DepthOpt = typer.Option(None, "--depth-mm", help="Envelope depth along the tip x axis, dorsal to palmar (mm; default 21.8).")
LengthOpt = typer.Option(None, "--length-mm", help="Envelope length along the finger from the mount face (mm; default 23).")
SkinOpt = typer.Option(None, "--skin-min-mm", help="Minimum silicone skin thickness over the core (mm; default 2).")
RollOpt = typer.Option(None, "--rolling-axis", help="Tip axis that is X_c, the rolling direction: +y (default), -y, +z, -z.")
SkinRhoOpt = typer.Option(None, "--skin-density", help="Silicone density (kg/m^3; default 1080, Dragon Skin 30).")
CoreRhoOpt = typer.Option(None, "--core-density", help="Core density (kg/m^3; default 1240, PLA).")


def fingertip_specs(preset_name, kx, ky, all_presets, name=None, width_mm=None, depth_mm=None, length_mm=None,
                    skin_min_mm=None, rolling_axis=None, skin_density=None, core_density=None, default_all=False):
    """Specs selected by the shared fingertip options (raises FingertipError on bad input)."""
    import fingertips as ft
    from fingertips.spec import ContactMapping

    over = {}
    for key, val, scale in (("width", width_mm, 1e-3), ("depth", depth_mm, 1e-3), ("length", length_mm, 1e-3),
                            ("skin_min", skin_min_mm, 1e-3), ("skin_density", skin_density, 1.0),
                            ("core_density", core_density, 1.0)):
        if val is not None:
            over[key] = val * scale
    if rolling_axis is not None:
        other = {"+y": "+z", "-y": "-z", "+z": "-y", "-z": "+y", "y": "+z", "z": "-y"}.get(rolling_axis)
        if other is None:
            raise ft.FingertipError(f"rolling_axis = {rolling_axis!r} is not supported; valid: +y, -y, +z, -z")
        over["mapping"] = ContactMapping(rolling_axis=rolling_axis, offaxis_axis=other)
    chosen = sum([preset_name is not None, kx is not None or ky is not None, bool(all_presets)])
    if chosen > 1:
        raise ft.FingertipError("give one of --preset, --kx/--ky, --all-presets")
    if chosen == 0:
        if not default_all:
            raise ft.FingertipError("no fingertip chosen; give --preset NAME, --kx K --ky K, or --all-presets")
        all_presets = True
    if all_presets:
        return ft.all_presets(**over)
    if preset_name is not None:
        return [ft.preset(preset_name, **over)]
    return [ft.custom(kx if kx is not None else 0.0, ky if ky is not None else 0.0, name=name, **over)]


# ---------------------------------------------------------------- fingertips (stage 1)
@app.command("fingertip")
def fingertip_cmd(
    out: Path = typer.Option(..., "--out", help="Output folder; one sub-folder per design."),
    preset_name: Optional[str] = PresetOpt, kx: Optional[float] = KxOpt, ky: Optional[float] = KyOpt,
    all_presets: bool = AllOpt, name: Optional[str] = NameOpt, width_mm: Optional[float] = WidthOpt,
    depth_mm: Optional[float] = DepthOpt, length_mm: Optional[float] = LengthOpt,
    skin_min_mm: Optional[float] = SkinOpt, rolling_axis: Optional[str] = RollOpt,
    skin_density: Optional[float] = SkinRhoOpt, core_density: Optional[float] = CoreRhoOpt,
) -> None:
    """Generate fingertip meshes (outer, skin, core; STL and OBJ in mm) and design.json."""
    from fingertips.design import write_designs

    specs = fingertip_specs(preset_name, kx, ky, all_presets, name, width_mm, depth_mm, length_mm, skin_min_mm,
                            rolling_axis, skin_density, core_density)
    with progress() as bar:
        task = bar.add_task("fingertips", total=len(specs))
        designs = write_designs(specs, out, on_done=lambda _n: bar.advance(task))
    for d in designs:
        m, k = d["masses"], d["measured_curvature"]
        parts = f"skin {m['skin'] * 1e3:5.2f} g + core {m['core'] * 1e3:4.2f} g" if "core" in m else f"{m['total'] * 1e3:5.2f} g (stock)"
        out_console.print(f"{d['spec']['name']:>10}  {parts}  measured kx {k['kx']:6.2f}, ky {k['ky']:6.2f} 1/m"
                          f"  -> {out / d['spec']['name']}", soft_wrap=True)


@app.command("analyze")
def analyze_cmd(
    preset_name: Optional[str] = PresetOpt, kx: Optional[float] = KxOpt, ky: Optional[float] = KyOpt,
    all_presets: bool = AllOpt, name: Optional[str] = NameOpt,
    obj: str = typer.Option("cylinder", "--object", help="Object: cylinder (axis along Y_c), sphere, cuboid (flat face)."),
    radius_mm: float = typer.Option(28.0, "--radius-mm", help="Cylinder or sphere radius (mm; default 28, the paper's can)."),
    load_n: Optional[float] = typer.Option(None, "--load-n", help="Normal load for Hertz contact-patch semi-axes (N)."),
    modulus_mpa: float = typer.Option(0.593, "--modulus-mpa", help="Silicone Young's modulus (MPa; default 0.593, Dragon Skin 30)."),
    poisson: float = typer.Option(0.49, "--poisson", help="Silicone Poisson ratio (default 0.49)."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
) -> None:
    """Contact-geometry analysis: K_o, K_f, K, rolling mobility along X_c / Y_c, arc length per turn."""
    from fingertips import analysis

    specs = fingertip_specs(preset_name, kx, ky, all_presets, name, default_all=True)
    result = analysis.analyze_many(specs, analysis.ObjectSurface.named(obj, radius_mm * 1e-3),
                                   load=load_n, modulus=modulus_mpa * 1e6, poisson=poisson)
    if as_json:
        from fingertips.outputs import json_bytes
        sys.stdout.write(json_bytes([r.to_dict() for r in result]).decode())
    else:
        out_console.print(analysis.table(result))


# ---------------------------------------------------------------- molds (stage 2)

# ---------------------------------------------------------------- hand models (stage 3)

# ---------------------------------------------------------------- evaluation (stage 4)

# ---------------------------------------------------------------- demo
@app.command("demo")
def demo_cmd(out: Path = typer.Argument(..., help="Output folder for the whole pipeline on embedded defaults."),
             quick: bool = typer.Option(False, "--quick", help="Smallest settings (for smoke tests).")) -> None:
    """Run the whole pipeline on the embedded defaults: fingertips -> molds -> hand variants -> evaluation -> report."""
    from eval.demo import run_demo

    with progress() as bar:
        summary = run_demo(out, quick=quick, progress=bar)
    for line in summary:
        out_console.print(line)


def main(argv: Optional[List[str]] = None) -> None:
    """Entry point: one-line errors and exit 2 for bad input, no traceback."""
    command = typer.main.get_command(app)
    try:
        rv = command.main(args=argv, prog_name="tipcast", standalone_mode=False)
    except USER_ERRORS as exc:
        print(f"tipcast: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except _clickx.NoArgsIsHelpError as exc:
        print(exc.ctx.get_help() if exc.ctx else str(exc))
        sys.exit(0)
    except _clickx.ClickException as exc:
        msg = exc.format_message().replace("\n", " ")
        print(f"tipcast: error: {msg}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except (_clickx.Abort, KeyboardInterrupt):
        print("tipcast: aborted", file=sys.stderr)
        sys.exit(130)
    except getattr(_clickx, 'Exit', typer.Exit) as exc:
        sys.exit(exc.exit_code)
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":
    main()

"""The five preset fingertips. The four cast presets share envelope, length, mount and core and
differ only in the curvature pair (R = 40 mm, kappa = 25 1/m, as in the paper)."""

from __future__ import annotations

import math

from .errors import FingertipError
from .spec import ContactMapping, FingertipSpec

KAPPA_PAPER = 25.0  # 1/m, R = 40 mm

_PAIRS = {
    "flat": (0.0, 0.0),
    "sphere": (KAPPA_PAPER, KAPPA_PAPER),
    "aligned": (KAPPA_PAPER, 0.0),
    "orth": (0.0, KAPPA_PAPER),
}
PRESET_NAMES = ("stock", "flat", "sphere", "aligned", "orth")
CAST_PRESETS = ("flat", "sphere", "aligned", "orth")


def preset(name: str, **overrides) -> FingertipSpec:
    """The preset ``name`` (stock, flat, sphere, aligned, orth), with optional field overrides."""
    if name == "stock":
        r = overrides.pop("stock_radius", 0.012)
        return FingertipSpec(name="stock", kind="stock", kx=1.0 / r, ky=1.0 / r, stock_radius=r, **overrides)
    if name not in _PAIRS:
        raise FingertipError(f"preset = {name!r} is not known; valid: {', '.join(PRESET_NAMES)}")
    kx, ky = _PAIRS[name]
    return FingertipSpec(name=name, kx=kx, ky=ky, **overrides)


def all_presets(**overrides) -> list[FingertipSpec]:
    """All five presets in the canonical order (stock first)."""
    return [preset(n, **dict(overrides)) for n in PRESET_NAMES]


def custom(kx: float, ky: float, name: str | None = None, **overrides) -> FingertipSpec:
    """A cast fingertip with curvatures ``kx``, ``ky`` (1/m) on the shared preset envelope, named
    :func:`pair_name` unless ``name`` is given."""
    if name is None:
        name = pair_name(kx, ky)
    return FingertipSpec(name=name, kx=kx, ky=ky, **overrides)


def pair_name(kx: float, ky: float) -> str:
    """The one name of a custom curvature pair (1/m) in every command (``tipcast fingertip``, ``mold``,
    ``hand``, ``eval``, ``sweep``): ``kx30_ky5``, ``kx-10_ky25``, ``kx12.5_ky0``."""

    def tag(v) -> str:
        try:
            s = f"{float(v):.6g}"
        except (TypeError, ValueError):
            return "nan"
        return "0" if s in ("-0", "+0") else s

    return f"kx{tag(kx)}_ky{tag(ky)}"


#: Envelope and material flags of the CLI: flag -> (spec field, scale to SI, lowest, highest, unit); the
#: range is checked in the flag's own unit (mm, kg/m^3) before conversion. The envelope flags shape cast tips
#: only (``cast_only``); the stock tip is the Allegro's own and has a fixed shape.
FLAGS = {
    "--width-mm": ("width", 1e-3, 8.0, 80.0, "mm"),
    "--depth-mm": ("depth", 1e-3, 8.0, 80.0, "mm"),
    "--length-mm": ("length", 1e-3, 8.0, 100.0, "mm"),
    "--skin-min-mm": ("skin_min", 1e-3, 0.8, 10.0, "mm"),
    "--skin-density": ("skin_density", 1.0, 100.0, 20000.0, "kg/m^3"),
    "--core-density": ("core_density", 1.0, 100.0, 20000.0, "kg/m^3"),
}
CAST_ONLY = ("--width-mm", "--depth-mm", "--length-mm", "--skin-min-mm")


def specs_from_options(
    preset_name: str | None = None,
    kx: float | None = None,
    ky: float | None = None,
    all_presets_: bool = False,
    name: str | None = None,
    flags: dict | None = None,
    rolling_axis: str | None = None,
    default_all: bool = False,
) -> list[FingertipSpec]:
    """The specs chosen by the CLI's fingertip options (curvatures in 1/m; ``flags`` maps the flags of
    :data:`FLAGS` to values in their own units, None = default). Raises FingertipError (or
    :class:`fingertips.common.PathError` for ``--name``), naming the flag, the value and the valid range."""
    from .common import check_name

    over = {}
    for flag, value in (flags or {}).items():
        if value is None:
            continue
        field, scale, lo, hi, unit = FLAGS[flag]
        v = float(value)
        if not math.isfinite(v):
            raise FingertipError(f"{flag} = {value} is not a finite number; valid: {lo:g} to {hi:g} {unit}")
        if not lo <= v <= hi:
            raise FingertipError(f"{flag} = {v:g} {unit} is out of range; valid: {lo:g} to {hi:g} {unit}")
        over[field] = v * scale
    for flag, value in (("--kx", kx), ("--ky", ky)):
        if value is not None and not math.isfinite(value):
            raise FingertipError(
                f"{flag} = {value} is not a finite number; valid: a curvature in 1/m (e.g. 25 = R 40 mm)"
            )
    if rolling_axis is not None:
        try:
            over["mapping"] = ContactMapping.for_rolling_axis(str(rolling_axis))
        except FingertipError:
            raise FingertipError(f"--rolling-axis = {rolling_axis!r} is not supported; valid: +z, -z, +y, -y") from None
    chosen = sum([preset_name is not None, kx is not None or ky is not None, bool(all_presets_)])
    if chosen > 1:
        raise FingertipError("give one of --preset, --kx/--ky, --all-presets")
    if chosen == 0:
        if not default_all:
            raise FingertipError("no fingertip chosen; give --preset NAME, --kx K --ky K, or --all-presets")
        all_presets_ = True
    if name is not None:
        if kx is None and ky is None:
            raise FingertipError(
                f"--name = {name!r} names a custom design only; valid: with --kx/--ky (presets keep their names)"
            )
        check_name(name, "--name")
    if preset_name == "stock":
        used = [f for f in CAST_ONLY if (flags or {}).get(f) is not None]
        if used:
            raise FingertipError(
                f"{used[0]} does not apply to --preset stock (the Allegro's own tip has a fixed "
                "shape); valid: a cast preset (flat, sphere, aligned, orth) or --kx/--ky"
            )
    given = [f"{flag} = {value:g} {FLAGS[flag][4]}" for flag, value in (flags or {}).items() if value is not None]
    try:
        if all_presets_:
            return all_presets(**over)
        if preset_name is not None:
            return [preset(preset_name, **over)]
        return [custom(kx if kx is not None else 0.0, ky if ky is not None else 0.0, name=name, **over)]
    except FingertipError as exc:
        if not given:
            raise
        raise FingertipError(f"{exc} (with {', '.join(given)})") from None

"""The five preset fingertips. The four cast presets share envelope, length, mount and core and
differ only in the curvature pair (R = 40 mm, kappa = 25 1/m, as in the paper)."""
from __future__ import annotations

from .errors import FingertipError
from .spec import FingertipSpec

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
    """A cast fingertip with curvatures ``kx``, ``ky`` (1/m) on the shared preset envelope."""
    if name is None:
        name = f"k{_tag(kx)}_{_tag(ky)}"
    return FingertipSpec(name=name, kx=kx, ky=ky, **overrides)


def _tag(k: float) -> str:
    try:
        s = f"{float(k):g}"
    except (TypeError, ValueError):
        return "nan"
    return s.replace("-", "m").replace(".", "p")

"""Parsers of the evaluation's comma-separated CLI-style options (lists, tilts in degrees, axes in the hand
frame). Each raises EvalError naming its flag, the value and the valid form; nothing is dropped silently."""

from __future__ import annotations

import math

from ..errors import EvalError, opt


def parse_list(text: str, what: str) -> list[str]:
    """Split a comma-separated CLI value (spaces around items ignored); raises EvalError naming option ``what``
    (:func:`eval.errors.opt`) when it is empty or has an empty item (``a,,b``, ``0,``): nothing is dropped silently."""
    items = [s.strip() for s in str(text).split(",")]
    if not any(items):
        raise EvalError(f"{opt(what)} = {str(text)!r} is empty; valid: comma-separated items like a,b")
    if not all(items):
        raise EvalError(
            f"{opt(what)} = {str(text)!r} has an empty item; valid: comma-separated items like a,b "
            "(no empty item, no trailing comma)"
        )
    return items


def parse_tilts(text: str) -> tuple[float, ...]:
    """Tilts in degrees from ``"0,45,90,180"``."""
    out = []
    for s in parse_list(text, "tilts"):
        try:
            out.append(float(s))
        except ValueError:
            raise EvalError(
                f"{opt('tilts')}: tilt = {s!r} is not a number of degrees; valid: numbers in [-360, 360]"
            ) from None
    return tuple(out)


def parse_axis(text: str, what: str = "task_axis") -> tuple[float, float, float]:
    """Three finite numbers, not all zero, from ``"x,y,z"`` (a direction in the hand frame, unitless)."""
    valid = "three finite numbers, not all zero, like 0,-1,0 (hand frame)"
    parts = parse_list(text, what)
    try:
        axis = tuple(float(v) for v in parts)
    except ValueError:
        raise EvalError(f"{opt(what)} = {text!r} is not numbers; valid: {valid}") from None
    if len(axis) != 3 or not all(math.isfinite(v) for v in axis) or not any(axis):
        raise EvalError(f"{opt(what)} = {text!r}; valid: {valid}")
    if not 0.0 < sum(v * v for v in axis) < math.inf:
        raise EvalError(
            f"{opt(what)} = {text!r} cannot be normalised (its squared length over- or underflows); valid: {valid}"
        )
    return axis

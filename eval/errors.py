"""The one error type of the ``eval`` package, and the checks of plain option values that raise it.

An error about an option names it by its **field name** wrapped by :func:`opt` (``opt("cache_seed")``); the
library never knows how a caller spells it. ``str(error)`` shows the bare field name (``cache_seed = -1; ...``);
cli.py shows the flag the user typed (``--cache-seed = -1; ...``) by its one convention (:func:`render`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

#: The most a seed may be (seeds are 32-bit: numpy's SeedSequence entropy and MuJoCo-free RNG streams).
SEED_MAX = 2**32 - 1

_OPEN, _CLOSE = "\u27e6", "\u27e7"
_FIELD = re.compile(f"{_OPEN}([A-Za-z_][A-Za-z0-9_]*){_CLOSE}")


def opt(name: str) -> str:
    """The place of option field ``name`` in an error message (rendered by :func:`render`); a place already
    (``opt(opt(x)) == opt(x)``), so helpers may take either."""
    return name if name.startswith(_OPEN) else f"{_OPEN}{name}{_CLOSE}"


def render(text: str, name: Callable[[str], str] = str) -> str:
    """``text`` with every :func:`opt` place replaced by ``name(field)`` (default: the bare field name)."""
    return _FIELD.sub(lambda m: name(m.group(1)), text)


class EvalError(ValueError):
    """Invalid evaluation request; one-line message, exit 2 in the CLI. ``args[0]`` keeps the :func:`opt`
    places (cli.py renders them as flags); ``str()`` shows the field names."""

    def __str__(self) -> str:
        return render(super().__str__())


def check_seed(value, name: str = "seed") -> int:
    """The one check of a seed: an integer 0..:data:`SEED_MAX`; raises EvalError naming option ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= SEED_MAX:
        raise EvalError(f"{opt(name)} = {value!r}; valid: 0..{SEED_MAX} (a 32-bit seed)")
    return value


def check_int(value, name: str, low: int, high: int, unit: str = "") -> int:
    """An integer ``low..high``; raises EvalError naming ``name`` (an option: pass ``opt(field)``; ``unit`` is
    said in the range)."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise EvalError(f"{name} = {value!r}; valid: {low}..{high}{' ' + unit if unit else ''}")
    return value


def check_number(
    value, name: str, low: float = 0.0, high: float = math.inf, low_open: bool = False, unit: str = ""
) -> float:
    """A finite number with ``low <= value <= high`` (``low < value`` when ``low_open``); raises EvalError naming
    ``name`` (an option: pass ``opt(field)``) with the valid range (in ``unit``)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        lo = f"> {low:g}" if low_open else f">= {low:g}"
        hi = "" if high == math.inf else f" and <= {high:g}"
        raise EvalError(f"{name} = {value!r}; valid: a finite number {lo}{hi}{' ' + unit if unit else ''}")
    return value

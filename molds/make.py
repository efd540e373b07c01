"""Build a mold set and run every check on it, adding vents where air would be trapped."""

from __future__ import annotations

import functools

import fingertips as ft

from .assembly import MoldSet, build_mold
from .checks import TrappedAirError, run_checks
from .errors import MoldError
from .params import MoldParams

MAX_VENT_ROUNDS = 4


@functools.lru_cache(maxsize=32)
def make_mold(spec: ft.FingertipSpec, params: MoldParams | None = None) -> MoldSet:
    """A checked mold set for ``spec`` (tip frame, m). If the pour test finds a pocket, a vent is
    added at its top and the set rebuilt (up to MAX_VENT_ROUNDS times); MoldError otherwise.
    Cached per (spec, params); ``make_mold.__wrapped__`` builds afresh."""
    params = params or MoldParams()
    extra: tuple[tuple[float, float], ...] = ()
    for _ in range(MAX_VENT_ROUNDS + 1):
        ms = build_mold(spec, params, extra)
        try:
            run_checks(ms)
            return ms
        except TrappedAirError as exc:
            new = tuple((x, y) for x, y, _z in exc.pockets)
            if not new or set(new) <= set(extra):
                raise
            extra = extra + tuple(p for p in new if p not in extra)
    raise MoldError(f"air would still be trapped in {spec.name!r} after {MAX_VENT_ROUNDS} rounds of vents")

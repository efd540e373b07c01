"""Stage 2 of tipcast: reusable silicone-casting mold sets for cast fingertips.

Public API (SI units; geometry in the Allegro tip frame, casting orientation mount face down, +z up):

- :class:`MoldParams` (clearance, wall, min wall, shrinkage, bed, waste, bolt) and :func:`bolt`
- :func:`build_mold` -> :class:`MoldSet` (base, core, cavity_a, cavity_b solids) and :func:`run_checks`
- :func:`make_mold` (build + checks, one call), :func:`write_mold` / :func:`write_molds` (files)
"""

from .assembly import PART_NAMES, MoldSet, build_mold
from .checks import TrappedAirError, run_checks
from .errors import MoldError
from .make import make_mold
from .params import BOLTS, BoltSpec, MoldParams, bolt, params_from_cli
from .write import mold_specs, write_mold, write_molds

__all__ = [
    "BOLTS",
    "BoltSpec",
    "MoldError",
    "MoldParams",
    "MoldSet",
    "PART_NAMES",
    "TrappedAirError",
    "bolt",
    "build_mold",
    "make_mold",
    "mold_specs",
    "params_from_cli",
    "run_checks",
    "write_mold",
    "write_molds",
]

"""Stage 2 of tipcast: reusable silicone-casting mold sets for cast fingertips.

Public API (SI units; geometry in the Allegro tip frame, casting orientation mount face down, +z up):

- :class:`MoldParams` (clearance, wall, min wall, shrinkage, bed, waste, bolt) and :func:`bolt`
- :func:`build_mold` -> :class:`MoldSet` (base, core, cavity_a, cavity_b solids) and :func:`run_checks`
- :func:`make_mold` (build + checks, one call), :func:`write_mold` / :func:`write_molds` (files)
"""


class MoldError(ValueError):
    """Invalid mold request; one-line message, exit 2 in the CLI."""


from .params import BOLTS, BoltSpec, MoldParams, bolt, params_from_cli  # noqa: E402
from .assembly import PART_NAMES, MoldSet, build_mold  # noqa: E402
from .checks import TrappedAirError, run_checks  # noqa: E402
from .make import make_mold  # noqa: E402
from .write import mold_specs, write_mold, write_molds  # noqa: E402

__all__ = ["BOLTS", "BoltSpec", "MoldError", "MoldParams", "MoldSet", "PART_NAMES", "TrappedAirError", "bolt",
           "build_mold", "make_mold", "mold_specs", "params_from_cli", "run_checks", "write_mold", "write_molds"]

"""Stage 1 of tipcast: parametric (kx, ky) fingertips for the Allegro Hand.

Public API (all SI: m, 1/m, kg; geometry in the Allegro tip frame, see :mod:`fingertips.frames`):

- :class:`FingertipSpec` and :func:`preset` / :func:`custom` / :func:`all_presets`
- :func:`build` -> :class:`FingertipSolid` (outer, skin, core manifolds and trimesh meshes)
- :func:`fit_curvature` (curvature measured back from the mesh)
- :func:`write_design` (meshes + design JSON into a folder)
- :mod:`fingertips.analysis` (contact-geometry prior: K_o, K_f, mobility, arc length, Hertz)
"""

from .errors import FingertipError
from .measure import MeasuredCurvature, fit_curvature
from .presets import CAST_PRESETS, PRESET_NAMES, all_presets, custom, pair_name, preset
from .solid import FingertipSolid, build, insert_positions
from .spec import ContactMapping, CoreSpec, FingertipSpec, InsertSpec

__all__ = [
    "CAST_PRESETS",
    "PRESET_NAMES",
    "ContactMapping",
    "CoreSpec",
    "FingertipError",
    "FingertipSolid",
    "FingertipSpec",
    "InsertSpec",
    "MeasuredCurvature",
    "all_presets",
    "build",
    "custom",
    "fit_curvature",
    "insert_positions",
    "pair_name",
    "preset",
]

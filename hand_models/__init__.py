"""Stage 3 of tipcast: Allegro MJCF/URDF variants with fingertips spliced in.

Public API (SI units; names as in MuJoCo Menagerie ``wonik_allegro``; tip frames = Allegro tip frame):

- :func:`builtin_spec` -> ``mujoco.MjSpec`` of the embedded Allegro Hand V4 (right) with stock tips
- :func:`variant_spec` -> ``mujoco.MjSpec`` of a base with a fingertip spliced into the four tip bodies
- :func:`write_variant` -> a self-contained variant folder (MJCF, URDF, meshes, manifest.json)
- :func:`decompose` / :class:`CoacdParams` (cached CoACD with a fidelity report), :class:`TipContact`
- :func:`diff_models`: what differs between a base and a variant outside the tip bodies (compiled models)
"""

from .builtin import TipContact, builtin_spec
from .compare import diff_models
from .decompose import CoacdParams, Decomposition, decompose
from .errors import HandModelError
from .kinematics import ACTUATOR_NAMES, JOINT_NAMES, TIP_BODIES, TIP_SITES
from .variant import MJCF_NAME, URDF_NAME, variant_spec, write_variant, write_variants

__all__ = [
    "ACTUATOR_NAMES",
    "CoacdParams",
    "Decomposition",
    "HandModelError",
    "JOINT_NAMES",
    "TIP_BODIES",
    "TIP_SITES",
    "MJCF_NAME",
    "TipContact",
    "URDF_NAME",
    "builtin_spec",
    "decompose",
    "diff_models",
    "variant_spec",
    "write_variant",
    "write_variants",
]

"""Simulation options written explicitly into every model tipcast builds (MJCF variants and eval scenes).

MuJoCo's defaults change between releases (``multiccd`` became the default in 3.8, and before that it
was an opt-in enable flag), so every option that shapes contact is set here, once, and recorded (with
the MuJoCo version) wherever results are stored. SI units: timestep in s.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco

from fingertips.common import version_of

from .errors import HandModelError

INTEGRATORS = ("implicitfast", "implicit", "euler", "rk4")
CONES = ("elliptic", "pyramidal")
SOLVERS = ("newton", "cg", "pgs")


@dataclass(frozen=True)
class SimOptions:
    """Global MuJoCo options (``<option>``): timestep (s), integrator, friction cone, impratio, constraint
    solver with its iterations and tolerance, noslip iterations, and the collision flags ``multiccd``
    (several contact points per convex pair: flat-on-flat contacts become patches, not one rocking
    point) and ``nativeccd`` (MuJoCo's own convex collision instead of libccd)."""

    timestep: float = 0.002
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    solver: str = "newton"
    iterations: int = 100
    ls_iterations: int = 50
    tolerance: float = 1e-8
    noslip_iterations: int = 0
    multiccd: bool = True
    nativeccd: bool = True

    def __post_init__(self) -> None:
        if not (1e-4 <= self.timestep <= 0.005):
            raise HandModelError(
                f"timestep = {self.timestep} s; valid: 0.0001 to 0.005 s (larger is unstable "
                "with the stiff silicone contacts)"
            )
        for name, value, valid in (
            ("integrator", self.integrator, INTEGRATORS),
            ("cone", self.cone, CONES),
            ("solver", self.solver, SOLVERS),
        ):
            if value not in valid:
                raise HandModelError(f"{name} = {value!r}; valid: {', '.join(valid)}")
        if not (1.0 <= self.impratio <= 1000.0):
            raise HandModelError(f"impratio = {self.impratio}; valid: 1 to 1000")

    def to_dict(self) -> dict:
        """JSON-ready options plus the MuJoCo version they were applied with."""
        return {**asdict(self), "mujoco": version_of("mujoco")}

    def apply(self, spec: mujoco.MjSpec) -> mujoco.MjSpec:
        """Write every option into ``spec`` (in place; returned). Flags not named here are left as MuJoCo's
        defaults, except the two collision flags, which are set both ways explicitly."""
        o = spec.option
        o.timestep = self.timestep
        o.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{self.integrator.upper()}")
        o.cone = getattr(mujoco.mjtCone, f"mjCONE_{self.cone.upper()}")
        o.impratio = self.impratio
        o.solver = getattr(mujoco.mjtSolver, f"mjSOL_{self.solver.upper()}")
        o.iterations = int(self.iterations)
        o.ls_iterations = int(self.ls_iterations)
        o.tolerance = float(self.tolerance)
        o.noslip_iterations = int(self.noslip_iterations)
        o.disableflags = _set_bit(o.disableflags, _disable("MULTICCD"), not self.multiccd)
        o.disableflags = _set_bit(o.disableflags, _disable("NATIVECCD"), not self.nativeccd)
        return spec


def _disable(name: str) -> int:
    bit = getattr(mujoco.mjtDisableBit, f"mjDSBL_{name}", None)
    if bit is None:  # pragma: no cover - guarded by the mujoco version pin in pyproject.toml
        raise HandModelError(f"MuJoCo {version_of('mujoco')} has no disable flag {name}; valid: mujoco >= 3.8")
    return int(bit)


def _set_bit(flags: int, bit: int, on: bool) -> int:
    return (int(flags) | bit) if on else (int(flags) & ~bit)

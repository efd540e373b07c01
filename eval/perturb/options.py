"""A :class:`eval.perturb.spec.PerturbGrid` from plain CLI-style options (the units in the option names), checked
before anything is written: a bad value raises EvalError naming its flag, the value and the valid range."""

from __future__ import annotations

import math

from ..api import make_grid
from ..errors import EvalError
from ..experiment.options import parse_list
from .frames import parse_directions
from .spec import ImpulseSpec, PerturbGrid, PerturbSpec, PushSpec, RampSpec

#: The fingertips, objects and tilts ``tipcast perturb`` uses by default.
DEFAULT_FINGERTIPS = "stock,aligned,orth,sphere,flat"
DEFAULT_RAMPS = "tangent12,+Z,-Z,+RX,+RY,+RZ"
DEFAULT_IMPULSES = "axes"


def parse_numbers(text: str, flag: str, unit: str) -> tuple[float, ...]:
    """Numbers from a comma list (EvalError naming ``flag`` on an item that is not a finite number)."""
    out = []
    for s in parse_list(text, flag):
        try:
            v = float(s)
        except ValueError:
            raise EvalError(f"{flag}: {s!r} is not a number ({unit}); valid: comma-separated numbers") from None
        if not math.isfinite(v):
            raise EvalError(f"{flag}: {s!r} is not a finite number ({unit}); valid: comma-separated numbers")
        if v < 0:
            raise EvalError(f"{flag} = {v:g} {unit} is negative; valid: magnitudes >= 0 {unit}")
        out.append(v)
    return tuple(out)


def make_perturb_grid(
    *,
    fingertips: str | None = DEFAULT_FINGERTIPS,
    objects: str = "cylinder",
    tilts: str = "0,90,180",
    grasps: int = 10,
    seed: int = 0,
    policy: str = "builtin-hold",
    push_policy: str = "builtin",
    tests: str = "ramp,impulse,push",
    directions: str = DEFAULT_RAMPS,
    impulse_directions: str = DEFAULT_IMPULSES,
    rate_n_per_s: float = 15.0,
    torque_rate_nm_per_s: float = 0.4,
    max_force_n: float = 40.0,
    max_torque_nm: float = 1.0,
    bound_mm: float = 10.0,
    bound_deg: float = 20.0,
    slip_speed_mm_per_s: float = 2.0,
    slip_sustain_s: float = 0.1,
    fit_fraction: float = 0.25,
    hold_s: float = 0.5,
    impulses_n_s: str = "0.2,0.4,0.8",
    observe_s: float = 1.0,
    recover_mm: float = 2.0,
    push_n: str = "0,1,2,4",
    push_cap_s: float = 10.0,
    push_interval_s: float = 0.05,
    push_decay: float = 0.9,
    push_prob: float = 0.25,
    cache_candidates: int = 1000,
    cache_seed: int = 0,
    cache_dir: str | None = None,
    hands=(),
    task_axis: str = "0,-1,0",
    direction: int = 1,
) -> PerturbGrid:
    """The run ``tipcast perturb`` makes of its options (SI conversions from the flags' units here)."""
    if not (1 <= grasps <= 10000):
        raise EvalError(f"⟦grasps⟧ = {grasps}; valid: 1..10000")
    grid = make_grid(
        fingertips=fingertips,
        objects=objects,
        tilts=tilts,
        episodes=grasps,
        seed=seed,
        policy=policy,
        direction=direction,
        task_axis=task_axis,
        cache_candidates=cache_candidates,
        cache_dir=cache_dir,
        hands=hands,
        cache_seed=cache_seed,
    )
    ramps = RampSpec(
        directions=tuple(d.name for d in parse_directions(directions, "⟦directions⟧")),
        rate=rate_n_per_s,
        torque_rate=torque_rate_nm_per_s,
        max_force=max_force_n,
        max_torque=max_torque_nm,
        bound=bound_mm * 1e-3,
        bound_angle=math.radians(bound_deg),
        fit_fraction=fit_fraction,
        slip_speed=slip_speed_mm_per_s * 1e-3,
        slip_sustain=slip_sustain_s,
    )
    imp = ImpulseSpec(
        directions=tuple(d.name for d in parse_directions(impulse_directions, "⟦impulse_directions⟧")),
        impulses=parse_numbers(impulses_n_s, "⟦impulses_n_s⟧", "N s"),
        observe_s=observe_s,
        recover=recover_mm * 1e-3,
    )
    push = PushSpec(
        magnitudes=parse_numbers(push_n, "⟦push_n⟧", "N"),
        cap_s=push_cap_s,
        interval=push_interval_s,
        decay=push_decay,
        prob=push_prob,
    )
    spec = PerturbSpec(tests=tuple(parse_list(tests, "tests")), hold_s=hold_s, ramp=ramps, impulse=imp, push=push)
    return PerturbGrid(grid, spec, push_policy)

"""Impulses (:class:`eval.perturb.spec.ImpulseSpec`): one force pulse along a direction on a held start, then the
hold alone for the observation window.

The pulse lasts one control period dt (50 ms at 20 Hz) with force J / dt (N) for impulse J (N s); then
``observe_s`` s without a wrench. Measured from the object's CoM at the pulse's start (m, world): the peak
displacement over the pulse and the window, the displacement along the push at that peak, the residual offset at
the window's end; ``dropped`` when the episode ended (fall or its own displacement bound) or the residual exceeds
the ramps' bound (or it broke free, :meth:`eval.perturb.start.Held.ended`), ``recovered`` when the residual is
at most ``recover``, else ``offset`` (held at a new place); ``unstable`` when the simulation went unstable.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.episode import EpisodeSpec
from .frames import Direction
from .ramp import _g
from .spec import ImpulseSpec, RampSpec
from .start import Held


def impulse(
    held: Held, d: Direction, j: float, spec: ImpulseSpec, rs: RampSpec, episode: EpisodeSpec = EpisodeSpec()
) -> dict:
    """Run one pulse of impulse ``j`` (N s) along ``d`` on ``held`` (consumed: pass a fork); the record's summary."""
    ep = held.ep
    sc = ep.scene
    dt = held.dt
    u = sc.R_wh @ d.vector_h(episode)
    force = j / dt
    c0 = held.com()
    n_obs = int(math.ceil(spec.observe_s / dt - 1e-9))
    peak, peak_along, residual, outcome = 0.0, 0.0, 0.0, None
    if ep.done:
        outcome = held.ended() or "dropped"
    for k in range(1 + n_obs) if outcome is None else ():
        done = held.step(d.wrench_world(sc.R_wh, force, episode) if k == 0 else None)
        dc = held.com() - c0
        r = float(np.linalg.norm(dc))
        if math.isfinite(r) and r > peak:
            peak, peak_along = r, float(dc @ u)
        residual = r
        ended = held.ended()
        if ended is not None:
            outcome = ended
            break
        if done:
            break
    if outcome is None:
        outcome = "dropped" if residual > rs.bound else ("recovered" if residual <= spec.recover else "offset")
    weight = held.weight
    return {
        "outcome": outcome,
        "termination": held.termination(outcome, "window"),
        "impulse_n_s": _g(j),
        "pulse_s": _g(dt),
        "force_n": _g(force),
        "force_rel_weight": _g(force / weight) if weight > 0 else None,
        "weight_n": _g(weight),
        "peak_mm": _g(peak * 1e3),
        "peak_along_mm": _g(peak_along * 1e3),
        "residual_mm": _g(residual * 1e3),
        "recovered": outcome == "recovered",
        "dropped": outcome == "dropped",
    }

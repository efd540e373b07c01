"""The slow ramp (:class:`eval.perturb.spec.RampSpec`): load grows from 0 along one direction on a held start until
the object leaves the displacement bound or the load reaches its maximum.

Per control step k (period dt): load L_k = min(max, rate * k * dt) (N or N m), applied through the whole step;
then the object's displacement along the push (CoM, from where the ramp started: (c_k - c_0) . u, m; for a
torque the rotation since the ramp started about u, rad), its total displacement |c_k - c_0| and rotation angle,
and the grip's slip speed (:class:`eval.perturb.slip.SlipMeter`). Ends: ``dropped`` when |c_k - c_0| > bound,
the rotation exceeds the angle bound, or the episode ended by falling, leaving its own bound or breaking free
(:meth:`eval.perturb.start.Held.ended`; the drop load is that step's L_k); ``held`` at the maximum load;
``unstable`` when the simulation went unstable.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.episode import EpisodeSpec
from .frames import Direction
from .slip import SlipMeter
from .spec import RampSpec
from .start import Held

#: Curves are stored with at most this many points (evenly thinned; the first and last kept).
CURVE_POINTS = 240


def _g(v: float) -> float:
    """A number rounded to 6 significant digits (the journal's curves)."""
    return float(f"{v:.6g}")


def stiffness(loads, disps, end_load: float, fraction: float) -> float | None:
    """Small-load stiffness: load / displacement of the least-squares line through the origin fitted to the samples
    with 0 < load <= ``fraction`` x ``end_load`` (N/m or N m/rad); None with fewer than 2 such samples or when the
    object did not move along the push (sum of load x displacement <= 0)."""
    L, x = np.asarray(loads, float), np.asarray(disps, float)
    keep = (L > 0) & (L <= fraction * end_load + 1e-12)
    if keep.sum() < 2:
        return None
    sxx = float(np.sum(L[keep] * x[keep]))
    if sxx <= 0.0:
        return None
    return float(np.sum(L[keep] ** 2)) / sxx


def ramp(held: Held, d: Direction, rs: RampSpec, episode: EpisodeSpec = EpisodeSpec()) -> dict:
    """Run one ramp on ``held`` (consumed: pass a fork) along ``d``; returns the record's summary (units in the
    field names or in ``load_unit`` / ``disp_unit`` / ``stiffness_unit``)."""
    ep = held.ep
    sc = ep.scene
    dt = held.dt
    u = sc.R_wh @ d.vector_h(episode)  # world
    rate, top = (rs.torque_rate, rs.max_torque) if d.torque else (rs.rate, rs.max_force)
    n_max = int(math.ceil(top / (rate * dt) - 1e-9))
    need = max(1, int(math.ceil(rs.slip_sustain / dt - 1e-9)))
    meter = SlipMeter(sc, ep.data)
    c0, weight = held.com(), held.weight
    loads, disps = [0.0], [0.0]
    slip_load, run, run_load, slip_max = None, 0, 0.0, 0.0
    outcome, drop_load, load = "held", None, 0.0
    if ep.done:  # the hold itself lost the object
        outcome = held.ended() or "dropped"
        drop_load = 0.0 if outcome == "dropped" else None
    for k in range(1, n_max + 1) if not ep.done else ():
        load = min(top, rate * k * dt)
        held.step(d.wrench_world(sc.R_wh, load, episode))
        ended = held.ended()
        if ended is not None:
            outcome, drop_load = ended, (load if ended == "dropped" else None)
            break
        c = held.com()
        rv = held.rotation()
        disp = float(rv @ u) if d.torque else float((c - c0) @ u)
        loads.append(load)
        disps.append(disp)
        v = meter.update(dt)
        slip_max = max(slip_max, v)
        if slip_load is None:
            if v >= rs.slip_speed:
                run_load = run_load if run else load
                run += 1
                if run >= need:
                    slip_load = run_load
            else:
                run = 0
        if float(np.linalg.norm(c - c0)) > rs.bound or float(np.linalg.norm(rv)) > rs.bound_angle:
            outcome, drop_load = "dropped", load
            break
        if ep.done:
            break
    end = slip_load if slip_load is not None else (drop_load if drop_load else top)
    k_small = stiffness(loads, disps, end, rs.fit_fraction)
    scale, unit = (1.0, "deg") if d.torque else (1e3, "mm")
    if d.torque:
        shown = [math.degrees(x) for x in disps]
    else:
        shown = [scale * x for x in disps]
    idx = np.unique(np.linspace(0, len(loads) - 1, min(len(loads), CURVE_POINTS)).round().astype(int))
    rel = (lambda x: None if x is None or d.torque else _g(x / weight)) if weight > 0 else (lambda x: None)
    return {
        "outcome": outcome,
        "termination": held.termination(outcome, "bound" if outcome == "dropped" else "max_load"),
        "kind": "torque" if d.torque else "force",
        "load_unit": d.unit,
        "disp_unit": unit,
        "stiffness_unit": "N m/rad" if d.torque else "N/mm",
        "weight_n": _g(weight),
        "rate": rate,
        "max_load": top,
        "stiffness": None if k_small is None else _g(k_small if d.torque else k_small * 1e-3),
        "slip_load": None if slip_load is None else _g(slip_load),
        "drop_load": None if drop_load is None else _g(drop_load),
        "end_load": _g(load),
        "slip_rel_weight": rel(slip_load),
        "drop_rel_weight": rel(drop_load),
        "end_disp": _g(shown[-1]),
        "slip_speed_max_mm_s": _g(slip_max * 1e3),
        "duration_s": _g((len(loads) - 1) * dt),
        "curve_load": [_g(loads[i]) for i in idx],
        "curve_disp": [_g(shown[i]) for i in idx],
    }

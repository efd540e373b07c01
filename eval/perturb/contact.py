"""Contact level: the perturbation ramps on the fingertip-only probe (:func:`eval.sim.probe.probe_scene`: one
fingertip's collision hulls welded with the patch up, the object on the middle of the patch, no hand, no policy,
no gravity), which isolates the contact geometry from the hand and the gait (``tipcast analyze --sim``).

The object is pressed onto the patch by a normal load (default 1 N, the probe's); its contact frame is the world
frame (X_c = x, Y_c = y, Z_c = z from the tip into the object). Then, per direction:

- **force ramps** (tangent-plane directions, +-Z_c): the object's rotation is held by a PD torque (a holder: it
  can slide, barely roll) and the normal load follows the contact normal (as in the rolling probe: a fixed
  direction would roll the object off any convex tip by itself); the load grows at ``rate`` N/s
  from 0 until the object leaves the bound (``bound`` m) or ``max_force`` N. Slip, drop and stiffness are defined
  as on the hand (:mod:`.ramp`, :mod:`.slip`; slip measured over ``period`` s steps);
- **torque ramps** about X_c, Y_c, Z_c: translation free under the normal load, the other two rotations held; the
  torque grows at ``torque_rate`` N m/s until the rotation leaves ``bound_angle`` rad or ``max_torque``.

What to expect: a single contact's sliding limit is mu x normal load whatever its curvature, so the force
thresholds are alike across tips; the curvature shows in the torque about X_c (off-axis rolling): a line contact
(aligned, flat on the can: zero Y_c relative curvature) resists it up to the load x the line's half length before
it pivots, a point contact (sphere, orth) rolls from the first newton-millimetre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import EvalError
from .frames import Direction, parse_directions
from .ramp import _g, stiffness


@dataclass(frozen=True)
class ContactSpec:
    """Contact-level ramp settings (SI): normal ``load`` (N), force ``rate`` (N/s) up to ``max_force`` (N), torque
    ``torque_rate`` (N m/s) up to ``max_torque`` (N m), bounds ``bound`` (m) / ``bound_angle`` (rad), slip speed
    (m/s) sustained for ``slip_sustain`` (s), measured every ``period`` (s), settle time (s), ``fit_fraction``."""

    directions: tuple[str, ...] = tuple(d.name for d in parse_directions("tangent12,+Z,-Z,+RX,+RY,+RZ"))
    load: float = 1.0
    rate: float = 1.0
    max_force: float = 5.0
    torque_rate: float = 0.01
    max_torque: float = 0.05
    bound: float = 0.005
    bound_angle: float = math.radians(20.0)
    slip_speed: float = 0.002
    slip_sustain: float = 0.1
    period: float = 0.01
    settle_s: float = 0.5
    fit_fraction: float = 0.25
    timestep: float = 0.001

    def __post_init__(self):
        if not (0.01 <= self.load <= 20.0):
            raise EvalError(f"⟦load_n⟧ = {self.load}; valid: 0.01 to 20 N")
        for n in self.directions:
            parse_directions(n)


class _ProbeScene:
    """The attributes :class:`eval.perturb.slip.SlipMeter` reads, for the probe's model."""

    def __init__(self, m: mujoco.MjModel):
        self.model = m
        self.obj_body = m.body("object").id
        self.obj_geom = int(m.body_geomadr[self.obj_body])

    def tip_object_rows(self, geom, frame):
        tip = (geom[:, 0] == self.obj_geom) | (geom[:, 1] == self.obj_geom)
        keep = np.flatnonzero(tip)
        normal = frame[keep, :3] * np.where(geom[keep, 0] == self.obj_geom, -1.0, 1.0)[:, None]
        return keep, np.zeros(len(keep), np.int64), normal


def contact_ramp(tip, obj_name: str, radius: float, d: Direction, cs: ContactSpec = ContactSpec()) -> dict:
    """One contact-level ramp along ``d`` for fingertip ``tip`` (FingertipSpec) and ``obj_name`` (cylinder, axis
    along Y_c, or sphere) of ``radius`` m; a summary like the hand-level ramp's."""
    from ..sim.frames import rotvec
    from ..sim.probe import ProbeSettings, load_direction, probe_scene
    from ..sim.runner import muted_warnings
    from .slip import SlipMeter

    m, _r = probe_scene(tip, obj_name, radius, ProbeSettings(load=cs.load, timestep=cs.timestep))
    data = mujoco.MjData(m)
    sc = _ProbeScene(m)
    ob = sc.obj_body
    j = m.joint("object_free")
    dadr = int(j.dofadr[0])
    kp, kd = 0.5, 0.004  # rotation holder (N m/rad, N m s/rad): stiff, yet stable at the probe's 1 ms step
    held_axes = [0, 1, 2] if not d.torque else [i for i in range(3) if abs(d.c[i]) < 0.5]
    R0 = np.eye(3)

    def wrench(load: float) -> np.ndarray:
        nrm = load_direction(m, data, ob)
        w = np.zeros(6)
        w[:3] = cs.load * nrm
        rv = rotvec(data.xmat[ob].reshape(3, 3) @ R0.T)
        om = data.qvel[dadr + 3 : dadr + 6]
        for i in held_axes:
            w[3 + i] = -kp * rv[i] - kd * om[i]
        if d.torque:
            w[3:] += load * np.asarray(d.c)
        else:
            w[:3] += load * np.asarray(d.c)
        return w

    sub = max(1, int(round(cs.period / m.opt.timestep)))
    dt = sub * m.opt.timestep
    rate, top = (cs.torque_rate, cs.max_torque) if d.torque else (cs.rate, cs.max_force)
    n_max = int(math.ceil(top / (rate * dt) - 1e-9))
    need = max(1, int(math.ceil(cs.slip_sustain / dt - 1e-9)))
    with muted_warnings():
        for _ in range(int(round(cs.settle_s / m.opt.timestep))):
            data.xfrc_applied[ob] = wrench(0.0)
            mujoco.mj_step(m, data)
        c0 = data.xipos[ob].copy()
        R0 = data.xmat[ob].reshape(3, 3).copy()
        meter = SlipMeter(sc, data)
        loads, disps = [0.0], [0.0]
        slip_load, run, run_load, outcome, drop_load, load = None, 0, 0.0, "held", None, 0.0
        for k in range(1, n_max + 1):
            load = min(top, rate * k * dt)
            for _ in range(sub):
                data.xfrc_applied[ob] = wrench(load)
                mujoco.mj_step(m, data)
            if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
                outcome = "unstable"
                break
            c = data.xipos[ob] - c0
            rv = rotvec(data.xmat[ob].reshape(3, 3) @ R0.T)
            disp = float(rv @ np.asarray(d.c)) if d.torque else float(c @ np.asarray(d.c))
            loads.append(load)
            disps.append(disp)
            v = meter.update(dt)
            if slip_load is None:
                if v >= cs.slip_speed:
                    run_load = run_load if run else load
                    run += 1
                    if run >= need:
                        slip_load = run_load
                else:
                    run = 0
            if float(np.linalg.norm(c)) > cs.bound or float(np.linalg.norm(rv)) > cs.bound_angle or data.ncon == 0:
                outcome, drop_load = "dropped", load
                break
    end = slip_load if slip_load is not None else (drop_load if drop_load else top)
    k_small = stiffness(loads, disps, end, cs.fit_fraction)
    return {
        "outcome": outcome,
        "kind": "torque" if d.torque else "force",
        "load_unit": d.unit,
        "stiffness_unit": "N m/rad" if d.torque else "N/mm",
        "normal_load_n": cs.load,
        "max_load": top,
        "slip_load": None if slip_load is None else _g(slip_load),
        "drop_load": None if drop_load is None else _g(drop_load),
        "stiffness": None if k_small is None else _g(k_small if d.torque else k_small * 1e-3),
        "end_disp": _g(math.degrees(disps[-1]) if d.torque else 1e3 * disps[-1]),
    }


def contact_ramps(specs, objects=(("cylinder", 0.028),), cs: ContactSpec = ContactSpec(), on_done=None) -> list[dict]:
    """:func:`contact_ramp` for every fingertip x object (name, radius m) x direction: a list of
    ``{"fingertip", "object", "direction", "angle_deg", "summary"}``."""
    from .frames import direction

    out = []
    for tip in specs:
        for name, radius in objects:
            for n in cs.directions:
                d = direction(n)
                out.append(
                    {
                        "fingertip": tip.name,
                        "object": name,
                        "direction": d.name,
                        "angle_deg": d.angle_deg,
                        "summary": contact_ramp(tip, name, radius, d, cs),
                    }
                )
                if on_done:
                    on_done(out[-1])
    return out


def threshold_of(s: dict) -> tuple[float | None, bool]:
    """(threshold, censored) of a contact-level summary: slip load, else drop load, else the maximum."""
    if s["outcome"] == "unstable":
        return None, False
    if s.get("slip_load") is not None:
        return s["slip_load"], False
    if s["outcome"] == "dropped" and s.get("drop_load") is not None:
        return s["drop_load"], False
    return s["max_load"], True


def markdown(results: list[dict]) -> str:
    """The contact-level ramps as a Markdown table: per fingertip and object, the threshold per direction."""
    if not results:
        return ""
    dirs = []
    for r in results:
        if r["direction"] not in dirs:
            dirs.append(r["direction"])
    head = "| fingertip | object | " + " | ".join(f"{d} ({'N m' if d[1:2] == 'R' else 'N'})" for d in dirs) + " |"
    lines = [
        "Contact level (fingertip-only probe, normal load "
        f"{results[0]['summary']['normal_load_n']:g} N): threshold per direction (slip, else drop; >= held to the "
        "maximum)",
        "",
        head,
        "|" + "---|" * (len(dirs) + 2),
    ]
    rows: dict = {}
    for r in results:
        rows.setdefault((r["fingertip"], r["object"]), {})[r["direction"]] = r["summary"]
    for (tip, obj), by in rows.items():
        cells = []
        for d in dirs:
            s = by.get(d)
            if s is None:
                cells.append("-")
                continue
            v, cen = threshold_of(s)
            nd = 4 if s["kind"] == "torque" else 2
            cells.append("unstable" if v is None else f"{'>= ' if cen else ''}{v:.{nd}f}")
        lines.append(f"| {tip} | {obj} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def beside_md(results: list[dict], s) -> list[str]:
    """The report's contact-level section: the probe's thresholds beside the hand's (same directions, the run's
    first object and tilt), and per direction whether the two levels agree: both find the tips alike (the probe's
    spread within 15 % of its mean; on the hand no pair of tips differs beyond its paired CI) or both rank the same
    tip highest; where they disagree, why."""
    from .summary import Cell

    out = [
        "## Contact level beside the hand",
        "",
        "The same ramps on the fingertip-only probe (`tipcast analyze --sim`: the patch pressed on the can at 1 N, "
        "no hand, no policy) isolate the contact geometry. Hand: mean threshold over the start grasps "
        f"({s.objects[0]}, tilt {s.tilts[0]:g} deg). Alike: probe spread within 15 % of its mean / no paired hand "
        "difference beyond its CI.",
        "",
        "| direction | " + " | ".join(f"{t} probe / hand" for t in s.tips) + " | probe | hand | agree |",
        "|---|" + "---|" * (len(s.tips) + 3),
    ]
    by = {(r["fingertip"], r["direction"]): r["summary"] for r in results if r["object"] == "cylinder"}
    obj, tilt = s.objects[0], s.tilts[0]
    disagree = []
    for dname in ("+X", "-X", "+Y", "-Y", "+Z", "-Z", "+RX", "+RY", "+RZ"):
        cell = Cell(obj, tilt, "ramp", dname, None)
        probe_v, hand_v, cells = {}, {}, []
        for t in s.tips:
            pr = by.get((t, dname))
            pv = threshold_of(pr)[0] if pr else None
            n, hv, _lo, _hi = s.mean(cell, t, "threshold")
            if pv is not None:
                probe_v[t] = pv
            if n:
                hand_v[t] = hv
            cells.append(f"{_fmt(pv)} / {_fmt(hv if n else None)}")
        both = [t for t in s.tips if t in probe_v and t in hand_v]
        if len(both) < 2:
            continue
        pvals = [probe_v[t] for t in both]
        p_alike = (max(pvals) - min(pvals)) <= 0.15 * float(np.mean(pvals))
        sep = [(a, b) for i, a in enumerate(both) for b in both[i + 1 :] if s.paired(cell, a, b, "threshold").separates]
        h_alike = not sep
        p_top, h_top = max(both, key=lambda t: probe_v[t]), max(both, key=lambda t: hand_v[t])
        agree = p_alike == h_alike and (p_alike or p_top == h_top)
        if not agree:
            disagree.append(dname)
        p_txt = "alike" if p_alike else f"{p_top} highest"
        h_txt = "alike" if h_alike else f"{h_top} highest"
        out.append(f"| {dname} | " + " | ".join(cells) + f" | {p_txt} | {h_txt} | {'yes' if agree else 'no'} |")
    out += [
        "",
        "Where they disagree ("
        + (", ".join(disagree) if disagree else "nowhere")
        + "), why: the probe is one contact under a fixed 1 N with the object's rotation held (forces) or its "
        "translation free (torques), so its force thresholds are mu x load whatever the curvature, and only the "
        "torque about X_c (off-axis rolling: a line contact pivots only at load x its half length, a point contact "
        "rolls at once) shows the geometry; on the hand the object is held by four pads and the palm, squeezed by "
        "the gait's static press (about 13 N of fingertip normal force on the can), so pushes of 10-40 N are "
        "resisted by the whole grip: where each tip's surface meets the object sets which pads carry the load, their "
        "normal forces and the fingers' compliance, and the off-axis torques stay far below what the palm and four "
        "pads resist (the hand's +RX ramps hold to the maximum on every tip).",
    ]
    return out


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.3g}"

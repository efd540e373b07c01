"""Perturbation metrics in a sweep's objective (``--objective slip_Y_90``, ``sr+0.5*threshold_Y_90``, ...).

A perturbation term names one scalar of ``tipcast perturb`` (:mod:`eval.perturb`) per point:

- ``<metric>_<dir>_<tilt>`` with metric ``threshold``, ``slip``, ``drop`` (loads: N for forces, N m for torques)
  or ``stiffness`` (N/mm, N m/rad) of the slow ramps; ``dir`` a contact-frame axis without its sign, both signs
  averaged per grasp (``X``, ``Y``, ``Z``; torques ``RX``, ``RY``, ``RZ``), a signed axis written ``pY`` / ``mY``
  (``+Y`` / ``-Y``: a sign would read as a term of the sum), or a tangent-plane angle ``tA`` (deg from +X_c
  toward +Y_c); ``tilt`` the palm tilt in deg. ``slip_Y_90`` is the Y_c (off-axis) slip load at 90 deg.
- ``kept_<M>_<tilt>`` (rotation kept under random pushes of M N: turns / the same grasp's unpushed turns) or
  ``dropped_<M>_<tilt>`` (0/1: the object dropped under them).

Each point then also runs the perturbation measurement those terms need, and only that: the ramp directions or
push magnitudes named, at the tilts named, from the first ``grasps`` start grasps of each (object, tilt) cell,
dealt exactly as the point's episodes are dealt (the same candidates on every point: paired). Its journal is
``OUT/points/<name>/perturb/perturb.jsonl`` (resumable like the point's episodes).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import EvalError

RAMP_METRICS = ("threshold", "slip", "drop", "stiffness")
PUSH_METRICS = ("kept", "dropped")
_AXES = ("x", "y", "z", "rx", "ry", "rz")
_RAMP = re.compile(r"^(threshold|slip|drop|stiffness)_([pm]?r?[xyz]|t\d+(?:\.\d+)?)_(-?\d+(?:\.\d+)?)$")
_PUSH = re.compile(r"^(kept|dropped)_(\d+(?:\.\d+)?)_(-?\d+(?:\.\d+)?)$")
#: What ``--objective`` accepts for perturbation terms (the error line lists it).
FORMS = (
    "threshold|slip|drop|stiffness_<X|Y|Z|RX|RY|RZ, pY/mY for +Y/-Y, tA for A deg>_<tilt deg> (ramps, e.g. "
    "slip_Y_90), kept|dropped_<push N>_<tilt deg> (random pushes, e.g. kept_2_90)"
)


@dataclass(frozen=True)
class PerturbTerm:
    """One perturbation metric of an objective: ``metric`` (ramps: threshold, slip, drop, stiffness; pushes:
    kept, dropped), the ramp ``directions`` it averages (names of :mod:`eval.perturb.frames`) or the push
    ``magnitude`` (N), and the palm ``tilt`` (deg)."""

    name: str
    metric: str
    directions: tuple[str, ...]
    magnitude: float | None
    tilt: float

    @property
    def test(self) -> str:
        return "push" if self.metric in PUSH_METRICS else "ramp"

    @property
    def torque(self) -> bool:
        return any(d[1:].startswith("R") for d in self.directions)

    @property
    def unit(self) -> str:
        """Unit of the term's value."""
        if self.metric == "kept":
            return "fraction of unpushed turns"
        if self.metric == "dropped":
            return "0/1"
        if self.metric == "stiffness":
            return "N m/rad" if self.torque else "N/mm"
        return "N m" if self.torque else "N"

    @property
    def binary(self) -> bool:
        """Whether each grasp's value is 0/1 (a rate: exact binomial intervals)."""
        return self.metric == "dropped"

    @property
    def summary_metric(self) -> str:
        """The metric's name in :class:`eval.perturb.summary.Summary`."""
        return {"kept": "rot_kept"}.get(self.metric, self.metric)

    def describe(self) -> str:
        if self.test == "push":
            what = "rotation kept" if self.metric == "kept" else "dropped"
            return f"{what} under random pushes of {self.magnitude:g} N at tilt {self.tilt:g} deg ({self.unit})"
        dirs = "/".join(self.directions)
        return f"{self.metric} load along {dirs} at tilt {self.tilt:g} deg ({self.unit}; per grasp, mean over {dirs})"


def parse_term(name: str) -> PerturbTerm | None:
    """The perturbation term ``name`` (any case) stands for; None when it is not of a perturbation form;
    EvalError when it is but names a bad direction or tilt."""
    from ..perturb.frames import direction

    name = name.lower()
    m = _RAMP.match(name)
    if m:
        metric, d, tilt = m.group(1), m.group(2), float(m.group(3))
        if d.startswith("t"):
            dirs = (direction(d).name,)
        elif d[0] in "pm":
            dirs = (("+" if d[0] == "p" else "-") + d[1:].upper(),)
        else:
            dirs = (f"+{d.upper()}", f"-{d.upper()}")
        for x in dirs:
            direction(x)
        canon = d if d.startswith("t") else (d[0] + d[1:].upper() if d[0] in "pm" else d.upper())
        term = PerturbTerm(f"{metric}_{canon}_{tilt:g}", metric, dirs, None, tilt)
    else:
        m = _PUSH.match(name)
        if not m:
            return None
        metric, mag, tilt = m.group(1), float(m.group(2)), float(m.group(3))
        if not (0 < mag <= 100):
            raise EvalError(f"⟦objective⟧: {name!r} pushes {mag:g} N; valid: 0 < M <= 100 N")
        term = PerturbTerm(f"{metric}_{mag:g}_{tilt:g}", metric, ("random",), mag, tilt)
    if not (-360 < term.tilt < 360):
        raise EvalError(f"⟦objective⟧: {name!r} names tilt {term.tilt:g} deg; valid: -360 < tilt < 360 deg")
    return term


@dataclass(frozen=True)
class PerturbSettings:
    """How a sweep measures its perturbation terms (CLI units converted here: N, N/s, N m, N m/s, s): start
    ``grasps`` per (object, tilt), the ramps' ``rate`` and ``max_force`` (forces), ``torque_rate`` and
    ``max_torque`` (torques), the hold before each ramp (``hold_s``) and the pushes' episode cap (``push_cap_s``).
    Small by default (a sweep measures many points)."""

    grasps: int = 4
    rate: float = 15.0
    max_force: float = 20.0
    torque_rate: float = 0.4
    max_torque: float = 0.5
    hold_s: float = 0.5
    push_cap_s: float = 5.0

    def __post_init__(self):
        if not isinstance(self.grasps, int) or not (1 <= self.grasps <= 1000):
            raise EvalError(f"⟦perturb_grasps⟧ = {self.grasps}; valid: 1..1000")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def point_grid(spec, tip):
    """The :class:`eval.perturb.spec.PerturbGrid` a point (fingertip spec ``tip``) runs for ``spec``'s
    objective, or None when the objective has no perturbation term. The point's evaluation grid (objects, seed,
    grasp caches, physics) with the terms' tilts, ``grasps`` start grasps per cell, the built-in hold before the
    ramps and the sweep's own policy turning the object under the pushes."""
    from ..perturb.spec import ImpulseSpec, PerturbGrid, PerturbSpec, PushSpec, RampSpec

    terms = spec.objective.perturb_terms
    if not terms:
        return None
    ps = spec.perturb or PerturbSettings()
    ramps = tuple(dict.fromkeys(d for t in terms if t.test == "ramp" for d in t.directions))
    mags = tuple(sorted({t.magnitude for t in terms if t.test == "push"}))
    tests = tuple(x for x in ("ramp", "push") if any(t.test == x for t in terms))
    tilts = tuple(sorted({float(t.tilt) for t in terms}))
    grid = dataclasses.replace(
        spec.point_grid(tip), tilts=tilts, episodes=ps.grasps, policy="builtin-hold", replicates=1
    )
    return PerturbGrid(
        grid,
        PerturbSpec(
            tests=tests,
            hold_s=ps.hold_s,
            ramp=RampSpec(
                directions=ramps or ("+X",),
                rate=ps.rate,
                max_force=ps.max_force,
                torque_rate=ps.torque_rate,
                max_torque=ps.max_torque,
            ),
            impulse=ImpulseSpec(),
            push=PushSpec(magnitudes=mags or (0.0,), cap_s=ps.push_cap_s),
        ),
        spec.grid.policy,
    )


def perturb_dir(out: Path, name: str) -> Path:
    from .store import point_dir

    return point_dir(out, name) / "perturb"


def term_values(spec, out: Path, name: str) -> dict[str, dict[str, float]]:
    """Per perturbation term of ``spec``'s objective: {start key ``object|candidate``: value} of point ``name``
    (per grasp, the mean over the term's directions; grasps with no value, e.g. a ramp that never slid for
    ``slip``, are left out). Empty dicts where nothing is journaled yet."""
    from ..perturb.journal import JOURNAL_NAME, read_perturb
    from ..perturb.summary import Cell, Summary

    terms = spec.objective.perturb_terms
    d = perturb_dir(out, name)
    if not terms:
        return {}
    if not (d / JOURNAL_NAME).is_file():
        return {t.name: {} for t in terms}
    header, records = read_perturb(d)
    summ = Summary(header, records)
    out_vals: dict[str, dict[str, float]] = {}
    for t in terms:
        per: dict[str, list[float]] = {}
        for obj in summ.objects:
            for dname in t.directions:
                cell = Cell(obj, float(t.tilt), t.test, dname, t.magnitude)
                for cand, v in summ.values(cell, name, t.summary_metric).items():
                    per.setdefault(f"{obj}|{cand}", []).append(float(v))
        out_vals[t.name] = {k: sum(v) / len(v) for k, v in per.items() if v and all(math.isfinite(x) for x in v)}
    return out_vals


def unit_values(spec, eps: list[dict], pvals: dict[str, dict[str, float]]) -> dict[str, float]:
    """The objective per paired unit of one point: without perturbation terms, per episode (key
    ``object|tilt|candidate``: the same start in the same cell on every point); with them, per start grasp
    (key ``object|candidate``) that has every term: its rotation terms averaged over its episodes plus the
    weighted perturbation values of that grasp (``pvals``: :func:`term_values`)."""
    obj = spec.objective
    cap = spec.grid.episode.cap_s
    eps = [e for e in eps if e["summary"].get("termination") != "skipped" and e.get("candidate") is not None]
    if not obj.perturb_terms:
        return {
            f"{e['object']}|{float(e['tilt']):g}|{e['candidate']}": obj.episode_value(e["summary"], cap) for e in eps
        }
    rot: dict[str, list[float]] = {}
    for e in eps:
        rot.setdefault(f"{e['object']}|{e['candidate']}", []).append(obj.episode_value(e["summary"], cap))
    keys = None
    for t in obj.perturb_terms:
        have = set(pvals.get(t.name, {}))
        keys = have if keys is None else keys & have
    if obj.rotation_terms:
        keys &= set(rot)
    out = {}
    for k in sorted(keys, key=lambda s: (s.split("|")[0], int(s.split("|")[1]))):
        v = sum(rot[k]) / len(rot[k]) if obj.rotation_terms else 0.0
        v += sum(obj.weight(t.name) * pvals[t.name][k] for t in obj.perturb_terms)
        out[k] = v
    return out


def check_journals(spec, out: Path, points) -> None:
    """Before a resumed sweep runs anything: every perturbation journal already in ``OUT/points/`` was written
    for the perturbation settings and terms this sweep asks (EvalError naming the journal otherwise)."""
    from ..experiment.journal import resumable
    from ..perturb.journal import JOURNAL_NAME, PERTURB
    from ..sim.hands import pair_spec

    if not spec.objective.perturb_terms:
        return
    for kx, ky in points:
        try:
            tip = pair_spec(kx, ky)
        except EvalError:
            continue
        d = perturb_dir(out, tip.name)
        if (d / JOURNAL_NAME).exists():
            try:
                resumable(d, point_grid(spec, tip).config_hash(), True, PERTURB)
            except EvalError:
                raise EvalError(
                    f"⟦resume⟧: {d / JOURNAL_NAME} was measured with other perturbation settings or terms; valid: "
                    "the same --perturb-* options and the perturbation terms' tilts and directions of that sweep, "
                    "or another --out"
                ) from None

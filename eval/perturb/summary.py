"""A perturbation journal per fingertip, paired over start grasps: the numbers every table, plot and objective reads.

**Threshold** of a ramp (the load the direction plot and the paper's hypothesis compare): its slip load (first
sustained sliding at the fingertip contacts) where it slid; else its drop load where it left the bound without
sliding first; else the maximum load (the ramp held: a lower bound, counted as *censored*). Unstable ramps and
starts that did not run are left out. Loads in N (forces) or N m (torques); stiffness in N/mm or N m/rad.

Intervals: :func:`eval.experiment.stats.mean_ci` (percentile bootstrap, from 5 values on); tip-vs-tip differences
:func:`eval.experiment.stats.paired_diff` over the candidates both tips played (the same start grasp, the same
seed and pushes).
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from ..experiment.stats import Comparison, binom_ci, mean_ci, paired_diff
from .frames import direction

#: The paper's hypothesis (contact-geometry prior), as pairs: (a, b, expected) with expected ">" (a's Y_c threshold
#: above b's) or "~" (no difference).
HYPOTHESIS_Y = (
    ("aligned", "sphere", ">"),
    ("aligned", "orth", ">"),
    ("flat", "sphere", ">"),
    ("flat", "orth", ">"),
    ("aligned", "flat", "~"),
    ("sphere", "orth", "~"),
)
HYPOTHESIS_TEXT = (
    "zero off-axis curvature (aligned, flat) passively suppresses off-axis (Y_c) disturbances while keeping "
    "task-aligned rolling: Y_c threshold aligned ~ flat > sphere ~ orth; X_c thresholds similar"
)
RUNS = ("held", "dropped", "recovered", "offset")


def threshold(s: dict) -> tuple[float | None, bool]:
    """(threshold load, censored) of a ramp summary (None for unstable or unrun ramps)."""
    if s.get("outcome") not in ("held", "dropped"):
        return None, False
    if s.get("slip_load") is not None:
        return float(s["slip_load"]), False
    if s["outcome"] == "dropped" and s.get("drop_load") is not None:
        return float(s["drop_load"]), False
    return float(s["max_load"]), True


def drop(s: dict) -> tuple[float | None, bool]:
    """(drop load, censored: held to the maximum) of a ramp summary."""
    if s.get("outcome") == "dropped" and s.get("drop_load") is not None:
        return float(s["drop_load"]), False
    if s.get("outcome") == "held":
        return float(s["max_load"]), True
    return None, False


@dataclass(frozen=True)
class Cell:
    """One (object, tilt in deg, test, direction or magnitude) of a run."""

    obj: str
    tilt: float
    test: str
    direction: str
    magnitude: float | None


class Summary:
    """The records of a perturbation journal, indexed by cell and tip: ``values(cell, tip, metric)`` ->
    {candidate: value}. Metrics: ramps ``threshold``, ``drop``, ``stiffness``, ``slip``; impulses ``recovered``,
    ``dropped`` (0/1), ``peak_mm``, ``residual_mm``; pushes ``dropped``, ``time_to_drop_s``, ``rot_turns``,
    ``rot_kept``."""

    def __init__(self, header: dict, records: list[dict]):
        cfg = header["config"]
        self.config = cfg
        self.tips = [t["name"] for t in cfg["fingertips"]]
        self.objects = [o["name"] for o in cfg["objects"]]
        self.tilts = [float(t) for t in cfg["tilts"]]
        self.tests = cfg["perturb"]
        self._by: dict = defaultdict(dict)  # (cell, tip) -> {candidate: summary}
        self.censored: dict = defaultdict(int)
        self.not_run: dict = defaultdict(int)
        self.weights: dict = {}
        for r in records:
            mag = r.get("magnitude")
            cell = Cell(r["object"], float(r["tilt"]), r["test"], r["direction"], mag)
            s = r["summary"]
            if r.get("candidate") is None or s.get("outcome") in ("no_grasp", "skipped"):
                self.not_run[(cell, r["tip"])] += 1
                continue
            self._by[(cell, r["tip"])][int(r["candidate"])] = s
            if s.get("weight_n"):
                self.weights[r["object"]] = float(s["weight_n"])

    def cells(self, test: str, obj: str | None = None, tilt: float | None = None) -> list[Cell]:
        """The cells of ``test`` (in the run's order of objects, tilts, directions / magnitudes)."""
        seen = []
        for cell, _tip in self._by:
            if cell.test == test and (obj is None or cell.obj == obj) and (tilt is None or cell.tilt == tilt):
                if cell not in seen:
                    seen.append(cell)
        order = self._order(test)
        return sorted(
            seen,
            key=lambda c: (
                self.objects.index(c.obj),
                self.tilts.index(c.tilt),
                order.index(c.direction) if c.direction in order else 999,
                c.magnitude or 0.0,
            ),
        )

    def _order(self, test: str) -> list[str]:
        t = self.tests
        if test == "ramp":
            return list(t["ramp"]["directions"])
        if test == "impulse":
            return list(t["impulse"]["directions"])
        return ["random"]

    def raw(self, cell: Cell, tip: str) -> dict:
        """{candidate: summary} of one cell and tip."""
        return self._by.get((cell, tip), {})

    def values(self, cell: Cell, tip: str, metric: str) -> dict[int, float]:
        """{candidate: value} of ``metric`` (None values dropped)."""
        out = {}
        for cand, s in self.raw(cell, tip).items():
            v = self._metric(s, metric)
            if v is not None and math.isfinite(v):
                out[cand] = v
        return out

    @staticmethod
    def _metric(s: dict, metric: str) -> float | None:
        if metric == "threshold":
            return threshold(s)[0]
        if metric == "drop":
            return drop(s)[0]
        if metric == "slip":
            return s.get("slip_load")
        if metric in ("recovered", "dropped"):
            if s.get("outcome") == "unstable":
                return None
            return 1.0 if s.get(metric) or (metric == "dropped" and s.get("outcome") == "dropped") else 0.0
        v = s.get(metric)
        return None if v is None else float(v)

    def n_censored(self, cell: Cell, tip: str) -> int:
        """Ramps of the cell and tip that held to the maximum without sliding (threshold = a lower bound)."""
        return sum(1 for s in self.raw(cell, tip).values() if threshold(s)[1])

    def n_unstable(self, cell: Cell, tip: str) -> int:
        return sum(1 for s in self.raw(cell, tip).values() if s.get("outcome") == "unstable")

    def mean(self, cell: Cell, tip: str, metric: str) -> tuple[int, float, float, float]:
        """(n, mean, CI lo, CI hi) of ``metric`` over the tip's grasps in the cell (CI NaN below 5 values; for
        0/1 metrics the Wilson interval of the rate)."""
        v = list(self.values(cell, tip, metric).values())
        if not v:
            return 0, math.nan, math.nan, math.nan
        if metric in ("recovered", "dropped"):
            lo, hi = binom_ci(int(sum(v)), len(v))
        else:
            lo, hi = mean_ci(v)
        return len(v), float(np.mean(v)), lo, hi

    def paired(self, cell: Cell, a: str, b: str, metric: str) -> Comparison:
        """a - b of ``metric`` over the candidates both tips played in the cell."""
        va, vb = self.values(cell, a, metric), self.values(cell, b, metric)
        shared = sorted(set(va) & set(vb))
        return paired_diff([va[c] for c in shared], [vb[c] for c in shared])

    def angle(self, cell: Cell) -> float | None:
        """The tangent-plane angle (deg) of a ramp cell's direction (None off the plane)."""
        return direction(cell.direction).angle_deg

    def hypothesis(self, obj: str, tilt: float, dname: str) -> dict:
        """The paper's Y_c hypothesis on one object, tilt and direction (``+Y`` or ``-Y``): per pair of
        :data:`HYPOTHESIS_Y` the paired comparison of the thresholds and whether it agrees; ``verdict``:
        ``supported`` (every '>' pair separates positive and no '~' pair separates), ``partly`` (some '>' pairs
        separate positive, none negative), ``contradicted`` (a '>' pair separates negative), ``not resolved``
        (no '>' pair separates), ``not run`` (a tip or the direction is missing)."""
        cell = Cell(obj, float(tilt), "ramp", dname, None)
        rows, pos, neg, same_broken = [], 0, 0, 0
        for a, b, want in HYPOTHESIS_Y:
            if a not in self.tips or b not in self.tips or not self.raw(cell, a) or not self.raw(cell, b):
                return {"verdict": "not run", "rows": []}
            c = self.paired(cell, a, b, "threshold")
            if want == ">":
                pos += c.separates and c.diff > 0
                neg += c.separates and c.diff < 0
                ok = c.separates and c.diff > 0
            else:
                same_broken += c.separates
                ok = not c.separates
            rows.append({"a": a, "b": b, "want": want, "cmp": c, "agrees": bool(ok)})
        n_gt = sum(1 for _a, _b, w in HYPOTHESIS_Y if w == ">")
        if neg:
            verdict = "contradicted"
        elif pos == n_gt and not same_broken:
            verdict = "supported"
        elif pos:
            verdict = "partly"
        else:
            verdict = "not resolved"
        return {"verdict": verdict, "rows": rows}

    def x_similar(self, obj: str, tilt: float, dname: str) -> dict:
        """X_c: whether the cast tips' thresholds are similar along ``dname`` (+X or -X): every paired difference
        among aligned, flat, sphere, orth includes 0. ``pairs``: the ones that differ beyond their CI."""
        cell = Cell(obj, float(tilt), "ramp", dname, None)
        cast = [t for t in ("aligned", "flat", "sphere", "orth") if t in self.tips and self.raw(cell, t)]
        differ = []
        for i, a in enumerate(cast):
            for b in cast[i + 1 :]:
                c = self.paired(cell, a, b, "threshold")
                if c.separates:
                    differ.append((a, b, c))
        return {"tips": cast, "differ": differ, "similar": len(cast) >= 2 and not differ}


def metric_value(summary: Summary, tip: str, name: str) -> tuple[float, int]:
    """One scalar per tip for the sweep's objectives, from a perturbation run: ``name`` is
    ``<metric>_<dir>_<tilt>`` with metric ``threshold``, ``slip``, ``drop``, ``stiffness`` (ramps) and dir a ramp
    direction without its sign meaning both signs averaged (``Y`` = mean of +Y and -Y), e.g. ``slip_Y_90``;
    or ``kept_<M>_<tilt>`` / ``dropped_<M>_<tilt>`` (random pushes of M N). Returns (mean over the tip's grasps
    and the object(s), n); NaN where nothing was measured."""
    parts = name.split("_")
    vals: list[float] = []
    if parts[0] in ("kept", "dropped") and len(parts) == 3:
        metric = "rot_kept" if parts[0] == "kept" else "dropped"
        mag, tilt = float(parts[1]), float(parts[2])
        for obj in summary.objects:
            vals += summary.values(Cell(obj, tilt, "push", "random", mag), tip, metric).values()
    elif len(parts) == 3:
        metric, d, tilt = parts[0], parts[1], float(parts[2])
        names = [d] if d[:1] in "+-" or d.startswith("t") else [f"+{d}", f"-{d}"]
        for obj in summary.objects:
            for nm in names:
                vals += summary.values(Cell(obj, tilt, "ramp", nm, None), tip, metric).values()
    if not vals:
        return math.nan, 0
    return float(np.mean(vals)), len(vals)

"""What a sweep is: the (kx, ky) ranges (1/m), the evaluation every point gets, the objective and, for
``--search``, the Optuna study settings. Everything is parsed and checked here, before any work (EvalError,
one line naming the flag, the value and the valid range).

Curvatures are the fingertip's principal curvatures along X_c (task rolling direction) and Y_c (off-axis),
in 1/m; negative = concave. Every point is a cast fingertip on the preset envelope (:func:`fingertips.custom`),
named ``kx<kx>_ky<ky>`` (:func:`eval.sim.hands.pair_name`), exactly as ``tipcast eval --fingertips KX:KY`` names it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

import numpy as np

import fingertips as ft
from fingertips.common import sha256_json
from fingertips.spec import max_curvature

from ..errors import EvalError, check_int, opt
from ..experiment.spec import GridSpec

SCHEMA = "tipcast.sweep/1"
#: Metrics an objective may weigh, each a per-episode number (the objective of a point is their mean):
#: success (0/1), turns about the task axis, time to termination (s, capped), off-axis drift (rad),
#: mean grasp quality lambda_min(G G^T) (m^2), patch fraction of the contact time (0..1).
METRICS = {"sr": "success (0/1)", "rot": "turns", "ttt": "s", "drift": "rad", "quality": "m^2", "patch": "fraction"}
SAMPLERS = ("tpe", "cmaes")
#: Curvature resolution of searched points (1/m): a sampled value is rounded to it (names stay short and
#: a point asked twice shares its journal).
SEARCH_STEP = 0.1


@dataclass(frozen=True)
class Range:
    """``n`` evenly spaced curvatures from ``lo`` to ``hi`` (1/m); for a search only the bounds count."""

    lo: float
    hi: float
    n: int = 1

    def values(self) -> list[float]:
        if self.n == 1:
            return [self.lo]
        return [float(f"{v:.10g}") for v in np.linspace(self.lo, self.hi, self.n)]

    def to_dict(self) -> dict:
        return {"lo": self.lo, "hi": self.hi, "n": self.n}


def envelope_limits() -> tuple[float, float]:
    """Largest |kx|, |ky| (1/m) the preset envelope admits (exclusive bounds)."""
    return max_curvature(ft.custom(0.0, 0.0))


def parse_range(text: str, what: str, search: bool = False) -> Range:
    """``MIN:MAX:N`` (grid; ``V`` alone = one value) or ``MIN:MAX`` (search) in 1/m, checked against the
    envelope's valid curvature range."""
    limit = dict(zip(("kx", "ky"), envelope_limits()))[what]
    flag = opt(what)
    form = "MIN:MAX" if search else "MIN:MAX:N (or one value)"
    valid = f"{form} in 1/m with MIN <= MAX inside |{what}| < {limit:.1f} 1/m"
    raw = str(text).strip()
    if not raw:
        raise EvalError(f"{flag} = {text!r} is empty; valid: {valid}")
    parts = [p.strip() for p in raw.split(":")]
    if search and len(parts) == 3:
        raise EvalError(f"{flag} = {text!r}: N is for grid sweeps; valid with ⟦search⟧: MIN:MAX in 1/m")
    if len(parts) not in ((2,) if search else (1, 3)) or not all(parts):
        raise EvalError(f"{flag} = {text!r} is not {form}; valid: {valid}")
    try:
        lo, hi = float(parts[0]), float(parts[-1] if len(parts) == 1 else parts[1])
    except ValueError:
        raise EvalError(f"{flag} = {text!r} holds something that is not a number; valid: {valid}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise EvalError(f"{flag} = {text!r} is not finite (NaN or inf); valid: {valid}")
    n = 1
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            raise EvalError(f"{flag} = {text!r}: N = {parts[2]!r} is not a whole number; valid: N >= 1") from None
        if n < 1:
            raise EvalError(f"{flag} = {text!r}: N = {n} points; valid: N >= 1")
        if n > 1000:
            raise EvalError(f"{flag} = {text!r}: N = {n} points; valid: 1 to 1000")
    if lo > hi:
        raise EvalError(f"{flag} = {text!r} is reversed (MIN {lo:g} > MAX {hi:g}); valid: {valid}")
    if n > 1 and lo == hi:
        raise EvalError(f"{flag} = {text!r} is an empty range for N = {n} (MIN = MAX); valid: MIN < MAX, or N = 1")
    if n == 1 and len(parts) == 3 and lo != hi:
        raise EvalError(
            f"{flag} = {text!r}: N = 1 gives one value but MIN != MAX; valid: MIN = MAX (or one value V), or N >= 2"
        )
    if search and not lo < hi:
        raise EvalError(f"{flag} = {text!r} is an empty range (MIN = MAX); valid: MIN < MAX")
    for v in (lo, hi):
        if abs(v) >= limit:
            raise EvalError(
                f"{flag} = {text!r}: {v:g} 1/m is outside the envelope's valid curvature range; "
                f"valid: |{what}| < {limit:.1f} 1/m"
            )
    return Range(lo, hi, n)


@dataclass(frozen=True)
class Objective:
    """A maximised weighted sum of per-episode metrics (:data:`METRICS`) and perturbation metrics
    (:mod:`eval.sweep.perturbation`, e.g. ``slip_Y_90``): ``terms`` = ((weight, metric), ...). ``sr`` alone is the
    success rate, ``rot`` alone the mean turns."""

    terms: tuple[tuple[float, str], ...]

    @property
    def rotation_terms(self) -> tuple[tuple[float, str], ...]:
        """The terms over the rotation episodes (:data:`METRICS`)."""
        return tuple((w, m) for w, m in self.terms if m in METRICS)

    @property
    def perturb_terms(self) -> tuple:
        """The perturbation terms (:class:`eval.sweep.perturbation.PerturbTerm`), in the objective's order."""
        from .perturbation import parse_term

        return tuple(parse_term(m) for _w, m in self.terms if m not in METRICS)

    def weight(self, metric: str) -> float:
        return next(w for w, m in self.terms if m == metric)

    @property
    def binary(self) -> bool:
        """Whether the objective is one weighted 0/1 quantity (a success rate: exact binomial intervals)."""
        if len(self.terms) != 1:
            return False
        m = self.terms[0][1]
        return m == "sr" or (m not in METRICS and self.perturb_terms[0].binary)

    @property
    def text(self) -> str:
        out = []
        for w, m in self.terms:
            sign = "-" if w < 0 else "+"
            mag = abs(w)
            out.append(f"{sign} {'' if mag == 1 else f'{mag:g}*'}{m}")
        s = " ".join(out)
        return s[2:] if s.startswith("+ ") else "-" + s[2:]

    def describe(self) -> str:
        """The objective as a sentence (stated in every summary)."""
        if self.terms == ((1.0, "sr"),):
            return "SR (success rate: held >= 10 s and >= 0.15 turns)"
        if self.terms == ((1.0, "rot"),):
            return "Rot (mean turns about the task axis per episode)"
        if not self.perturb_terms:
            units = ", ".join(f"{m} in {METRICS[m]}" for _w, m in self.terms)
            return f"score = {self.text} (mean over episodes; {units})"
        parts = [f"{m} in {METRICS[m]}" for _w, m in self.rotation_terms]
        parts += [f"{t.name}: {t.describe()}" for t in self.perturb_terms]
        return (
            f"score = {self.text} (mean over the start grasps (object, candidate) that have every term; each "
            f"grasp's rotation terms averaged over its episodes; {'; '.join(parts)})"
        )

    def episode_value(self, summary: dict, cap_s: float) -> float:
        """The rotation terms' part of the objective for one episode summary."""
        v = 0.0
        for w, m in self.rotation_terms:
            v += w * _metric(summary, m, cap_s)
        return v


def _metric(s: dict, m: str, cap_s: float) -> float:
    if m == "sr":
        return float(bool(s["success"]))
    if m == "rot":
        return float(s["rot_turns"])
    if m == "ttt":
        return float(min(s["duration"], cap_s))
    if m == "drift":
        return float(s.get("drift") or 0.0)
    if m == "quality":
        return float(s.get("q_mean") or 0.0)
    p = (s.get("landing") or {}).get("patch_fraction")
    return 0.0 if p is None else float(p)


_TERM = re.compile(r"\s*([+-]?)\s*(?:(\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\.\d+)\s*\*\s*)?([a-z][a-z0-9_.]*)\s*")


def parse_objective(text: str) -> Objective:
    """``sr``, ``rot``, or a weighted sum such as ``sr+0.1*rot``, ``rot-2*drift`` or ``rot+0.2*slip_Y_90`` over
    :data:`METRICS` and the perturbation metrics (:data:`eval.sweep.perturbation.FORMS`)."""
    from .perturbation import FORMS, parse_term

    valid = (
        f"sr, rot, or a weighted sum like sr+0.1*rot over {', '.join(METRICS)} and the perturbation metrics "
        f"{FORMS} (maximised; weights are plain numbers)"
    )
    raw = str(text).strip().lower()
    terms, pos = [], 0
    if not raw:
        raise EvalError(f"⟦objective⟧ = {text!r} is empty; valid: {valid}")
    while pos < len(raw):
        m = _TERM.match(raw, pos)
        if not m or m.end() == pos or (terms and not m.group(1)):
            raise EvalError(f"⟦objective⟧ = {text!r} is not known; valid: {valid}")
        sign, weight, name = m.groups()
        if name not in METRICS:
            term = parse_term(name)
            if term is None:
                raise EvalError(f"⟦objective⟧ = {text!r}: {name!r} is not a metric; valid: {valid}")
            name = term.name
        w = (-1.0 if sign == "-" else 1.0) * (float(weight) if weight else 1.0)
        if not math.isfinite(w) or w == 0:
            raise EvalError(f"⟦objective⟧ = {text!r}: weight {w:g} of {name}; valid: a finite non-zero weight")
        if any(n == name for _w, n in terms):
            raise EvalError(f"⟦objective⟧ = {text!r} weighs {name} twice; valid: each metric once")
        terms.append((w, name))
        pos = m.end()
    return Objective(tuple(terms))


@dataclass(frozen=True)
class SearchSpec:
    """An adaptive study (Optuna, ask-and-tell): ``trials`` points, ``sampler`` (tpe | cmaes), ``batch`` points
    evaluated together, successive halving on episodes per cell from ``min_episodes`` up by factor ``eta`` to
    the sweep's episodes (a point the pruner stops at a rung keeps the episodes it got)."""

    trials: int = 16
    sampler: str = "tpe"
    batch: int = 2
    min_episodes: int = 1
    eta: int = 2

    def rungs(self, episodes: int) -> list[int]:
        """Episodes per cell after each rung: min_episodes * eta^k, capped at (and ending with) ``episodes``."""
        out, e = [], self.min_episodes
        while e < episodes:
            out.append(e)
            e *= self.eta
        return out + [episodes]

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep over (kx, ky) in 1/m. ``grid``: the evaluation every point gets (objects, tilts, episodes per
    cell, seed, policy, episode and physics settings, grasp-cache settings) as a GridSpec whose fingertips are
    replaced per point (:meth:`point_grid`); ``search``: None for a grid sweep; ``molds``: the mold parameters
    the feasibility checks use (:class:`molds.MoldParams`)."""

    kx: Range
    ky: Range
    grid: GridSpec
    objective: Objective = Objective(((1.0, "sr"),))
    search: SearchSpec | None = None
    molds: object = None
    #: how the objective's perturbation terms are measured (:class:`eval.sweep.perturbation.PerturbSettings`)
    perturb: object = None

    @property
    def mode(self) -> str:
        return "grid" if self.search is None else "search"

    def points(self) -> list[tuple[float, float]]:
        """The grid's (kx, ky) points (1/m): rows of constant ky (ascending), kx ascending within a row."""
        return [(kx, ky) for ky in self.ky.values() for kx in self.kx.values()]

    def point_grid(self, spec: ft.FingertipSpec) -> GridSpec:
        """The evaluation grid of one point (its own journal)."""
        return dataclasses.replace(self.grid, fingertips=(spec,), hands=())

    def config(self) -> dict:
        """JSON-able description; its hash guards ``--resume``. The grid mode leaves the objective out (a
        resumed grid sweep may rank its points by another objective); a search optimises it, so it is in, but
        not its number of trials (a resumed study may go on for more)."""
        grid = self.grid.config()
        grid.pop("fingertips")
        return {
            "schema": SCHEMA,
            "mode": self.mode,
            "kx": self.kx.to_dict(),
            "ky": self.ky.to_dict(),
            "evaluation": grid,
            "molds": self.molds.to_dict(),
            "envelope": {k: v for k, v in ft.custom(0.0, 0.0).to_dict().items() if k not in ("name", "kx", "ky")},
            **(
                {
                    "search": {k: v for k, v in self.search.to_dict().items() if k != "trials"},
                    "objective": self.objective.text,
                    **({"perturb": self.perturb.to_dict()} if self.objective.perturb_terms and self.perturb else {}),
                }
                if self.search
                else {}
            ),
        }

    def config_hash(self) -> str:
        return sha256_json(self.config())


def make_sweep(
    *,
    kx: str,
    ky: str,
    objects: str = "cylinder",
    tilts: str = "0,90,180",
    episodes: int = 4,
    seed: int = 0,
    policy: str = "builtin",
    cap_s: float = 35.0,
    direction: int = 1,
    task_axis: str = "0,-1,0",
    randomize: bool = False,
    cache_candidates: int = 8,
    cache_dir: str | None = None,
    objective: str = "sr",
    search: bool = False,
    trials: int = 16,
    sampler: str = "tpe",
    batch: int = 2,
    min_episodes: int = 1,
    eta: int = 2,
    bed_mm: str = "180",
    perturb: dict | None = None,
) -> SweepSpec:
    """A SweepSpec from CLI-style options, by keyword (curvature ranges in 1/m, tilts in degrees, cap in s).
    Nothing is written; every option is checked here whatever the sweep later skips (the policy file is loaded,
    the print bed must hold the molds of the envelope): a bad one raises EvalError naming its option
    (:func:`eval.errors.opt`). ``perturb``: keyword arguments of :class:`eval.sweep.perturbation.PerturbSettings`
    (CLI ``--perturb-*``), for perturbation terms."""
    import molds
    from molds.layout import check_bed_floor

    from ..api import make_grid
    from ..policies import load_policy
    from .perturbation import PerturbSettings

    rx, ry = parse_range(kx, "kx", search), parse_range(ky, "ky", search)
    obj = parse_objective(objective)
    grid = make_grid(  # its fingertip is the ranges' lower corner; every point replaces it (SweepSpec.point_grid)
        fingertips=f"{rx.lo!r}:{ry.lo!r}",
        objects=objects,
        tilts=tilts,
        episodes=episodes,
        seed=seed,
        policy=policy,
        cap_s=cap_s,
        direction=direction,
        task_axis=task_axis,
        randomize=randomize,
        grasp_cache=True,
        cache_candidates=cache_candidates,
        cache_dir=cache_dir,
    )
    load_policy(grid.policy, direction=grid.episode.direction)  # a missing or damaged file: refused now
    if not search and rx.n * ry.n > 10000:
        raise EvalError(f"{opt('kx')}/{opt('ky')}: {rx.n} x {ry.n} = {rx.n * ry.n} points; valid: at most 10000")
    # the search's options are checked without --search too: nothing typed is ignored unchecked
    check_int(trials, opt("trials"), 1, 10000)
    if sampler not in SAMPLERS:
        raise EvalError(f"{opt('sampler')} = {sampler!r}; valid: {', '.join(SAMPLERS)}")
    check_int(batch, opt("batch"), 1, 256)
    if not (1 <= min_episodes <= episodes):
        raise EvalError(f"{opt('min_episodes')} = {min_episodes}; valid: 1..{episodes} ({opt('episodes')})")
    check_int(eta, opt("eta"), 2, 10)
    spec_search = SearchSpec(trials, sampler, batch, min_episodes, eta) if search else None
    try:
        params = molds.params_from_cli(bed_mm=bed_mm)
        check_bed_floor(ft.custom(0.0, 0.0), params)
    except molds.MoldError as exc:
        raise EvalError(f"{opt('bed_mm')}: {exc}") from None
    settings = PerturbSettings(**(perturb or {}))
    if obj.perturb_terms:
        _check_perturb(settings)
    return SweepSpec(rx, ry, grid, obj, spec_search, params, settings)


def _check_perturb(settings) -> None:
    """The ramp settings checked as ``tipcast perturb`` checks them, under the sweep's flag names."""
    from ..perturb.spec import PushSpec, RampSpec

    try:
        RampSpec(
            directions=("+X", "+RX"),
            rate=settings.rate,
            max_force=settings.max_force,
            torque_rate=settings.torque_rate,
            max_torque=settings.max_torque,
        )
        PushSpec(cap_s=settings.push_cap_s)
        if not (0.0 <= settings.hold_s <= 10.0):
            raise EvalError(f"⟦hold_s⟧ = {settings.hold_s:g} s; valid: [0, 10] s")
    except EvalError as exc:
        raise EvalError(exc.args[0].replace("⟦", "⟦perturb_")) from None

"""What a perturbation run is: the three tests' settings (:class:`RampSpec`, :class:`ImpulseSpec`,
:class:`PushSpec`, together :class:`PerturbSpec`) and the grid they run on (:class:`PerturbGrid`).

SI inside: N, N m, N s, m, rad, s. Every spec is frozen and validated in its constructor; a bad value raises
EvalError naming the CLI flag (in the flag's own unit), the value and the valid range. A run's configuration
(:meth:`PerturbGrid.config`) is the journal's header; its hash guards ``--resume``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import EvalError
from ..experiment.seeding import SEEDING
from ..experiment.spec import GridSpec
from .frames import Direction, direction, parse_directions
from .keys import record_key, start_key

#: The longest ramp accepted (s of simulated time from zero to the maximum load): a slower ramp, or one whose
#: maximum load is unbounded, "never ends" and is refused.
MAX_RAMP_S = 120.0
#: The tests a run may name (``--tests``).
TESTS = ("ramp", "impulse", "push")
#: How the tests are seeded (in the configuration, so --resume never mixes schemes).
PERTURB_SEEDING = SEEDING + "; random pushes from (episode seed, magnitude index)"


def _check(flag: str, value, lo: float, hi: float, unit: str, scale: float = 1.0, open_lo: bool = False) -> None:
    """EvalError unless lo (<) <= value <= hi; the message in the flag's unit (value and bounds x ``scale``)."""
    v = value
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    ok = ok and (v > lo if open_lo else v >= lo) and v <= hi
    if not ok:
        shown = v * scale if isinstance(v, (int, float)) and not isinstance(v, bool) else v
        left = "(" if open_lo else "["
        raise EvalError(f"{flag} = {shown:g} {unit}; valid: {left}{lo * scale:g}, {hi * scale:g}] {unit}".strip())


def _names(dirs) -> tuple[str, ...]:
    return tuple(d.name for d in dirs)


@dataclass(frozen=True)
class RampSpec:
    """Slow ramps: the load grows at ``rate`` (N/s; torques ``torque_rate``, N m/s) from 0 until the object leaves
    the displacement bound (its CoM ``bound`` m from where the ramp started, or turned ``bound_angle`` rad) or
    the load reaches ``max_force`` (N; ``max_torque``, N m). ``directions``: names (:mod:`.frames`).

    Measured per ramp: the load-displacement curve (CoM displacement along the push, m; for torques the rotation
    about the push axis, rad), the small-load stiffness (least-squares line through the origin of displacement
    against load over the samples with load <= ``fit_fraction`` x the ramp's end load, the slip load where
    there is one, else the drop load, else the maximum: N/m, N m/rad), the slip load and the drop load.

    **Slip** (the first *sustained* sliding at the fingertip contacts): over each control period the material
    points of the object and of the fingertip that touched at its start are followed with their bodies; their
    tangential separation (projected off the contact normal) over the period, divided by it, is that contact's
    slip speed; the grip's slip speed is the mean over the fingertip-object contacts weighted by their normal
    forces (rolling separates touching points only to second order). The slip load is the load of the first of
    ``ceil(slip_sustain / control period)`` consecutive periods whose slip speed is at least ``slip_speed``
    (m/s): sliding sustained for at least ``slip_sustain`` s (0.1 s by default: two 50 ms periods at 20 Hz)."""

    directions: tuple[str, ...] = _names(parse_directions("tangent12,+Z,-Z,+RX,+RY,+RZ"))
    rate: float = 15.0
    torque_rate: float = 0.4
    max_force: float = 40.0
    max_torque: float = 1.0
    bound: float = 0.010
    bound_angle: float = math.radians(20.0)
    fit_fraction: float = 0.25
    slip_speed: float = 0.002
    slip_sustain: float = 0.1

    def __post_init__(self):
        if not self.directions:
            raise EvalError("⟦directions⟧ is empty; valid: at least one direction")
        for n in self.directions:
            direction(n)
        _check("⟦rate_n_per_s⟧", self.rate, 0.0, 1000.0, "N/s", open_lo=True)
        _check("⟦torque_rate_nm_per_s⟧", self.torque_rate, 0.0, 100.0, "N m/s", open_lo=True)
        _check("⟦max_force_n⟧", self.max_force, 0.0, 1000.0, "N", open_lo=True)
        _check("⟦max_torque_nm⟧", self.max_torque, 0.0, 100.0, "N m", open_lo=True)
        _check("⟦bound_mm⟧", self.bound, 0.0005, 0.08, "mm", 1e3)
        _check("⟦bound_deg⟧", self.bound_angle, math.radians(1.0), math.radians(90.0), "deg", 180.0 / math.pi)
        _check("⟦fit_fraction⟧", self.fit_fraction, 0.05, 1.0, "")
        _check("⟦slip_speed_mm_per_s⟧", self.slip_speed, 0.0, 1.0, "mm/s", 1e3, open_lo=True)
        _check("⟦slip_sustain_s⟧", self.slip_sustain, 0.0, 2.0, "s", open_lo=True)
        dirs = [direction(n) for n in self.directions]
        if any(not d.torque for d in dirs) and self.max_force / self.rate > MAX_RAMP_S:
            raise EvalError(
                f"⟦max_force_n⟧ / ⟦rate_n_per_s⟧ = {self.max_force:g} N / {self.rate:g} N/s = "
                f"{self.max_force / self.rate:g} s: the ramp never ends; valid: at most {MAX_RAMP_S:g} s per ramp"
            )
        if any(d.torque for d in dirs) and self.max_torque / self.torque_rate > MAX_RAMP_S:
            raise EvalError(
                f"⟦max_torque_nm⟧ / ⟦torque_rate_nm_per_s⟧ = {self.max_torque:g} N m / {self.torque_rate:g} N m/s "
                f"= {self.max_torque / self.torque_rate:g} s: the ramp never ends; valid: at most {MAX_RAMP_S:g} s "
                "per ramp"
            )

    def dirs(self) -> tuple[Direction, ...]:
        return tuple(direction(n) for n in self.directions)

    def longest_s(self) -> float:
        """The longest ramp's duration (s) if it never leaves the bound."""
        return max(
            (self.max_torque / self.torque_rate if d.torque else self.max_force / self.rate) for d in self.dirs()
        )


@dataclass(frozen=True)
class ImpulseSpec:
    """Impulses: a force pulse of impulse J (N s, each of ``impulses``) along each of ``directions`` (forces only),
    held for one control period of the hold policy (50 ms at 20 Hz: force = J / period), then ``observe_s`` s
    of the hold. Measured: the peak CoM displacement from where it started (m), the residual offset at the end
    (m), dropped (the episode ended, or the residual exceeds the ramps' bound) or recovered (residual at most
    ``recover`` m)."""

    directions: tuple[str, ...] = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
    impulses: tuple[float, ...] = (0.2, 0.4, 0.8)
    observe_s: float = 1.0
    recover: float = 0.002

    def __post_init__(self):
        if not self.directions:
            raise EvalError("⟦impulse_directions⟧ is empty; valid: at least one direction")
        for n in self.directions:
            if direction(n).torque:
                raise EvalError(
                    f"⟦impulse_directions⟧: {n!r} is a torque; valid: force directions (+X, -X, +Y, -Y, +Z, -Z, tA)"
                )
        if not self.impulses:
            raise EvalError("⟦impulses_n_s⟧ is empty; valid: at least one impulse")
        for j in self.impulses:
            _check("⟦impulses_n_s⟧", j, 0.0, 10.0, "N s", open_lo=True)
        if len(set(self.impulses)) != len(self.impulses):
            raise EvalError(f"⟦impulses_n_s⟧ = {','.join(f'{j:g}' for j in self.impulses)} repeats a value")
        _check("⟦observe_s⟧", self.observe_s, 0.05, 10.0, "s")
        _check("⟦recover_mm⟧", self.recover, 0.0, 0.08, "mm", 1e3)

    def dirs(self) -> tuple[Direction, ...]:
        return tuple(direction(n) for n in self.directions)


@dataclass(frozen=True)
class PushSpec:
    """The paper's random pushes while the gait (``push_policy`` of the grid) turns the object, for ``cap_s`` s
    from the start grasp, per push magnitude M (N, each of ``magnitudes``; 0 is the unpushed baseline, always
    run): every ``interval`` s (0.05, the paper's) the force decays by ``decay`` (0.9, the paper's) and, with
    probability ``prob``, is replaced by M along a direction drawn uniformly on the sphere (world frame). The
    paper gives the interval and the decay, not the probability; 0.25 is HORA's (the code the paper builds on).
    Measured: time to drop (the evaluation's fall / displacement ends; s), turns about the task axis and the
    rotation kept (turns / the same grasp's unpushed turns)."""

    magnitudes: tuple[float, ...] = (0.0, 1.0, 2.0, 4.0)
    cap_s: float = 10.0
    interval: float = 0.05
    decay: float = 0.9
    prob: float = 0.25

    def __post_init__(self):
        if not self.magnitudes:
            raise EvalError("⟦push_n⟧ is empty; valid: at least one magnitude")
        for m in self.magnitudes:
            _check("⟦push_n⟧", m, 0.0, 100.0, "N")
        if len(set(self.magnitudes)) != len(self.magnitudes):
            raise EvalError(f"⟦push_n⟧ = {','.join(f'{m:g}' for m in self.magnitudes)} repeats a value")
        if 0.0 not in self.magnitudes:
            object.__setattr__(self, "magnitudes", (0.0, *self.magnitudes))
        object.__setattr__(self, "magnitudes", tuple(sorted(float(m) for m in self.magnitudes)))
        _check("⟦push_cap_s⟧", self.cap_s, 0.5, 120.0, "s")
        _check("⟦push_interval_s⟧", self.interval, 0.001, 10.0, "s")
        _check("⟦push_decay⟧", self.decay, 0.0, 1.0, "")
        _check("⟦push_prob⟧", self.prob, 0.0, 1.0, "")


@dataclass(frozen=True)
class PerturbSpec:
    """Which tests run (``tests``, a subset of :data:`TESTS`) and how: the start is held ``hold_s`` s (after the
    episode's settle) by the grid's hold policy before a ramp or an impulse; :class:`RampSpec`,
    :class:`ImpulseSpec`, :class:`PushSpec`."""

    tests: tuple[str, ...] = TESTS
    hold_s: float = 0.5
    ramp: RampSpec = field(default_factory=RampSpec)
    impulse: ImpulseSpec = field(default_factory=ImpulseSpec)
    push: PushSpec = field(default_factory=PushSpec)

    def __post_init__(self):
        if not self.tests:
            raise EvalError(f"⟦tests⟧ is empty; valid: a comma list of {', '.join(TESTS)}")
        for t in self.tests:
            if t not in TESTS:
                raise EvalError(f"⟦tests⟧: {t!r} is not a test; valid: {', '.join(TESTS)}")
        if len(set(self.tests)) != len(self.tests):
            raise EvalError(f"⟦tests⟧ = {','.join(self.tests)} repeats a test")
        object.__setattr__(self, "tests", tuple(t for t in TESTS if t in self.tests))
        _check("⟦hold_s⟧", self.hold_s, 0.0, 10.0, "s")

    def to_dict(self) -> dict:
        def fields(o) -> dict:
            return {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(o).items()}

        return {
            "tests": list(self.tests),
            "hold_s": self.hold_s,
            "ramp": fields(self.ramp),
            "impulse": fields(self.impulse),
            "push": fields(self.push),
        }

    @classmethod
    def from_dict(cls, d: dict) -> PerturbSpec:
        """Inverse of :meth:`to_dict`."""

        def tup(x: dict) -> dict:
            return {k: (tuple(v) if isinstance(v, list) else v) for k, v in x.items()}

        return cls(
            tests=tuple(d["tests"]),
            hold_s=d["hold_s"],
            ramp=RampSpec(**tup(d["ramp"])),
            impulse=ImpulseSpec(**tup(d["impulse"])),
            push=PushSpec(**tup(d["push"])),
        )


@dataclass(frozen=True)
class StartTask:
    """One start of a perturbation grid: cell (fingertip, object, tilt in deg) and grasp index (the i-th grasp
    dealt to the fingertip in the cell, :func:`eval.experiment.seeding.dealt`)."""

    tip: str
    obj: str
    tilt: float
    index: int

    @property
    def key(self) -> str:
        return start_key(self.tip, self.obj, self.tilt, self.index)


@dataclass(frozen=True)
class PerturbGrid:
    """A perturbation run: the cells and start grasps of ``grid`` (an evaluation grid: fingertips, objects, tilts,
    ``episodes`` = start grasps per cell, seed, the hold ``policy``, episode and physics settings, grasp caches;
    its starts are dealt exactly as ``tipcast eval`` deals its episodes), the tests (``tests``) and the policy that
    turns the object under the random pushes (``push_policy``)."""

    grid: GridSpec
    tests: PerturbSpec = field(default_factory=PerturbSpec)
    push_policy: str = "builtin"

    def __post_init__(self):
        if self.grid.replicates != 1:
            raise EvalError("a perturbation grid has no replicates; valid: ⟦grasps⟧ N distinct start grasps")

    def config(self) -> dict:
        """JSON-able description: the evaluation grid's configuration plus the tests (the journal header)."""
        from ..policies import policy_digest

        return {
            **self.grid.config(),
            "kind": "perturb",
            "perturb": self.tests.to_dict(),
            "push_policy": self.push_policy,
            "push_policy_sha256": policy_digest(self.push_policy),
            "seeding": PERTURB_SEEDING,
        }

    def config_hash(self) -> str:
        from fingertips.common import sha256_json

        return sha256_json(self.config())

    def starts(self) -> list[StartTask]:
        """Every start, in table order (fingertip, object, tilt, grasp index)."""
        g = self.grid
        return [
            StartTask(s.name, o.name, float(t), i)
            for s in g.fingertips
            for o in g.objects
            for t in g.tilts
            for i in range(g.episodes)
        ]

    def record_keys(self, start: StartTask) -> list[str]:
        """The journal keys one start produces, in order (see :func:`eval.perturb.keys.record_key`)."""
        t = self.tests
        keys = []
        if "ramp" in t.tests:
            keys += [record_key(start, "ramp", n, None) for n in t.ramp.directions]
        if "impulse" in t.tests:
            keys += [record_key(start, "impulse", n, j) for n in t.impulse.directions for j in t.impulse.impulses]
        if "push" in t.tests:
            keys += [record_key(start, "push", "random", m) for m in t.push.magnitudes]
        return keys


def perturb_grid_from_config(cfg: dict, cache_dir: str | None = None) -> PerturbGrid:
    """Inverse of :meth:`PerturbGrid.config`."""
    from ..experiment.spec import grid_from_config

    return PerturbGrid(
        grid_from_config(cfg, cache_dir),
        PerturbSpec.from_dict(cfg["perturb"]),
        cfg["push_policy"],
    )

"""``tipcast perturb``'s options (:class:`PerturbOptions`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path

#: The fields that configure the run itself rather than its grid (:func:`eval.perturb.options.make_perturb_grid`).
_RUN = ("out", "workers", "executor", "address", "resume", "no_plots", "hand")


@dataclass(frozen=True)
class PerturbOptions:
    """``tipcast perturb``: the grid (fingertip items, objects, tilts in deg, start grasps, seeds, policies), the
    tests in the units their names say (N, N s, N m, mm, deg, s), and the run (``out``, ``resume``, ``workers``,
    ``executor``, Ray ``address``, plots). The constructor checks all of it and every path the run writes
    (:func:`eval.perturb.api.check_run`); nothing is written."""

    out: str
    fingertips: str | None = None
    hand: tuple[str, ...] = ()
    objects: str = "cylinder"
    tilts: str = "0,90,180"
    grasps: int = 10
    seed: int = 0
    policy: str = "builtin-hold"
    push_policy: str = "builtin"
    tests: str = "ramp,impulse,push"
    directions: str = "tangent12,+Z,-Z,+RX,+RY,+RZ"
    impulse_directions: str = "axes"
    rate_n_per_s: float = 15.0
    torque_rate_nm_per_s: float = 0.4
    max_force_n: float = 40.0
    max_torque_nm: float = 1.0
    bound_mm: float = 10.0
    bound_deg: float = 20.0
    slip_speed_mm_per_s: float = 2.0
    slip_sustain_s: float = 0.1
    hold_s: float = 0.5
    impulses_n_s: str = "0.2,0.4,0.8"
    observe_s: float = 1.0
    push_n: str = "0,1,2,4"
    push_cap_s: float = 10.0
    push_prob: float = 0.25
    workers: int = 2
    executor: str = "process"
    address: str | None = None
    resume: bool = False
    cache_candidates: int = 1000
    cache_seed: int = 0
    cache_dir: str | None = None
    no_plots: bool = False
    pgrid: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from ..perturb.api import check_run
        from ..perturb.options import make_perturb_grid

        object.__setattr__(self, "hand", tuple(self.hand or ()))
        grid_options = {f.name: getattr(self, f.name) for f in fields(self) if f.init and f.name not in _RUN}
        pgrid = make_perturb_grid(**grid_options, hands=self.hand)
        check_run(pgrid, self.out, self.resume, self.workers, self.executor, self.address)
        object.__setattr__(self, "pgrid", pgrid)

    def run(
        self,
        on_start: Callable[[int, int], None] | None = None,
        on_cache: Callable[[str], None] | None = None,
        on_record: Callable[[dict], None] | None = None,
    ) -> tuple[list[str], list[Path]]:
        """Run the tests into ``out``, then the report (:func:`eval.perturb.api.perturb`)."""
        from ..perturb.api import perturb

        return perturb(
            self.pgrid,
            self.out,
            resume=self.resume,
            workers=self.workers,
            executor=self.executor,
            address=self.address,
            on_start=on_start,
            on_cache=on_cache,
            on_record=on_record,
            plots=not self.no_plots,
        )

"""``tipcast sweep``'s options (:class:`SweepOptions`)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

#: The fields that configure the run itself rather than the sweep (:func:`eval.sweep.options.make_sweep`).
_RUN = ("out", "workers", "executor", "address", "resume", "no_plots")
#: The fields of the perturbation terms' measurement -> :class:`eval.sweep.perturbation.PerturbSettings`'s.
_PERTURB = {
    "perturb_grasps": "grasps",
    "perturb_rate_n_per_s": "rate",
    "perturb_max_force_n": "max_force",
    "perturb_max_torque_nm": "max_torque",
}


@dataclass(frozen=True)
class SweepOptions:
    """``tipcast sweep``: the (kx, ky) ranges (1/m), the evaluation every point gets, the objective, the search
    settings (checked with or without ``search``), the measurement of perturbation terms (``perturb_*``: start
    grasps, ramp rate N/s, largest force N and torque N m), the policy (its file loaded), the print bed of the mold
    check (mm; it must hold the molds of the envelope) and the run (``out``, ``resume``, ``workers``,
    ``executor``, ``address``, plots). The constructor checks all of it and every path the run writes
    (:func:`eval.sweep.check_sweep`); nothing is written."""

    out: str
    kx: str
    ky: str
    objects: str = "cylinder"
    tilts: str = "0,90,180"
    episodes: int = 4
    objective: str = "sr"
    search: bool = False
    trials: int = 16
    sampler: str = "tpe"
    batch: int = 2
    min_episodes: int = 1
    eta: int = 2
    policy: str = "builtin"
    seed: int = 0
    cap_s: float = 35.0
    direction: int = 1
    task_axis: str = "0,-1,0"
    randomize: bool = False
    cache_candidates: int = 8
    cache_dir: str | None = None
    bed_mm: str = "180"
    perturb_grasps: int = 4
    perturb_rate_n_per_s: float = 15.0
    perturb_max_force_n: float = 20.0
    perturb_max_torque_nm: float = 0.5
    workers: int = 2
    executor: str = "process"
    address: str | None = None
    resume: bool = False
    no_plots: bool = False
    spec: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from ..sweep import check_sweep, make_sweep

        skip = (*_RUN, *_PERTURB)
        spec = make_sweep(
            **{f.name: getattr(self, f.name) for f in fields(self) if f.init and f.name not in skip},
            perturb={key: getattr(self, name) for name, key in _PERTURB.items()},
        )
        check_sweep(spec, self.out, self.resume, self.workers, self.executor, self.address)
        object.__setattr__(self, "spec", spec)

    def run(self, hooks=None):
        """Run the sweep into ``out``, then its report and best design (:func:`eval.sweep.sweep`): (lines, run)."""
        from ..sweep import sweep

        return sweep(
            self.spec,
            self.out,
            resume=self.resume,
            workers=self.workers,
            executor=self.executor,
            address=self.address,
            hooks=hooks,
            plots=not self.no_plots,
        )

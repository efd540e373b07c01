"""``tipcast policy tune / train / study``'s options (:class:`TuneOptions`, :class:`TrainOptions`,
:class:`StudyOptions`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import EvalError, opt


@dataclass(frozen=True)
class TuneOptions:
    """``tipcast policy tune``: CMA-ES ``seed``, candidate evaluations per direction (None: the shipped budget),
    scoring ``workers`` and the output policy JSON ``out`` (required; never the shipped file). Checked here
    (:func:`eval.policies.tuning.check_request`)."""

    out: Path
    seed: int = 0
    evals: int | None = None
    workers: int = 2
    config: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from ..policies import tuning

        object.__setattr__(self, "config", tuning.check_request(self.seed, self.evals, self.workers, self.out))

    def run(self, log=print, tick=None) -> dict:
        """Tune and write the policy file (:func:`eval.policies.tuning.tune`); returns its document."""
        from ..policies import tuning

        return tuning.tune(seed=self.seed, out=self.out, evals=self.evals, workers=self.workers, log=log, tick=tick)


@dataclass(frozen=True)
class TrainOptions:
    """``tipcast policy train``: the run folder ``out`` (``resume`` it), the fingertip item and object trained on,
    the reward (``gq`` and the weights, None = default), the env-step budget ``steps``, ``seed``, the residual base
    gait, the environments (``workers``, ``envs_per_worker``), the cap (s) and the action scales (rad). The
    constructor builds the run's :class:`eval.rl.train.TrainConfig` and checks the folder
    (:func:`eval.rl.train.check_train`): nothing is trained or written."""

    out: str
    fingertip: str = "stock"
    object: str = "cylinder"
    gq: bool = True
    steps: int = 1_000_000
    seed: int = 0
    residual: str | None = None
    resume: bool = False
    workers: int = 2
    envs_per_worker: int = 8
    cap_s: float = 20.0
    action_scale: float = 0.4
    residual_scale: float = 0.1
    alpha_par: float | None = None
    alpha_perp: float | None = None
    beta_gq: float | None = None
    lambda_vel: float | None = None
    lambda_pose: float | None = None
    lambda_tau: float | None = None
    lambda_work: float | None = None
    drop_penalty: float | None = None
    config: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from ..rl.ppo import PPOSettings
        from ..rl.settings import WEIGHTS, EnvSettings, RewardWeights
        from ..rl.train import TrainConfig, check_train

        weights = {k: getattr(self, k) for k in WEIGHTS if getattr(self, k) is not None}
        env = EnvSettings(
            fingertip=self.fingertip,
            object=self.object,
            cap_s=self.cap_s,
            action_scale=self.action_scale,
            residual=self.residual,
            residual_scale=self.residual_scale,
            reward=RewardWeights(gq=self.gq, **weights),
        )
        cfg = TrainConfig(
            env=env,
            ppo=PPOSettings(workers=self.workers, envs_per_worker=self.envs_per_worker),
            steps=self.steps,
            seed=self.seed,
        )
        check_train(cfg, self.out, self.resume)
        object.__setattr__(self, "config", cfg)

    def run(self, on_progress=None, log=print):
        """Train (:func:`eval.rl.train.train`); returns its :class:`eval.rl.train.TrainResult`."""
        from ..rl.train import train

        return train(self.config, self.out, resume=self.resume, on_progress=on_progress, log=log)


@dataclass(frozen=True)
class StudyOptions:
    """``tipcast policy study``: the study folder ``out``, env steps per run, the training ``seeds`` (comma list),
    the ``residual`` base gait (``none``: from scratch), ``workers``, and the swap evaluation (fingertip items,
    tilts in deg, episodes; on ``executor``: process, or Ray at ``address``), checked with or without
    ``skip_eval``. The constructor builds the :class:`eval.rl.study.StudyConfig` (every run's settings and the
    evaluation grid) and checks ``out``, every run and evaluation folder in it, the executor and the address
    (:func:`eval.rl.study.check_study`): nothing is trained or written."""

    out: str
    steps: int = 100_000
    seeds: str = "0,1,2"
    residual: str = "builtin"
    workers: int = 2
    fingertips: str = "stock,flat,sphere,aligned,orth"
    tilts: str = "0,45,90,180"
    episodes: int = 10
    skip_eval: bool = False
    executor: str = "process"
    address: str | None = None
    config: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        from ..experiment.options import parse_list, parse_tilts
        from ..rl.study import StudyConfig, check_study

        try:
            seeds = tuple(int(x) for x in parse_list(self.seeds, "seeds"))
        except ValueError:
            raise EvalError(f"{opt('seeds')} = {self.seeds!r}; valid: comma-separated integers like 0,1,2") from None
        cfg = StudyConfig(
            steps=self.steps,
            seeds=seeds,
            residual=None if self.residual == "none" else self.residual,
            workers=self.workers,
            fingertips=tuple(parse_list(self.fingertips, "fingertips")),
            tilts=parse_tilts(self.tilts),
            episodes=self.episodes,
        )
        check_study(cfg, self.out, not self.skip_eval, self.executor, self.address)
        object.__setattr__(self, "config", cfg)

    def run(self, log=print) -> Path:
        """Run the study (:func:`eval.rl.study.run_study`); returns its summary file."""
        from ..rl.study import run_study

        return run_study(
            self.config,
            self.out,
            log=log,
            evaluate_policies=not self.skip_eval,
            executor=self.executor,
            address=self.address,
        )

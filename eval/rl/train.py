"""``tipcast policy train``: PPO on the rotation environment, learning curves, checkpoints, resume and export.

Run folder ``OUT`` (every path checked before anything is written):

- ``run.json``: the configuration (:class:`TrainConfig` less the step budget), its hash, library versions;
  ``--resume`` continues only a folder whose hash matches (the budget ``--steps`` may grow).
- ``curves.csv``: one row per PPO update: env steps, wall time, episodes finished, mean return / length /
  turns, success rate and its curriculum EMA, stage and orientation bound, mean weighted reward terms, lambda_min,
  losses, action std, collection and update seconds.
- ``checkpoint.msgpack`` + ``checkpoint.json``: networks, optimisers, scalers and the trainer's counters and
  curriculum, written atomically every ``checkpoint_s`` seconds and at the end, committed so that a kill at any
  moment leaves a pair that resumes (the new state goes to ``checkpoint.next.msgpack`` until the metadata naming
  its sha256 is written, then takes the old one's place).
- ``policy.npz`` + ``provenance.json``: the exported actor (:mod:`eval.rl.export`), loadable by
  ``tipcast eval --policy OUT/policy.npz``.
- ``.tipcast``: the ownership marker (kind "policy-training"), refreshed with every checkpoint.

A folder holding anything else is refused; an existing run is continued only with ``--resume``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fingertips.common import atomic_write_bytes, json_bytes, sha256_json

from ..errors import EvalError, check_seed
from .curriculum import Curriculum
from .ppo import PPOSettings
from .settings import CurriculumSettings, EnvSettings

KIND = "policy-training"
RUN_FILE, CURVES, CKPT, CKPT_META, POLICY = (
    "run.json",
    "curves.csv",
    "checkpoint.msgpack",
    "checkpoint.json",
    "policy.npz",
)
#: The next checkpoint's state while it is being committed (:func:`_checkpoint`, :func:`checkpoint_state`).
CKPT_NEXT = "checkpoint.next.msgpack"
FILES = (RUN_FILE, CURVES, CKPT, CKPT_META, CKPT_NEXT, POLICY, "provenance.json")
MAX_STEPS = 10**12
CONTROL_HZ = 20.0  # env steps per simulated second (eval.sim.scene.PhysicsSpec.control_hz)
CURVE_FIELDS = (
    "iteration",
    "env_steps",
    "wall_s",
    "sim_hours",
    "episodes",
    "return_mean",
    "length_mean",
    "turns_mean",
    "success_rate",
    "success_ema",
    "stage",
    "max_angle_deg",
    "r_task",
    "r_gq",
    "r_vel",
    "r_pose",
    "r_tau",
    "r_work",
    "lambda_mean",
    "policy_loss",
    "value_loss",
    "action_std",
    "collect_s",
    "update_s",
)


@dataclass(frozen=True)
class TrainConfig:
    """One training run: environment, PPO, curriculum, the env-step budget ``steps`` (summed over all
    environments) and ``seed``; ``checkpoint_s``: seconds between checkpoints."""

    env: EnvSettings = field(default_factory=EnvSettings)
    ppo: PPOSettings = field(default_factory=PPOSettings)
    curriculum: CurriculumSettings = field(default_factory=CurriculumSettings)
    steps: int = 1_000_000
    seed: int = 0
    checkpoint_s: float = 60.0

    def __post_init__(self):
        if not isinstance(self.steps, int) or isinstance(self.steps, bool) or not 1 <= self.steps <= MAX_STEPS:
            raise EvalError(f"⟦steps⟧ = {self.steps!r}; valid: an integer 1..{MAX_STEPS} (env steps)")
        check_seed(self.seed)

    def identity(self) -> dict:
        """Everything that defines the run except the budget (so ``--resume --steps`` may extend it)."""
        return {
            "env": self.env.to_dict(),
            "ppo": self.ppo.to_dict(),
            "curriculum": self.curriculum.to_dict(),
            "seed": self.seed,
            "format": 1,
        }

    def config_hash(self) -> str:
        return sha256_json(self.identity())


@dataclass
class TrainResult:
    """``out``: the run folder; ``policy``: the exported file; ``steps``: env steps done; ``timing``: seconds
    (train_s, collect_s, update_s) and env_steps_per_s; ``last``: the last curve row."""

    out: Path
    policy: Path
    steps: int
    timing: dict
    last: dict


def check_train(cfg: TrainConfig, out, resume: bool) -> tuple[Path, dict | None]:
    """Check the run folder before any work: (out as a Path, the checkpoint metadata to resume from or None).
    Refuses (EvalError / PathError, one line): an unusable --out, a folder holding files a training run does
    not write, an existing run without --resume, a run of another configuration under --resume."""
    from fingertips.common import check_out_dir, shown

    out = check_out_dir(out, "⟦out⟧")
    if cfg.env.residual is not None:
        from ..policies.residual import load_base

        load_base(cfg.env.residual)
    if not os.path.isdir(out):
        return out, None
    names = sorted(n for n in os.listdir(out) if n != ".tipcast")
    foreign = [n for n in names if n not in FILES]
    if foreign:
        raise EvalError(
            f"⟦out⟧ = {shown(str(out))} holds files a training run does not write ({', '.join(foreign[:3])}"
            f"{' ...' if len(foreign) > 3 else ''}); valid: a new or empty folder, or a run folder"
        )
    from . import run_files

    for n in names:
        run_files.check_regular(out / n)
    if RUN_FILE not in names:
        if names:
            raise EvalError(
                f"⟦out⟧ = {shown(str(out))} holds {', '.join(names)} but no {RUN_FILE}; valid: a new or "
                "empty folder, or a run folder"
            )
        return out, None
    run = run_files.read_json(out / RUN_FILE, "⟦out⟧")
    run_hash = run.get("config_hash")
    if not isinstance(run_hash, str) or not isinstance(run.get("config"), dict):
        raise EvalError(
            f"⟦out⟧: {out / RUN_FILE} has no 'config' object and 'config_hash' string; valid: a run folder tipcast "
            "wrote"
        )
    if not resume:
        raise EvalError(
            f"⟦out⟧ = {shown(str(out))} already holds a training run; pass ⟦resume⟧ to continue it or "
            "choose another ⟦out⟧"
        )
    if run_hash != cfg.config_hash():
        diff = _differences(run.get("config", {}), json.loads(json_bytes(cfg.identity())))
        raise EvalError(
            f"⟦resume⟧: {out / RUN_FILE} was written for another configuration (differs in: "
            f"{', '.join(diff) or 'settings'}); valid: the same options as that run, or another ⟦out⟧"
        )
    from fingertips.common import read_marker

    run_files.check_exports(out, (POLICY, "provenance.json"), read_marker(out))
    rows = run_files.read_curve_rows(out / CURVES, CURVE_FIELDS) if CURVES in names else []
    exported = run_files.exported_steps(out / "provenance.json")
    if CKPT_META not in names or not (CKPT in names or CKPT_NEXT in names):
        run_files.check_not_lower(exported, 0, out)
        return out, None  # killed before its first checkpoint: nothing to resume yet, start over in the folder
    meta = run_files.read_json(out / CKPT_META, "⟦resume⟧")
    run_files.check_checkpoint(
        meta,
        out / CKPT_META,
        checkpoint_state(out, meta),
        cfg.ppo.rollout * cfg.ppo.num_envs,
        len(cfg.curriculum.angles_deg),
        MAX_STEPS,
    )
    run_files.check_recorded(meta, rows, out / CKPT_META)
    run_files.check_not_lower(exported, meta["steps"], out)
    return out, meta


def _differences(a, b, prefix: str = "") -> list[str]:
    """Dotted paths where two JSON-like trees differ (e.g. ``env.reward.gq``)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _differences(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [prefix.rstrip(".")]


def _mean(xs) -> float:
    return float(np.mean(xs)) if len(xs) else float("nan")


def _write_csv_rows(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CURVE_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in CURVE_FIELDS})
    atomic_write_bytes(path, buf.getvalue().encode())


def read_curves(path) -> list[dict]:
    """The rows of a ``curves.csv`` (numbers as floats), checked (EvalError naming the line and the field)."""
    from .run_files import read_curve_rows

    return read_curve_rows(Path(path), CURVE_FIELDS)


def train(
    cfg: TrainConfig,
    out,
    resume: bool = False,
    on_progress: Callable[[int, int, dict | None], None] | None = None,
    log: Callable[[str], None] | None = None,
) -> TrainResult:
    """Run (or continue) a training run into ``out``; see the module doc. ``on_progress(done, total, row)``
    after every update (row None before the first); ``log(line)`` for one-line notes."""
    from fingertips.common import write_marker

    from .env import training_grasps
    from .export import policy_arrays, write_policy
    from .ppo import action_std, actor_layers, agent_state_bytes, build_agent, library_versions, load_agent_state
    from .vec import make_vec_env

    out, meta = check_train(cfg, out, resume)
    say = log or (lambda _s: None)
    grasps = training_grasps(cfg.env)
    say(f"training grasps: {len(grasps)} (cache seed {cfg.env.cache_seed})")
    out.mkdir(parents=True, exist_ok=True)
    versions = library_versions()
    run_doc = {"config": cfg.identity(), "config_hash": cfg.config_hash(), "versions": versions}
    if not (out / RUN_FILE).exists():
        atomic_write_bytes(out / RUN_FILE, json_bytes(run_doc))
    ppo = cfg.ppo
    n_envs = ppo.num_envs
    curriculum = Curriculum(cfg.curriculum)
    rows: list[dict] = []
    steps_done, iteration = 0, 0
    venv = make_vec_env(cfg.env, ppo.workers, ppo.envs_per_worker, grasps)
    try:
        agent = build_agent(
            ppo,
            venv.single_observation_space["policy"],
            venv.single_observation_space["privileged"],
            venv.single_action_space,
            cfg.seed,
        )
        if meta is not None:
            state_path = checkpoint_state(out, meta)
            if state_path.name == CKPT_NEXT:  # killed after committing the metadata: finish the rename
                os.replace(state_path, out / CKPT)
            (out / CKPT_NEXT).unlink(missing_ok=True)  # killed before it: the old pair stands
            load_agent_state(agent, (out / CKPT).read_bytes())
            steps_done, iteration = int(meta["steps"]), int(meta["iteration"])
            curriculum.load(meta["curriculum"])
            if (out / CURVES).exists():
                rows = [r for r in read_curves(out / CURVES) if r["iteration"] <= iteration]
            say(f"resumed at {steps_done} env steps (update {iteration}, curriculum stage {curriculum.stage})")
        venv.set_max_angle(curriculum.max_angle_deg)
        obs, _ = venv.reset(seed=int(np.random.SeedSequence([cfg.seed, iteration]).generate_state(1)[0] % 2**31))
        wall0 = time.perf_counter()
        wall_before = float(rows[-1]["wall_s"]) if rows else 0.0
        collect_total = update_total = 0.0
        collected = 0  # env steps collected in this call (not counting a resumed run's earlier ones)
        last_ckpt = time.perf_counter()
        if on_progress:
            on_progress(steps_done, cfg.steps, None)
        while steps_done < cfg.steps:
            t0 = time.perf_counter()
            episodes, term_sums = [], {}
            for _step in range(ppo.rollout):
                actions, _ = agent.act(obs["policy"], obs["privileged"], timestep=steps_done, timesteps=cfg.steps)
                actions = np.asarray(actions)
                nxt, rew, term, trunc, info = venv.step(actions)
                final = info["final_obs"]
                agent.record_transition(
                    observations=obs["policy"],
                    states=obs["privileged"],
                    actions=actions,
                    rewards=rew.reshape(-1, 1).astype(np.float32),
                    next_observations=final["policy"],
                    next_states=final["privileged"],
                    terminated=term.reshape(-1, 1),
                    truncated=trunc.reshape(-1, 1),
                    infos={},
                    timestep=steps_done,
                    timesteps=cfg.steps,
                )
                for k, v in info["terms"].items():
                    term_sums[k] = term_sums.get(k, 0.0) + float(np.sum(v))
                episodes.extend(info["episodes"])
                obs = nxt
                steps_done += n_envs
                collected += n_envs
            t1 = time.perf_counter()
            agent.enable_models_training_mode(True)
            agent.update(timestep=steps_done, timesteps=cfg.steps)
            agent.enable_models_training_mode(False)
            t2 = time.perf_counter()
            tracked = agent.tracking_data
            losses = {k: _mean(tracked.get(k, [])) for k in ("Loss / Policy loss", "Loss / Value loss")}
            tracked.clear()
            iteration += 1
            collect_total += t1 - t0
            update_total += t2 - t1
            n_ep = len(episodes)
            succ = sum(1 for e in episodes if e["success"])
            stage_before, angle_before = curriculum.stage, curriculum.max_angle_deg
            if curriculum.update(ppo.rollout * n_envs, succ, n_ep):
                venv.set_max_angle(curriculum.max_angle_deg)
                say(
                    f"curriculum: stage {curriculum.stage} (orientation bound {curriculum.max_angle_deg:g} deg) at "
                    f"{steps_done} env steps"
                )
            n_samples = ppo.rollout * n_envs
            row = {
                "iteration": iteration,
                "env_steps": steps_done,
                "wall_s": wall_before + time.perf_counter() - wall0,
                "sim_hours": steps_done / CONTROL_HZ / 3600.0,
                "episodes": n_ep,
                "return_mean": _mean([e["return"] for e in episodes]),
                "length_mean": _mean([e["length"] for e in episodes]),
                "turns_mean": _mean([e["turns"] for e in episodes]),
                "success_rate": succ / n_ep if n_ep else float("nan"),
                "success_ema": float("nan") if curriculum.ema is None else curriculum.ema,
                "stage": stage_before,
                "max_angle_deg": angle_before,
                **{f"r_{k}": term_sums.get(k, 0.0) / n_samples for k in ("task", "gq", "vel", "pose", "tau", "work")},
                "lambda_mean": term_sums.get("lambda", 0.0) / n_samples,
                "policy_loss": losses["Loss / Policy loss"],
                "value_loss": losses["Loss / Value loss"],
                "action_std": action_std(agent),
                "collect_s": t1 - t0,
                "update_s": t2 - t1,
            }
            rows.append(row)
            _write_csv_rows(out / CURVES, rows)
            if time.perf_counter() - last_ckpt >= cfg.checkpoint_s or steps_done >= cfg.steps:
                _checkpoint(out, agent, steps_done, iteration, curriculum, agent_state_bytes)
                last_ckpt = time.perf_counter()
            if on_progress:
                on_progress(min(steps_done, cfg.steps), cfg.steps, row)
        if meta is not None and iteration == int(meta["iteration"]):
            _checkpoint(out, agent, steps_done, iteration, curriculum, agent_state_bytes)
        train_s = time.perf_counter() - wall0
        ws, bs = actor_layers(agent)
        residual = None
        if cfg.env.residual is not None:
            from ..policies.residual import load_base

            _, text = load_base(cfg.env.residual)
            residual = {
                "base": cfg.env.residual if cfg.env.residual == "builtin" else Path(cfg.env.residual).name,
                "base_json": text,
                "scale": cfg.env.residual_scale,
                "direction": 1,
            }
        name = f"rl-{cfg.env.fingertip}-{'gq' if cfg.env.reward.gq else 'vanilla'}-s{cfg.seed}"
        provenance = {
            "format": "tipcast-rl-policy",
            "name": name,
            "config": cfg.identity(),
            "config_hash": cfg.config_hash(),
            "seed": cfg.seed,
            "env_steps": steps_done,
            "updates": iteration,
            "simulated_hours": steps_done / CONTROL_HZ / 3600.0,
            "reward_weights": cfg.env.reward.to_dict(),
            "gq": cfg.env.reward.gq,
            "curriculum_final": curriculum.state(),
            "versions": versions,
            "library": "skrl (JAX) PPO",
            "wall_s": float(rows[-1]["wall_s"]) if rows else 0.0,
            "last_curve_row": rows[-1] if rows else None,
        }
        arrays = policy_arrays(ws, bs, name, cfg.env.action_scale, residual, provenance)
        write_policy(out / POLICY, arrays, provenance)
        write_marker(out, KIND)
        timing = {
            "train_s": train_s,
            "collect_s": collect_total,
            "update_s": update_total,
            "env_steps_per_s": collected / collect_total if collect_total > 0 else float("nan"),
        }
        return TrainResult(out, out / POLICY, steps_done, timing, rows[-1] if rows else {})
    finally:
        venv.close()


def _checkpoint(out: Path, agent, steps: int, iteration: int, curriculum: Curriculum, state_bytes) -> None:
    """Commit a checkpoint so that a kill at any moment leaves a pair that resumes: the new state to
    ``checkpoint.next.msgpack``, then the metadata naming its sha256 (the commit), then the state renamed to
    ``checkpoint.msgpack`` (each write atomic); refresh the marker. :func:`checkpoint_state` reads it back."""
    import hashlib

    from fingertips.common import write_marker

    state = state_bytes(agent)
    atomic_write_bytes(out / CKPT_NEXT, state)
    meta = {
        "steps": steps,
        "iteration": iteration,
        "curriculum": curriculum.state(),
        "state_sha256": hashlib.sha256(state).hexdigest(),
    }
    atomic_write_bytes(out / CKPT_META, json_bytes(meta))
    os.replace(out / CKPT_NEXT, out / CKPT)
    write_marker(out, KIND)


def checkpoint_state(out: Path, meta: dict) -> Path:
    """The state file the committed metadata ``meta`` names (:func:`_checkpoint`): ``checkpoint.next.msgpack``
    when a kill came after the metadata was written (its sha256 is the one recorded), else ``checkpoint.msgpack``
    (a leftover next state of a kill before the metadata is then not the checkpoint). Reads, never writes."""
    import hashlib

    nxt = Path(out) / CKPT_NEXT
    digest = meta.get("state_sha256") if isinstance(meta, dict) else None
    if isinstance(digest, str) and os.path.isfile(nxt) and not os.path.islink(nxt):
        if hashlib.sha256(nxt.read_bytes()).hexdigest() == digest:
            return nxt
    return Path(out) / CKPT


__all__ = ["CURVE_FIELDS", "TrainConfig", "TrainResult", "check_train", "read_curves", "train"]

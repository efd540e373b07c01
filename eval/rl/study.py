"""The paper's comparison at this machine's scale: vanilla vs GQ reward, several seeds, the same budget each,
then every trained policy swap-evaluated zero-shot on the fingertips (``tipcast policy study``).

Folder ``OUT``: ``runs/<arm>-s<seed>/`` (training runs, :mod:`eval.rl.train`), ``eval/<arm>-s<seed>/`` (the
evaluation grid of each policy, ``tipcast eval``'s journal and report; ``eval/base/``: the residual's base gait
alone on the same cells, for reference), ``summary/``: ``curves.csv`` (per arm:
mean episode return, turns and success over seeds with a 95 % bootstrap CI, on a common env-step grid),
``curves.png``, ``swap.csv`` and ``summary.md`` (per arm and fingertip: SR and Rot pooled over seeds, tilts and
episodes with bootstrap CIs, the GQ - vanilla difference, and the base gait's SR and Rot). Everything resumes:
an interrupted study continues each run and each grid where it stopped.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fingertips.common import atomic_write_bytes

from ..errors import EvalError, check_seed, opt
from ..experiment.stats import binom_ci, mean_ci, unpaired_diff
from .ppo import PPOSettings
from .settings import EnvSettings, RewardWeights
from .train import TrainConfig, read_curves, train

ARMS = ("vanilla", "gq")
BASE = "base"  # the evaluation of the residual's base gait (no training), for reference
ALL_TIPS = ("stock", "flat", "sphere", "aligned", "orth")


@dataclass(frozen=True)
class StudyConfig:
    """``steps`` env steps per training run (each arm x seed), ``seeds``, training ``fingertip`` and ``object``,
    ``residual`` base (None = from scratch), ``workers``; evaluation: ``fingertips``, ``tilts`` (deg),
    ``episodes`` per cell, 35 s cap (the evaluation's), the evaluation's grasp cache (seed 0)."""

    steps: int = 100_000
    seeds: tuple[int, ...] = (0, 1, 2)
    fingertip: str = "stock"
    object: str = "cylinder"
    residual: str | None = "builtin"
    workers: int = 2
    fingertips: tuple[str, ...] = ALL_TIPS
    tilts: tuple[float, ...] = (0.0, 45.0, 90.0, 180.0)
    episodes: int = 10

    def __post_init__(self):
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise EvalError(f"{opt('seeds')} = {self.seeds}; valid: one or more distinct seeds")
        for s in self.seeds:
            check_seed(s, "seeds")
        self.eval_grid("builtin")  # the evaluation's options are checked even when the study skips it
        for arm in ARMS:  # and every training run's (the fingertip, the residual's base gait, ...)
            self.train_config(arm, self.seeds[0])

    def eval_grid(self, policy: str):
        """The swap-evaluation grid of ``policy`` (:func:`eval.api.make_grid`; EvalError naming the option)."""
        from ..api import make_grid

        return make_grid(
            fingertips=",".join(self.fingertips),
            objects=self.object,
            tilts=",".join(f"{t:g}" for t in self.tilts),
            episodes=self.episodes,
            seed=0,
            policy=policy,
        )

    def train_config(self, arm: str, seed: int) -> TrainConfig:
        env = EnvSettings(
            fingertip=self.fingertip, object=self.object, residual=self.residual, reward=RewardWeights(gq=(arm == "gq"))
        )
        return TrainConfig(env=env, ppo=PPOSettings(workers=self.workers), steps=self.steps, seed=seed)


def run_study(
    cfg: StudyConfig,
    out,
    log: Callable[[str], None] = print,
    on_progress: Callable[[str, int, int], None] | None = None,
    evaluate_policies: bool = True,
    executor: str = "process",
    address: str | None = None,
) -> Path:
    """Train every arm x seed (resuming), evaluate each policy (on ``executor``: process, or Ray at ``address``),
    write ``summary/``. Returns the summary file. Every folder it will write is checked first
    (:func:`check_study`), so a refused study writes nothing."""
    from ..api import evaluate

    out, configs = check_study(cfg, out, evaluate_policies, executor, address)
    for (arm, seed), tc in configs.items():
        name = f"{arm}-s{seed}"
        log(f"train {name}: {cfg.steps} env steps")
        res = train(
            tc,
            out / "runs" / name,
            resume=True,
            on_progress=(lambda d, t, _r, n=name: on_progress(n, d, t)) if on_progress else None,
            log=log,
        )
        log(f"train {name}: done ({res.steps} env steps, {res.timing['train_s']:.0f} s this session)")
    if evaluate_policies:
        evals = [(f"{arm}-s{seed}", str(out / "runs" / f"{arm}-s{seed}" / "policy.npz")) for arm, seed in configs]
        if cfg.residual:  # the reference: the residual's base gait alone, on the same cells and seeds
            evals.append((BASE, cfg.residual))
        for name, policy in evals:
            grid = cfg.eval_grid(policy)
            lines, _ = evaluate(
                grid,
                out / "eval" / name,
                resume=True,
                workers=max(1, cfg.workers),
                plots=False,
                executor=executor,
                address=address,
            )
            log(f"eval {name}: {lines[-2] if len(lines) > 1 else lines[-1]}")
    return write_summary(cfg, out)


#: The kind of ``OUT/summary/`` (marker ``.tipcast``): replaced only while tipcast wrote it, unchanged.
SUMMARY_KIND = "policy study summary"


def check_study(cfg: StudyConfig, out, evaluate_policies: bool = True, executor: str = "process", address=None):
    """Everything :func:`run_study` writes, checked before any training: ``--out``; each training run folder
    (:func:`eval.rl.train.check_train`, resuming); each evaluation folder (a folder, its journal a valid
    ``tipcast eval`` journal if present, its report replaceable); ``summary/`` (absent, empty, or a summary
    tipcast wrote, unchanged); the executor and the Ray ``address``. Returns (out, the training configs)."""
    import os

    from fingertips.common import check_out_dir, check_replaceable

    from ..exec import check_address
    from ..experiment.journal import JOURNAL_NAME, check_journal_path, read_journal
    from ..report import REPORT_KIND
    from .train import check_train

    out = check_out_dir(out, "--out")
    if executor not in ("process", "ray"):
        raise EvalError(f"--executor = {executor!r}; valid: process, ray")
    configs = {(arm, s): cfg.train_config(arm, s) for arm in ARMS for s in cfg.seeds}
    for sub in ("runs", "eval"):
        p = out / sub
        if os.path.lexists(p) and (os.path.islink(p) or not os.path.isdir(p)):
            raise EvalError(f"--out: {p} is not a folder; valid: the {sub}/ folder tipcast policy study writes")
    for (arm, s), tc in configs.items():
        check_train(tc, out / "runs" / f"{arm}-s{s}", resume=True)
    if evaluate_policies:
        names = [f"{arm}-s{s}" for arm, s in configs] + ([BASE] if cfg.residual else [])
        for name in names:
            d = check_out_dir(out / "eval" / name, "--out")
            check_journal_path(d / JOURNAL_NAME)
            if os.path.lexists(d / JOURNAL_NAME) and os.path.getsize(d / JOURNAL_NAME) > 0:
                read_journal(d)
            check_replaceable(d / "report", REPORT_KIND, "--out")
        if executor == "ray":
            from ..exec import require_ray

            require_ray()
        check_address(address, executor)
    elif address is not None:
        raise EvalError(f"--address = {address!r} has no evaluation to run (--skip-eval); valid: leave it out")
    check_replaceable(out / "summary", SUMMARY_KIND, "--out")
    return out, configs


def _curve_grid(cfg: StudyConfig, out: Path, points: int = 40):
    grid = np.linspace(0, cfg.steps, points + 1)[1:]
    table = {}
    for arm in ARMS:
        for key in ("return_mean", "turns_mean", "success_rate"):
            per_seed = []
            for s in cfg.seeds:
                path = out / "runs" / f"{arm}-s{s}" / "curves.csv"
                if not path.exists():
                    continue
                rows = [r for r in read_curves(path) if math.isfinite(r[key])]
                if not rows:
                    continue
                x = np.array([r["env_steps"] for r in rows])
                y = np.array([r[key] for r in rows])
                k = max(1, len(y) // 20)  # light smoothing: a running mean over ~5 % of the updates
                y = np.convolve(y, np.ones(k) / k, mode="same") if len(y) > k else y
                per_seed.append(np.interp(grid, x, y, left=np.nan, right=np.nan))
            table[(arm, key)] = np.array(per_seed) if per_seed else np.full((0, len(grid)), np.nan)
    return grid, table


def write_summary(cfg: StudyConfig, out) -> Path:
    """``summary/`` from whatever runs and grids exist under ``out`` (see the module doc)."""
    from fingertips.common import atomic_dir

    out = Path(out)
    with atomic_dir(out / "summary", kind=SUMMARY_KIND, what="--out") as summ:
        _write_summary(cfg, out, summ)
    return out / "summary" / "summary.md"


def _write_summary(cfg: StudyConfig, out: Path, summ: Path) -> None:
    from ..experiment.journal import read_journal

    grid, table = _curve_grid(cfg, out)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["env_steps", "arm", "metric", "mean", "ci_lo", "ci_hi", "n_seeds"])
    for (arm, key), ys in table.items():
        for j, x in enumerate(grid):
            col = ys[:, j] if len(ys) else np.zeros(0)
            col = col[np.isfinite(col)]
            lo, hi = mean_ci(col)
            w.writerow(
                [int(x), arm, key, f"{col.mean():.6g}" if len(col) else "nan", f"{lo:.6g}", f"{hi:.6g}", len(col)]
            )
    atomic_write_bytes(summ / "curves.csv", buf.getvalue().encode())
    _plot_curves(grid, table, summ / "curves.png")
    # swap evaluation
    outcomes: dict = {}
    per_seed: dict = {}  # (arm, seed) -> Rot of every episode of that policy
    folders = [(arm, s, out / "eval" / f"{arm}-s{s}") for arm in ARMS for s in cfg.seeds] + [
        (BASE, None, out / "eval" / BASE)
    ]
    for arm, seed, jdir in folders:
        if not (jdir / "journal.jsonl").exists():
            continue
        _, eps = read_journal(jdir)
        for e in eps:
            outcomes.setdefault((arm, e["tip"]), []).append(
                (float(e["summary"]["rot_turns"]), float(bool(e["summary"]["success"])))
            )
            per_seed.setdefault((arm, seed), []).append(float(e["summary"]["rot_turns"]))
    has_base = any(k[0] == BASE for k in outcomes)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["arm", "fingertip", "episodes", "sr", "sr_lo", "sr_hi", "rot", "rot_lo", "rot_hi"])
    lines = [
        "# Vanilla vs GQ reward: training curves and the zero-shot fingertip swap",
        "",
        f"Budget per run: {cfg.steps} env steps ({cfg.steps / 20 / 3600:.2f} simulated hours at 20 Hz), seeds "
        f"{', '.join(map(str, cfg.seeds))}, trained on {cfg.fingertip} / {cfg.object}"
        f"{', residual on the ' + cfg.residual + ' gait' if cfg.residual else ', from scratch'}. "
        f"Evaluation: {cfg.object}, tilts {', '.join(f'{t:g}' for t in cfg.tilts)} deg, {cfg.episodes} episodes "
        "per cell and seed, 35 s cap, the evaluation grasp cache (seed 0). CIs: 95 % bootstrap over episodes "
        "(seeds pooled; SR: Wilson 95 %; the GQ - vanilla difference unpaired).",
        "",
        "| Fingertip | vanilla SR | GQ SR | vanilla Rot (turns) | GQ Rot (turns) | GQ - vanilla Rot [95 % CI] |"
        + (" base gait SR | base gait Rot |" if has_base else ""),
        "|---|---|---|---|---|---|" + ("---|---|" if has_base else ""),
    ]
    for tip in cfg.fingertips:
        cells = {}
        for arm in ARMS + ((BASE,) if has_base else ()):
            v = outcomes.get((arm, tip), [])
            rot = [x[0] for x in v]
            sr = [x[1] for x in v]
            slo, shi = binom_ci(int(sum(sr)), len(sr))
            rlo, rhi = mean_ci(rot)
            cells[arm] = (rot, sr)
            w.writerow(
                [
                    arm,
                    tip,
                    len(v),
                    _f(np.mean(sr) if sr else math.nan),
                    _f(slo),
                    _f(shi),
                    _f(np.mean(rot) if rot else math.nan),
                    _f(rlo),
                    _f(rhi),
                ]
            )
        c = unpaired_diff(cells["gq"][0], cells["vanilla"][0])
        d, lo, hi = c.diff, c.lo, c.hi
        lines.append(
            f"| {tip} | {_pct(cells['vanilla'][1])} | {_pct(cells['gq'][1])} | {_rot(cells['vanilla'][0])} | "
            f"{_rot(cells['gq'][0])} | {d:+.2f} [{lo:+.2f}, {hi:+.2f}] |"
            + (f" {_pct(cells[BASE][1])} | {_rot(cells[BASE][0])} |" if has_base else "")
        )
    atomic_write_bytes(summ / "swap.csv", buf.getvalue().encode())
    if has_base:
        lines += [
            "",
            f"Base gait: the residual's base ({cfg.residual}) run alone (no training, no residual) on the same "
            "cells, seeds and grasps: one evaluation (its episodes do not depend on a training seed).",
        ]
    lines += _seed_lines(cfg, per_seed) + _transfer_lines(cfg, outcomes)
    lines += [
        "",
        "Learning curves: `summary/curves.csv` (mean over seeds, 95 % bootstrap CI over seeds) and "
        "`summary/curves.png` (mean, band = range over seeds).",
    ]
    atomic_write_bytes(summ / "summary.md", ("\n".join(lines) + "\n").encode())


def _seed_lines(cfg: StudyConfig, per_seed: dict) -> list[str]:
    """Per training seed: each arm's mean Rot over every fingertip, tilt and episode, and the paired difference
    (seed s gives both arms the same initial networks and environment seeds). The episode-pooled CIs above do
    not contain the seed-to-seed variation; this table shows it."""
    seeds = [s for s in cfg.seeds if ("vanilla", s) in per_seed and ("gq", s) in per_seed]
    if not seeds:
        return []
    out = [
        "",
        "Per training seed (mean Rot over all fingertips, tilts and episodes of that policy, turns):",
        "",
        "| seed | vanilla | GQ | GQ - vanilla |",
        "|---|---|---|---|",
    ]
    diffs = []
    for s in seeds:
        v, g = float(np.mean(per_seed[("vanilla", s)])), float(np.mean(per_seed[("gq", s)]))
        diffs.append(g - v)
        out.append(f"| {s} | {v:.2f} | {g:.2f} | {g - v:+.2f} |")
    better = sum(d > 0 for d in diffs)
    out += [
        "",
        f"GQ above vanilla in {better} of {len(diffs)} seeds; mean paired difference {np.mean(diffs):+.2f} turns"
        + (f" (seed std {np.std(diffs, ddof=1):.2f})." if len(diffs) > 1 else "."),
    ]
    return out


def _transfer_lines(cfg: StudyConfig, outcomes: dict) -> list[str]:
    """Zero-shot transfer: each arm's mean Rot on the other fingertips relative to the training fingertip."""
    others = [t for t in cfg.fingertips if t != cfg.fingertip]
    rows = []
    for arm in ARMS + (BASE,):
        base = [x[0] for x in outcomes.get((arm, cfg.fingertip), [])]
        rest = [x[0] for t in others for x in outcomes.get((arm, t), [])]
        if base and rest and np.mean(base) > 0:
            rows.append(f"{arm} {np.mean(rest) / np.mean(base):.2f}")
    if not rows or not others:
        return []
    return [
        "",
        f"Transfer (mean Rot on {', '.join(others)} / mean Rot on {cfg.fingertip}, the training tip): "
        + ", ".join(rows)
        + ".",
    ]


def _f(x) -> str:
    return "nan" if x is None or not math.isfinite(x) else f"{x:.4g}"


def _pct(v) -> str:
    if not v:
        return "-"
    lo, hi = binom_ci(int(sum(v)), len(v))
    return f"{100 * np.mean(v):.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]"


def _rot(v) -> str:
    if not v:
        return "-"
    lo, hi = mean_ci(v)
    return f"{np.mean(v):.2f} [{lo:.2f}, {hi:.2f}]"


def _plot_curves(grid, table, path: Path) -> None:
    import warnings

    with warnings.catch_warnings():  # columns before a run's first update are all NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        _plot(grid, table, path)


def _plot(grid, table, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, key, label in zip(
        axes,
        ("return_mean", "turns_mean", "success_rate"),
        ("episode return", "turns per episode", "success rate (>= 1 turn)"),
    ):
        for arm, color in zip(ARMS, ("tab:gray", "tab:blue")):
            ys = table[(arm, key)]
            if not len(ys):
                continue
            m = np.nanmean(ys, axis=0)
            ax.plot(grid, m, color=color, label=f"{arm} (n={len(ys)})")
            if len(ys) > 1:  # the band: the range over seeds (curves.csv has the bootstrap CIs)
                ax.fill_between(grid, np.nanmin(ys, axis=0), np.nanmax(ys, axis=0), color=color, alpha=0.2)
        ax.set_xlabel("env steps")
        ax.set_title(label)
        if ax.get_legend_handles_labels()[0]:  # a study without finished runs draws empty panels
            ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


__all__ = ["ARMS", "BASE", "StudyConfig", "run_study", "write_summary"]

"""Group metrics of a set of episodes (a cell of a grid, a fingertip), exactly as the paper defines them
(Appendix "Experimental Details"), from the per-episode summaries (:mod:`eval.sim.metrics`).

Rot (mean cumulative turns), Std (sample standard deviation of the cumulative turns, n - 1 in the
denominator; NaN below two episodes), Best (max |cumulative|), TTT (mean duration capped at the episode cap,
35 s), TTFT (mean time to the first full turn in the task direction over the episodes that made one), SR (held
>= 10 s and >= 0.15 turns in the task direction), Timeout / Early counts; the off-axis drift (largest and final
tilt of the object's axis, deg; axial slide along the task axis, mm); intervals: percentile bootstrap 95 % of
the means from 5 episodes on (NaN below), Wilson 95 % for SR (:mod:`.stats`). ``skipped`` records (episode
indices past a cell's stable grasps) are not episodes: they are left out and counted as ``n_skipped``.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.landing import pooled_landing
from ..sim.metrics import DURATION_CAP_S
from .stats import binom_ci, mean_ci, spread


def played(episodes: list[dict]) -> list[dict]:
    """The summaries of ``episodes`` that are episodes (``skipped`` records left out)."""
    return [e for e in episodes if e.get("termination") != "skipped"]


def group_metrics(episodes: list[dict], cap_s: float = DURATION_CAP_S, replicates: list[int] | None = None) -> dict:
    """Group metrics from episode summaries (dicts with keys rot_turns, duration, termination, ttft, drift,
    q_mean, migration (4,), success; axis_tilt_final and axial_slide_m where the run recorded them).
    ``replicates``: the replicate of each summary (same order), for the between-replicate spread of Rot and SR.
    See the module docstring for the definitions."""
    n_skipped = len(episodes) - len(played(episodes))
    if replicates is not None:
        replicates = [r for r, e in zip(replicates, episodes) if e.get("termination") != "skipped"]
    episodes = played(episodes)
    n = len(episodes)
    if n == 0:
        return {"n": 0, "n_skipped": n_skipped}
    rot = np.array([e["rot_turns"] for e in episodes], float)
    dur = np.minimum(np.array([e["duration"] for e in episodes], float), cap_s)
    succ = np.array([bool(e["success"]) for e in episodes])
    ttft = [e["ttft"] for e in episodes if e.get("ttft") is not None]
    term = [e["termination"] for e in episodes]
    mig = np.array([e.get("migration", [0.0] * 4) for e in episodes], float)
    tilt_max = np.degrees([e.get("drift", 0.0) for e in episodes])
    tilt_end = np.degrees([e.get("axis_tilt_final", math.nan) for e in episodes])
    slide = 1e3 * np.array([e.get("axial_slide_m", math.nan) for e in episodes], float)
    out = {
        "n": n,
        "n_skipped": n_skipped,
        "rot": float(rot.mean()),
        "std": float(rot.std(ddof=1)) if n > 1 else math.nan,
        "best": float(np.abs(rot).max()),
        "ttt": float(dur.mean()),
        "ttft": float(np.mean(ttft)) if ttft else math.nan,
        "n_full_turn": len(ttft),
        "sr": float(succ.mean()),
        "n_success": int(succ.sum()),
        "timeout": sum(t == "timeout" for t in term),
        "early": sum(t != "timeout" for t in term),
        "fell": sum(t == "fell" for t in term),
        "displaced": sum(t == "displaced" for t in term),
        "unstable": sum(t == "unstable" for t in term),
        "no_grasp": sum(t == "no_grasp" for t in term),
        "drift": float(np.mean([e.get("drift", 0.0) for e in episodes])),
        "tilt_max_deg": float(np.mean(tilt_max)),
        "tilt_end_deg": float(np.nanmean(tilt_end)) if np.isfinite(tilt_end).any() else math.nan,
        "slide_mm": float(np.nanmean(slide)) if np.isfinite(slide).any() else math.nan,
        "slide_abs_mm": float(np.nanmean(np.abs(slide))) if np.isfinite(slide).any() else math.nan,
        "q_mean": float(np.mean([e.get("q_mean", 0.0) for e in episodes])),
        "migration": [float(x) for x in mig.mean(axis=0)],
        "landing": pooled_landing([e.get("landing") for e in episodes]),
        "rot_ci": mean_ci(rot),
        "sr_ci": binom_ci(int(succ.sum()), n),
        "ttt_ci": mean_ci(dur),
        "slide_ci": mean_ci(slide[np.isfinite(slide)]),
        "ci_method": "bootstrap percentile 95 % (n >= 5); SR: Wilson 95 %",
    }
    if replicates is not None and len(set(replicates)) > 1:
        reps = sorted(set(replicates))
        r_arr = np.asarray(replicates)
        out["replicates"] = len(reps)
        out["rot_replicates"] = spread([rot[r_arr == r].mean() for r in reps])
        out["sr_replicates"] = spread([succ[r_arr == r].mean() for r in reps])
    return out

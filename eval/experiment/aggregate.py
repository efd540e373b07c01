"""Group metrics of a set of episodes (a cell of a grid, a fingertip), exactly as the paper defines them
(Appendix "Experimental Details"), from the per-episode summaries (:mod:`eval.sim.metrics`).

Rot (mean cumulative turns), Std (sample standard deviation of the cumulative turns, n - 1 in the
denominator; 0 for a single episode), Best (max |cumulative|), TTT (mean duration capped at the episode cap,
35 s), TTFT (mean time to the first full turn in the task direction over the episodes that made one), SR (held
>= 10 s and |rotation| >= 0.15 turns), Timeout / Early counts, plus bootstrap 95% CIs.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.landing import pooled_landing
from ..sim.metrics import DURATION_CAP_S
from .stats import bootstrap_ci


def group_metrics(episodes: list[dict], cap_s: float = DURATION_CAP_S, n_boot: int = 1000) -> dict:
    """Group metrics from episode summaries (dicts with keys rot_turns, duration, termination, ttft,
    drift, q_mean, migration (4,), success). See the module docstring for the definitions."""
    n = len(episodes)
    if n == 0:
        return {"n": 0}
    rot = np.array([e["rot_turns"] for e in episodes], float)
    dur = np.minimum(np.array([e["duration"] for e in episodes], float), cap_s)
    succ = np.array([bool(e["success"]) for e in episodes])
    ttft = [e["ttft"] for e in episodes if e.get("ttft") is not None]
    term = [e["termination"] for e in episodes]
    mig = np.array([e.get("migration", [0.0] * 4) for e in episodes], float)
    out = {
        "n": n,
        "rot": float(rot.mean()),
        "std": float(rot.std(ddof=1)) if n > 1 else 0.0,
        "best": float(np.abs(rot).max()),
        "ttt": float(dur.mean()),
        "ttft": float(np.mean(ttft)) if ttft else math.nan,
        "n_full_turn": len(ttft),
        "sr": float(succ.mean()),
        "timeout": sum(t == "timeout" for t in term),
        "early": sum(t != "timeout" for t in term),
        "fell": sum(t == "fell" for t in term),
        "displaced": sum(t == "displaced" for t in term),
        "unstable": sum(t == "unstable" for t in term),
        "no_grasp": sum(t == "no_grasp" for t in term),
        "drift": float(np.mean([e.get("drift", 0.0) for e in episodes])),
        "q_mean": float(np.mean([e.get("q_mean", 0.0) for e in episodes])),
        "migration": [float(x) for x in mig.mean(axis=0)],
        "landing": pooled_landing([e.get("landing") for e in episodes]),
    }
    out["rot_ci"] = bootstrap_ci(rot, n_boot=n_boot)
    out["sr_ci"] = bootstrap_ci(succ.astype(float), n_boot=n_boot)
    out["ttt_ci"] = bootstrap_ci(dur, n_boot=n_boot)
    return out

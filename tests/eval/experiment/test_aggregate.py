"""The group metrics of a hand-made set of episodes, every field against its hand-computed value."""

from __future__ import annotations

import math
import statistics

import pytest

from eval.experiment.aggregate import group_metrics
from eval.experiment.stats import binom_ci, mean_ci


def _ep(rot, dur, term, success=False, ttft=None, **extra) -> dict:
    return {"rot_turns": rot, "duration": dur, "termination": term, "success": success, "ttft": ttft, **extra}


EPISODES = [
    _ep(1.5, 40.0, "timeout", True, 10.0, drift=0.1, q_mean=0.2, migration=[0.001, 0, 0, 0],
        axis_tilt_final=0.05, axial_slide_m=0.002),
    _ep(-0.5, 8.0, "fell", drift=0.2, q_mean=0.4, migration=[0.003, 0.002, 0, 0]),
    _ep(0.2, 35.0, "timeout", True, drift=0.0, q_mean=0.0, migration=[0, 0, 0, 0.004], axis_tilt_final=0.25,
        axial_slide_m=-0.004),
    _ep(0.0, 0.0, "no_grasp"),  # no drift, q_mean or migration recorded: they count as 0
    _ep(0.1, 3.0, "displaced", drift=0.3, q_mean=0.1),
    _ep(0.3, 2.0, "unstable", drift=0.0, q_mean=0.1, landing={"contact_time": [2.0, 0, 0, 0],
        "fractions": [[0.5, 0.5, 0, 0], [0] * 4, [0] * 4, [0] * 4]}),
    _ep(0.0, 0.0, "skipped", drift=9.0, q_mean=9.0),  # not an episode
]  # fmt: skip
REPLICATES = [0, 0, 1, 1, 2, 2, 2]


def test_every_group_metric_of_a_hand_made_set():
    g = group_metrics(EPISODES, replicates=REPLICATES)
    rots = [1.5, -0.5, 0.2, 0.0, 0.1, 0.3]
    assert (g["n"], g["n_skipped"]) == (6, 1)
    assert g["rot"] == pytest.approx(1.6 / 6) and g["std"] == pytest.approx(statistics.stdev(rots))
    assert g["best"] == 1.5 and g["ttt"] == pytest.approx((35 + 8 + 35 + 0 + 3 + 2) / 6)  # 40 s capped at 35
    assert (g["ttft"], g["n_full_turn"]) == (10.0, 1)
    assert (g["sr"], g["n_success"]) == (pytest.approx(2 / 6), 2)
    counts = {k: g[k] for k in ("timeout", "early", "fell", "displaced", "unstable", "no_grasp")}
    assert counts == {"timeout": 2, "early": 4, "fell": 1, "displaced": 1, "unstable": 1, "no_grasp": 1}
    assert g["drift"] == pytest.approx(0.1) and g["tilt_max_deg"] == pytest.approx(math.degrees(0.1))
    assert g["tilt_end_deg"] == pytest.approx(math.degrees(0.15))  # over the two episodes that recorded it
    assert g["slide_mm"] == pytest.approx(-1.0) and g["slide_abs_mm"] == pytest.approx(3.0)
    assert g["q_mean"] == pytest.approx(0.8 / 6)
    assert g["migration"] == pytest.approx([0.004 / 6, 0.002 / 6, 0.0, 0.004 / 6])
    assert g["landing"]["contact_time"] == [2.0, 0, 0, 0] and g["landing"]["patch_fraction"] == 0.5
    assert g["rot_ci"] == mean_ci(rots) and g["sr_ci"] == binom_ci(2, 6)
    assert g["ttt_ci"] == mean_ci([35.0, 8.0, 35.0, 0.0, 3.0, 2.0])
    assert all(math.isnan(x) for x in g["slide_ci"])  # two slides: below five values
    assert g["ci_method"] == "bootstrap percentile 95 % (n >= 5); SR: Wilson 95 %"
    # replicates 0, 1, 2 (the skipped record's dropped): Rot means 0.5, 0.1, 0.2; SR 1/2, 1/2, 0
    assert g["replicates"] == 3
    r = g["rot_replicates"]
    assert (r["n"], r["min"], r["max"]) == (3, pytest.approx(0.1), pytest.approx(0.5))
    assert r["mean"] == pytest.approx(0.8 / 3) and r["sd"] == pytest.approx(statistics.stdev([0.5, 0.1, 0.2]))
    s = g["sr_replicates"]
    assert (s["min"], s["max"]) == (0.0, 0.5) and s["sd"] == pytest.approx(statistics.stdev([0.5, 0.5, 0.0]))


def test_cap_one_episode_one_replicate_and_nothing():
    assert group_metrics(EPISODES, cap_s=10.0)["ttt"] == pytest.approx((10 + 8 + 10 + 0 + 3 + 2) / 6)
    one = group_metrics([EPISODES[1]], replicates=[3])
    assert one["n"] == 1 and math.isnan(one["std"]) and math.isnan(one["ttft"]) and one["best"] == 0.5
    assert math.isnan(one["tilt_end_deg"]) and math.isnan(one["slide_mm"]) and math.isnan(one["slide_abs_mm"])
    assert "replicates" not in one  # one replicate: no spread
    assert group_metrics(EPISODES[:2], replicates=[0, 1])["rot_replicates"]["sd"] == pytest.approx(math.sqrt(2.0))
    assert group_metrics(EPISODES[:2])["std"] == pytest.approx(statistics.stdev([1.5, -0.5]))  # two are enough
    assert group_metrics([EPISODES[-1]]) == {"n": 0, "n_skipped": 1}
    assert group_metrics([]) == {"n": 0, "n_skipped": 0}

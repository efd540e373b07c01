"""The sweep's verdict on two-point fixtures with known answers: a clear winner, a tie, no shared starts."""

import numpy as np
import pytest

from eval.sweep.results import ranking, verdict


def _row(name, values, starts=None, rot=1.0, n=None):
    starts = starts if starts is not None else range(len(values))
    return {
        "name": name,
        "kx": 0.0,
        "ky": 0.0,
        "n": n or len(values),
        "rot": rot,
        "objective": float(np.mean(values)),
        "objective_ci": [np.nan, np.nan],
        "objective_values": list(values),
        "objective_by_start": {f"cylinder|0|{c}": v for c, v in zip(starts, values)},
    }


def test_a_clear_winner_beats_the_runner_up_beyond_its_ci():
    base = np.linspace(0.2, 0.8, 12)
    v = verdict([_row("b", base), _row("a", base + 0.5)])  # a is better on every shared start by 0.5
    assert v["best"] == "a" and v["runner_up"] == "b" and v["beats"] is True
    assert v["paired"] and v["pairs"] == 12
    assert np.isclose(v["difference"], 0.5) and v["difference_ci"][0] > 0
    assert "beats the runner-up beyond its CI" in v["text"] and "ties go to the higher Rot" in v["text"]


def test_a_tie_does_not_beat():
    rng = np.random.default_rng(0)
    base = rng.uniform(0, 1, 12)
    noise = rng.normal(0, 0.05, 12)
    v = verdict([_row("a", base + noise), _row("b", base - noise)])
    assert v["beats"] is False and v["difference_ci"][0] < 0 < v["difference_ci"][1]
    assert "does NOT beat" in v["text"]


def test_equal_objectives_go_to_the_higher_rot_then_the_name():
    same = [0.5] * 6
    assert [r["name"] for r in ranking([_row("b", same, rot=1.0), _row("a", same, rot=2.0)])] == ["a", "b"]
    assert [r["name"] for r in ranking([_row("b", same), _row("a", same)])] == ["a", "b"]


def test_points_with_no_shared_start_are_compared_unpaired_and_say_so():
    v = verdict(
        [
            _row("a", [1.0, 1.1, 0.9, 1.0, 1.2], starts=range(5)),
            _row("b", [0.0, 0.1, 0.2, 0.1, 0.0], starts=range(5, 10)),
        ]
    )
    assert v["paired"] is False and "UNPAIRED" in v["text"] and v["beats"] is True


def test_summary_states_the_tie_break_warns_off_patch_and_shows_values_below_n5():
    from eval.sweep import make_sweep
    from eval.sweep.report import summary_md

    spec = make_sweep(kx="0:10:2", ky="-5", tilts="0")
    a = {**_row("kx0_ky-5", [1.0, 1.0, 1.0], rot=2.0), "ky": -5.0, "feasible": True, "patch": 0.62}
    b = {**_row("kx10_ky-5", [1.0, 1.0, 1.0], rot=1.0), "kx": 10.0, "ky": -5.0, "feasible": True, "patch": 0.9}
    for r in (a, b):
        r.update(sr=1.0, sr_ci=[0.29, 1.0], values={"rot": [r["rot"]] * 3})
    v = verdict([b, a])
    assert v["best"] == "kx0_ky-5" and "tie went to the higher Rot (2 vs 1 turns)" in v["text"]
    md = summary_md(spec, [a, b], v)
    assert "Ranking rule: highest objective" in md and "ties go to the higher Rot, then the name" in md
    assert "**Warning: the best point kx0_ky-5 is off its designed patch** (patch fraction 0.62 < 0.70" in md
    assert "| kx0_ky-5 (off patch) |" in md and "| kx10_ky-5 |" in md
    assert "2 (n 3: 2, 2, 2)" in md and "1 [0.29, 1]" in md  # no bootstrap CI at n = 3: n and the values
    assert "exact (Clopper-Pearson) binomial" in md


def test_success_objectives_get_exact_binomial_intervals():
    from eval.sweep.results import _rate_ci

    lo, hi = _rate_ci([1.0] * 6)
    assert hi == 1.0 and 0.5 < lo < 0.6  # Clopper-Pearson 6/6: [0.541, 1], never [1, 1]
    lo, hi = _rate_ci([0.0, 2.0, 2.0], 2.0)  # weight 2 x (2 of 3)
    assert 0 < lo < hi < 2.0


RANKING = (
    " (Ranking: highest objective among the points with the most episodes; ties go to the higher Rot, then the name.)"
)


def test_no_point_and_one_point():
    assert verdict([]) == {
        "best": None,
        "runner_up": None,
        "beats": None,
        "text": "No feasible point has episodes yet: no best design.",
    }
    assert verdict([_row("a", [1.0, 2.0])]) == {
        "best": "a",
        "runner_up": None,
        "beats": None,
        "text": "Best: a (the only fully evaluated point; nothing to compare it with).",
    }


def test_two_shared_starts_are_paired_and_a_ci_touching_zero_does_not_beat():
    """Differences (0, 1) on the two shared starts: resampled means 0, 1/2, 1, so the CI is [0, 1]; every sign
    pattern reaches |mean| 1/2, so p = 1. A CI that reaches 0 does not exclude it: no verdict of a difference."""
    v = verdict([_row("a", [1.0, 2.0]), _row("b", [1.0, 1.0])])
    assert v == {
        "best": "a",
        "runner_up": "b",
        "beats": False,
        "difference": 0.5,
        "difference_ci": [0.0, 1.0],
        "p": 1.0,
        "paired": True,
        "pairs": 2,
        "text": "Best: a (kx 0, ky 0 1/m), objective 1.5 (too few episodes for an interval), n = 2; runner-up: b 1 "
        "(too few episodes for an interval), n = 2. Difference +0.5 [95 % CI +0, +1], paired over the 2 start "
        "grasps both played, permutation p = 1: the best point does NOT beat the runner-up beyond its CI (the "
        "difference's CI includes 0): more episodes are needed to tell them apart." + RANKING,
    }


def test_only_the_shared_starts_are_paired():
    """Starts 0 and 1 shared, 7 and 9 not: differences (1, 2), CI [1, 2], p = 2/4 (only ++ and -- reach 1.5)."""
    v = verdict([_row("a", [1.0, 2.0, 3.0], starts=[0, 1, 7]), _row("b", [0.0, 0.0, 0.5], starts=[0, 1, 9])])
    assert (v["paired"], v["pairs"], v["difference"], v["difference_ci"], v["p"]) == (True, 2, 1.5, [1.0, 2.0], 0.5)
    assert v["beats"] is True and v["text"].endswith("the best point beats the runner-up beyond its CI." + RANKING)
    assert (
        "Difference +1.5 [95 % CI +1, +2], paired over the 2 start grasps both played, permutation p = 0.5"
        in (v["text"])
    )
    u = verdict([_row("a", [1.0, 1.1, 0.9], starts=[0, 1, 2]), _row("b", [0.0, 0.2, 0.1], starts=[3, 4, 5])])
    assert "UNPAIRED (the two points share no start grasp)" in u["text"] and u["pairs"] == 0


def test_the_verdict_sentence_states_each_points_interval():
    a, b = _row("a", [1.0, 2.0]), _row("b", [1.0, 1.0])
    a["objective_ci"], b["objective_ci"] = [0.9, 1.1], [0.1, 0.3]
    assert verdict([a, b])["text"].startswith(
        "Best: a (kx 0, ky 0 1/m), objective 1.5 [95 % CI 0.9, 1.1], n = 2; runner-up: b 1 [95 % CI 0.1, 0.3], n = 2."
    )


def test_unpaired_known_answer_and_too_few_episodes_to_tell():
    """3 vs 3 values on disjoint starts: C(6, 3) = 20 splits, only the observed one and its mirror reach 0.9."""
    u = verdict([_row("a", [1.0, 1.1, 0.9], starts=[0, 1, 2]), _row("b", [0.0, 0.2, 0.1], starts=[3, 4, 5])])
    assert (
        "Difference +0.9 [95 % CI +0.767, +1.03], UNPAIRED (the two points share no start grasp), permutation "
        in (u["text"])
    )
    assert u["p"] == pytest.approx(2 / 20, abs=1e-12) and u["beats"] is True
    one = verdict([_row("a", [1.0], starts=[0]), _row("b", [0.5], starts=[1])])  # one episode each: no test
    assert one["beats"] is False and one["paired"] is False and np.isnan(one["p"])
    assert one["text"].endswith(
        "n = 1. Difference not estimable (too few values), UNPAIRED (the two points share no start grasp): the best"
        " point cannot be told from the runner-up: too few paired episodes for an interval." + RANKING
    )

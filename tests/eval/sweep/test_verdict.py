"""The sweep's verdict on two-point fixtures with known answers: a clear winner, a tie, no shared starts."""

import numpy as np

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

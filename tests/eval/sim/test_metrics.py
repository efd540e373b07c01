"""Metric functions on hand-made trajectories with known answers (per episode; the group metrics of the
same episodes by eval.experiment.aggregate)."""

import math

import numpy as np
import pytest

from eval.experiment.aggregate import group_metrics
from eval.sim.frames import axis_angle, mat_to_quat
from eval.sim.metrics import axis_drift, contact_migration, cumulative_rotation, is_success, time_to_first_turn

X = np.array([1.0, 0.0, 0.0])


def spin(turns: float, n: int, axis=X, start=None) -> np.ndarray:
    """Quaternions of a steady spin of ``turns`` about ``axis`` sampled n times (from ``start``, default identity)."""
    start = np.eye(3) if start is None else start
    return np.array([mat_to_quat(axis_angle(axis, a) @ start) for a in np.linspace(0, 2 * np.pi * turns, n)])


def summary(quats, t, dur, term):
    cum = cumulative_rotation(quats, X)
    return {
        "rot_turns": cum[-1],
        "duration": dur,
        "termination": term,
        "success": is_success(dur, cum[-1], term),
        "ttft": time_to_first_turn(t, cum),
        "drift": axis_drift(quats, X),
        "q_mean": 0.0,
        "migration": [0] * 4,
    }


def test_one_and_a_half_turns_integrated_not_wrapped():
    t = np.linspace(0, 35, 701)
    q = spin(1.5, 701, start=axis_angle([0, 1, 1], 0.4))
    cum = cumulative_rotation(q, X)
    assert cum[-1] == pytest.approx(1.5, abs=1e-9)
    assert np.all(np.diff(cum) > 0)  # never wraps back
    assert time_to_first_turn(t, cum) == pytest.approx(35 / 1.5, abs=0.06)
    assert axis_drift(q, X) == pytest.approx(0.0, abs=1e-7)
    assert cumulative_rotation(q, -X)[-1] == pytest.approx(-1.5, abs=1e-9)  # direction s = -1


def test_off_axis_rotation_is_not_counted():
    q = spin(1.0, 400, axis=[0, 0, 1])
    assert abs(cumulative_rotation(q, X)[-1]) < 1e-9
    assert axis_drift(q, X) == pytest.approx(math.pi, abs=0.02)


def test_drop_at_8s_and_hold_without_rotation():
    t_drop = np.linspace(0, 8, 161)
    drop = summary(spin(0.5, 161), t_drop, 8.0, "fell")
    t_hold = np.linspace(0, 35, 701)
    hold = summary(spin(0.0, 701), t_hold, 35.0, "timeout")
    t_ok = np.linspace(0, 35, 701)
    ok = summary(spin(1.5, 701), t_ok, 35.0, "timeout")
    assert not drop["success"]  # rotated 0.5 turns but dropped before 10 s
    assert not hold["success"]  # held 35 s without rotating
    assert ok["success"]
    g = group_metrics([ok, drop, hold])
    assert g["rot"] == pytest.approx((1.5 + 0.5 + 0.0) / 3)
    assert g["std"] == pytest.approx(np.std([1.5, 0.5, 0.0], ddof=1))  # the sample std, as the report says
    assert g["best"] == pytest.approx(1.5)
    assert g["ttt"] == pytest.approx((35 + 8 + 35) / 3)
    assert g["ttft"] == pytest.approx(35 / 1.5, abs=0.06)  # only the episode that made a full turn
    assert g["n_full_turn"] == 1
    assert g["sr"] == pytest.approx(1 / 3)
    assert (g["timeout"], g["early"], g["fell"]) == (2, 1, 1)


def test_success_gate_edges_and_cap():
    assert is_success(10.0, 0.15)
    assert not is_success(9.99, 1.0)
    assert not is_success(35.0, 0.149)
    assert not is_success(35.0, -0.2)  # the task direction only: rolled out backwards is no success
    assert not is_success(35.0, 2.0, "unstable")
    g = group_metrics([{"rot_turns": 0.0, "duration": 40.0, "termination": "timeout", "success": False, "ttft": None}])
    assert g["ttt"] == 35.0 and math.isnan(g["ttft"])


def test_contact_migration():
    p = np.full((4, 4, 3), np.nan)
    p[:, 0] = [[0, 0, 0], [0.001, 0, 0], [0.002, 0, 0], [0.002, 0.003, 0]]
    p[:2, 1] = [[0, 0, 0], [0, 0, 0.005]]  # tip 1 loses contact after two samples
    mig = contact_migration(p)
    assert mig == pytest.approx([0.005, 0.005, 0.0, 0.0])
    flicker = np.zeros((40, 4, 3))
    flicker[::2, :, 0] = 0.002  # contact point jumping between two hull features, no net motion
    assert contact_migration(flicker, window=1)[0] == pytest.approx(39 * 0.002)
    assert contact_migration(flicker, window=10)[0] == pytest.approx(0.0, abs=1e-12)
    slide = np.zeros((40, 4, 3))
    slide[:, :, 1] = np.linspace(0, 0.01, 40)[:, None]  # steady 10 mm slide is kept
    assert contact_migration(slide, window=10)[0] == pytest.approx(0.01 * 30 / 39)


def test_ttft_counts_only_turns_in_the_task_direction():
    from eval.sim.metrics import time_to_first_turn

    t = np.linspace(0, 10, 201)
    assert time_to_first_turn(t, -0.2 * t) is None  # two turns the wrong way: no first turn
    assert time_to_first_turn(t, 0.2 * t) == pytest.approx(5.0, abs=0.05)


def test_rotation_increments_split_on_and_off_the_axis_for_any_scaling():
    """0.4 rad about (1, 0, 1)/sqrt 2 against the axis z: 0.4/sqrt 2 about it and 0.4/sqrt 2 off it; then 0.3 rad
    about x: 0 about z, 0.3 off. Neither the axis' length nor the quaternions' norm matters."""
    from eval.sim.metrics import rotation_increments

    d = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
    r1 = axis_angle(d, 0.4)
    r2 = axis_angle(X, 0.3) @ r1
    quats = np.array([mat_to_quat(np.eye(3)), mat_to_quat(r1), mat_to_quat(r2)]) * np.array([[1.0], [3.0], [0.5]])
    on, off = rotation_increments(quats, [0.0, 0.0, 2.0])
    assert on == pytest.approx([0.4 / math.sqrt(2.0), 0.0], abs=1e-12)
    assert off == pytest.approx([0.4 / math.sqrt(2.0), 0.3], abs=1e-12)
    assert cumulative_rotation(quats, [0.0, 0.0, 2.0])[-1] == pytest.approx(0.4 / math.sqrt(2.0) / (2 * math.pi))


def test_axis_drift_is_measured_from_the_first_sample():
    """Tilted 0.2 rad, then 0.5 rad about y, from an axis along x (any length): the largest drift is 0.5 rad
    (0.3 measured from the second sample)."""
    y = np.array([0.0, 1.0, 0.0])
    quats = np.array([mat_to_quat(np.eye(3)), mat_to_quat(axis_angle(y, 0.2)), mat_to_quat(axis_angle(y, 0.5))])
    assert axis_drift(quats, 3.0 * X) == pytest.approx(0.5, abs=1e-9)


def test_contact_migration_edges():
    assert contact_migration(np.zeros((1, 4, 3))).tolist() == [0.0] * 4  # one sample: no path
    assert contact_migration(np.zeros((1, 2, 3))).tolist() == [0.0] * 2  # as many as the tips given
    assert contact_migration(np.zeros((5, 3))).tolist() == [0.0] * 4  # not (N, tips, 3): four zeros
    two = np.zeros((2, 2, 3))
    two[1, 0] = [0.0, 0.004, 0.0]
    assert contact_migration(two).tolist() == pytest.approx([0.004, 0.0])  # two samples are a step
    blocks = np.zeros((4, 2, 3))
    blocks[2:, 1] = [0.0, 0.0, 0.006]
    assert contact_migration(blocks, window=2).tolist() == pytest.approx([0.0, 0.006])  # two blocks: one step
    assert contact_migration(blocks[:3], window=2).tolist() == [0.0, 0.0]  # one block: no path


def test_axis_drift_stays_finite_where_rounding_leaves_the_cosine_past_one():
    """A spin about its own oblique axis (drift 0) and a half turn about a perpendicular axis (drift pi): the
    cosine lands 2.2e-16 outside [-1, 1] on these two, and the drift must stay a number."""
    ax = np.array([0.7415052042025201, 0.5385471155343273, -0.4001712589507583])
    quats = np.array([mat_to_quat(axis_angle(ax, a)) for a in np.linspace(0, 7, 25)])
    assert axis_drift(quats, ax) == pytest.approx(0.0, abs=1e-6)
    ax = np.array([-0.8784069177470692, -0.08266045905288898, -0.4707106705432322])
    perp = np.array([0.0, -0.9849286491846856, 0.1729611401882815])
    flip = np.array([mat_to_quat(np.eye(3)), mat_to_quat(axis_angle(perp, np.pi))])
    assert axis_drift(flip, ax) == pytest.approx(np.pi, abs=1e-9)

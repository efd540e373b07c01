"""Contact landing on synthetic contacts placed in each region: known fractions, time split, pooling."""

import numpy as np
import pytest

import fingertips as ft
from eval.sim.landing import landing_summary, pooled_landing
from fingertips.patch import REGIONS, designed_patch

PATCH = designed_patch(ft.preset("aligned"))
SPEC = ft.preset("aligned")


def _point(region: str) -> list[float]:
    """A point on the aligned tip's surface (tip frame, m) inside ``region``."""
    y_hi, z_hi = PATCH.y_range[1], PATCH.z_range[1]
    return {
        "patch": [SPEC.palmar_x - 0.0005, 0.0, 0.0],  # the palmar face at mid length
        "end": [SPEC.palmar_x - 0.002, 0.0, z_hi + 0.001],  # past the face, on the distal fillet
        "side": [0.0, y_hi + 0.002, 0.0],  # beyond the face's lateral edge
        "back": [SPEC.dorsal_x + 0.0005, 0.0, 0.0],  # the dorsal side
    }[region]


def test_each_region_is_classified_as_itself():
    pts = np.array([_point(r) for r in REGIONS])
    s = landing_summary(PATCH, np.arange(4), np.zeros(4, int), pts, np.tile([1.0, 0, 0], (4, 1)), dt=0.05)
    assert s["fractions"][0] == [0.25, 0.25, 0.25, 0.25]  # one step in each region: a quarter of the time each
    assert s["contact_time"][0] == pytest.approx(0.2) and s["contact_time"][1:] == [0.0, 0.0, 0.0]


def test_simultaneous_contacts_split_their_step():
    """Step 0: two contacts of tip 0 (patch and end) share one unit; step 1: one contact on the patch. So tip 0
    is 3/4 patch and 1/4 end (counting contacts instead of splitting would give 2/3 and 1/3)."""
    pts = np.array([_point("patch"), _point("end"), _point("patch")])
    s = landing_summary(PATCH, np.array([0, 0, 1]), np.array([0, 0, 0]), pts, np.tile([1.0, 0, 0], (3, 1)), 0.05)
    assert s["fractions"][0][:2] == pytest.approx([0.75, 0.25])
    assert s["contact_time"][0] == pytest.approx(0.1)  # two steps of 50 ms
    assert s["patch_fraction"] == pytest.approx(0.75)


def test_tips_are_kept_apart_and_pooled_by_contact_time():
    pts = np.array([_point("patch"), _point("side"), _point("side"), _point("back")])
    s = landing_summary(PATCH, np.array([0, 0, 1, 2]), np.array([0, 1, 1, 3]), pts, np.tile([1.0, 0, 0], (4, 1)), 1.0)
    assert s["fractions"][0] == [1.0, 0.0, 0.0, 0.0]
    assert s["fractions"][1] == [0.0, 0.0, 1.0, 0.0] and s["contact_time"][1] == pytest.approx(2.0)
    assert s["fractions"][3] == [0.0, 0.0, 0.0, 1.0] and s["fractions"][2] == [0.0, 0.0, 0.0, 0.0]
    assert s["patch_fraction"] == pytest.approx(1 / 4)  # 1 s on the patch of 4 s of contact
    # two episodes pooled: weighted by contact time, not averaged per episode
    other = landing_summary(
        PATCH, np.array([0]), np.array([0]), np.array([_point("end")]), np.array([[1.0, 0, 0]]), 3.0
    )
    pooled = pooled_landing([s, other, None])
    assert pooled["patch_fraction"] == pytest.approx(1 / 7)  # 1 s patch of 4 + 3 s
    assert pooled["fractions"][0] == pytest.approx([0.25, 0.75, 0.0, 0.0])
    assert pooled["region_fractions"] == pytest.approx([1 / 7, 3 / 7, 2 / 7, 1 / 7])


def test_no_contact():
    s = landing_summary(PATCH, np.zeros(0, int), np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)), 0.05)
    assert s["patch_fraction"] is None and s["contact_time"] == [0.0] * 4
    assert np.isnan(pooled_landing([s])["patch_fraction"])


def test_mean_normal_per_tip_weighted_by_contact_time():
    """Tip 0: step 0 has two contacts (normals +x and +y, half a unit each), step 1 one (+x, a whole unit): the
    mean is (1.5, 0.5, 0) / |.|; tip 2 touches once (-z); tips 1 and 3 never (no normal)."""
    pts = np.array([_point("patch")] * 4)
    normals = np.array([[1.0, 0, 0], [0, 1.0, 0], [1.0, 0, 0], [0, 0, -1.0]])
    s = landing_summary(PATCH, np.array([0, 0, 1, 1]), np.array([0, 0, 0, 2]), pts, normals, 0.05)
    n0 = np.array([1.5, 0.5, 0.0]) / np.hypot(1.5, 0.5)
    assert s["normal"][0] == pytest.approx(list(n0.round(6)), abs=1e-12)
    assert s["normal"][2] == [0.0, 0.0, -1.0] and s["normal"][1] == [None] * 3 and s["normal"][3] == [None] * 3
    assert s["regions"] == list(REGIONS) == ["patch", "end", "side", "back"]


def test_samples_are_evenly_strided_points_in_mm():
    n = 100  # more contacts than SAMPLES_PER_EPISODE = 48: indices linspace(0, 99, 48), truncated
    pts = np.tile(_point("patch"), (n, 1))
    pts[:, 2] = np.arange(n) * 1e-4  # z = 0.1 mm per contact, so each sample tells its index
    s = landing_summary(PATCH, np.arange(n), np.arange(n) % 4, pts, np.tile([1.0, 0, 0], (n, 1)), 0.05)
    idx = np.linspace(0, n - 1, 48).astype(int)
    assert len(s["samples"]) == 48
    assert [row[0] for row in s["samples"]] == [int(i % 4) for i in idx]
    assert [row[3] for row in s["samples"]] == [round(i * 0.1, 1) for i in idx]
    assert s["samples"][0][1] == round((SPEC.palmar_x - 0.0005) * 1e3, 1)
    few = landing_summary(PATCH, np.arange(3), np.zeros(3, int), pts[:3], np.tile([1.0, 0, 0], (3, 1)), 0.05)
    assert [row[3] for row in few["samples"]] == [0.0, 0.1, 0.2]  # fewer contacts than samples: all of them


def test_contact_time_and_fractions_are_rounded_to_micro_units():
    """Three steps on tip 0, one in each of patch, patch, end, at dt = 1/3 s: 2/3 and 1/3, 1 s."""
    pts = np.array([_point("patch"), _point("patch"), _point("end")])
    s = landing_summary(PATCH, np.arange(3), np.zeros(3, int), pts, np.tile([1.0, 0, 0], (3, 1)), 1 / 3)
    assert s["fractions"][0] == [0.666667, 0.333333, 0.0, 0.0] and s["contact_time"][0] == 1.0
    assert s["patch_fraction"] == 0.666667


def test_one_contact_step_and_steps_that_share_no_unit():
    one = landing_summary(
        PATCH, np.array([0]), np.array([0]), np.array([_point("patch")]), np.array([[1.0, 0, 0]]), 0.1234567
    )
    assert one["patch_fraction"] == 1.0 and one["contact_time"][0] == 0.123457 and len(one["normal"]) == 4
    # (step 4, tip 0) and (step 0, tip 1) are two units of contact time, one each (not one shared unit)
    pts = np.array([_point("patch"), _point("end")])
    s = landing_summary(PATCH, np.array([4, 0]), np.array([0, 1]), pts, np.tile([1.0, 0, 0], (2, 1)), 1.0)
    assert s["contact_time"][:2] == [1.0, 1.0] and s["fractions"][0][0] == 1.0 and s["fractions"][1][1] == 1.0


def test_pooling_short_contacts_and_empty_episodes_anywhere_in_the_list():
    """0.1 s of patch contact on tip 0 only, an empty episode first: everything from that one episode; the
    tips without contact get zero fractions, not NaN."""
    s = landing_summary(
        PATCH, np.array([0, 1]), np.array([0, 0]), np.array([_point("patch")] * 2), np.tile([1.0, 0, 0], (2, 1)), 0.05
    )
    p = pooled_landing([None, {}, s])
    assert p["contact_time"] == pytest.approx([0.1, 0.0, 0.0, 0.0]) and p["patch_fraction"] == pytest.approx(1.0)
    assert p["fractions"][0] == pytest.approx([1.0, 0.0, 0.0, 0.0]) and p["fractions"][1:] == [[0.0] * 4] * 3
    assert p["region_fractions"] == pytest.approx([1.0, 0.0, 0.0, 0.0])
    empty = pooled_landing([None])
    assert empty["contact_time"] == [0.0] * 4 and all(np.isnan(empty["region_fractions"]))


def test_a_short_mean_normal_is_still_unit_and_samples_keep_a_tenth_of_a_mm():
    """One step, two contacts of tip 0 with normals +x and +y: weighted sum (0.5, 0.5, 0), mean normal
    (1, 1, 0) / sqrt 2; a contact at z = 0.12 mm is sampled as 0.1 mm."""
    pts = np.array([_point("patch"), _point("patch")])
    pts[1, 2] = 0.00012
    s = landing_summary(PATCH, np.array([0, 0]), np.array([0, 0]), pts, np.array([[1.0, 0, 0], [0, 1.0, 0]]), 0.05)
    assert s["normal"][0] == pytest.approx([0.707107, 0.707107, 0.0], abs=1e-12)
    assert s["samples"][1][3] == 0.1

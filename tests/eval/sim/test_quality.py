"""Grasp quality q = lambda_min(G G^T) on known contact layouts (paper Eq. (1)-(3))."""

import numpy as np
import pytest

from eval.sim.quality import grasp_gramian, grasp_map, grasp_quality, grasp_quality_batch

R = 0.028


def ring(angles_deg, z=None):
    a = np.radians(angles_deg)
    z = np.zeros(len(a)) if z is None else np.asarray(z)
    return np.stack([R * np.cos(a), R * np.sin(a), z], axis=1)


def test_gramian_is_g_gt():
    r = np.random.default_rng(1).normal(size=(4, 3)) * 0.03
    g = grasp_map(r)
    assert g.shape == (6, 12)
    np.testing.assert_allclose(grasp_gramian(r), g @ g.T, atol=1e-15)
    f = np.random.default_rng(2).normal(size=12)
    w = g @ f
    np.testing.assert_allclose(w[3:], sum(np.cross(r[i], f[3 * i : 3 * i + 3]) for i in range(4)), atol=1e-15)


@pytest.mark.parametrize("k", [2, 3, 4, 6])
def test_force_block_eigenvalues_equal_contact_count_for_centred_contacts(k):
    r = ring(np.arange(k) * 360.0 / k, z=[0.01 * (-1) ** i for i in range(k)] if k % 2 == 0 else None)
    r -= r.mean(axis=0)  # centred: sum r_i = 0
    m = grasp_gramian(r)
    np.testing.assert_allclose(m[:3, 3:], 0, atol=1e-15)  # decoupled
    np.testing.assert_allclose(np.linalg.eigvalsh(m[:3, :3]), [k] * 3)


def test_three_contacts_worse_than_four_spread():
    four_spread = ring([0, 90, 180, 270], z=[0.02, -0.02, 0.02, -0.02])
    four_tight = ring([0, 30, 60, 90], z=[0.02, -0.02, 0.02, -0.02])
    three = ring([0, 30, 60], z=[0.02, -0.02, 0.02])
    q4, q4t, q3 = grasp_quality(four_spread), grasp_quality(four_tight), grasp_quality(three)
    assert q3 < q4t < q4
    assert grasp_quality(np.zeros((0, 3))) == 0.0
    assert grasp_quality(ring([0])) == pytest.approx(0.0, abs=1e-15)  # one contact cannot resist torque about r


def test_batch_matches_single_and_masks_missing_contacts():
    rng = np.random.default_rng(3)
    r = rng.normal(size=(5, 4, 3)) * 0.03
    mask = rng.random((5, 4)) > 0.3
    mask[0] = False
    r[~mask] = np.nan
    got = grasp_quality_batch(r, mask)
    want = [grasp_quality(r[i][mask[i]]) for i in range(5)]
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert got[0] == 0.0

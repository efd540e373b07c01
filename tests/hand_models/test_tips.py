"""Fingertip mass properties and the on-disk tip cache."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import fingertips as ft
from hand_models import HandModelError
from hand_models import kinematics as kin
from hand_models.bases import resolve_base
from hand_models.inertia import combine, tip_inertial
from hand_models.tips import _tip_geometry, tip_geometry


def test_combined_inertia_matches_a_solid_box():
    a = trimesh.creation.box([0.02, 0.01, 0.01])
    a.apply_translation([-0.01, 0, 0])
    b = trimesh.creation.box([0.02, 0.01, 0.01])
    b.apply_translation([0.01, 0, 0])
    got = combine([(a, 1000.0), (b, 1000.0)])
    whole = trimesh.creation.box([0.04, 0.01, 0.01])
    assert got.mass == pytest.approx(whole.volume * 1000.0)
    np.testing.assert_allclose(got.com, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.asarray(got.inertia), whole.moment_inertia * 1000.0, rtol=1e-9, atol=1e-15)


def test_tip_masses_from_geometry_and_materials():
    stock = tip_inertial(ft.preset("stock"))
    assert stock.mass == pytest.approx(0.0168, rel=0.01)  # URDF stock tip mass at STOCK_TIP_DENSITY
    for name in ft.CAST_PRESETS:
        spec = ft.preset(name)
        m = ft.build(spec).meshes()
        want = m["skin"].volume * spec.skin_density + m["core"].volume * spec.core_density
        got = tip_inertial(spec)
        assert got.mass == pytest.approx(want, rel=1e-9)
        assert 0.010 < got.mass < 0.020
        assert np.all(np.linalg.eigvalsh(np.asarray(got.inertia)) > 0)
    heavy = tip_inertial(ft.preset("aligned", core_density=2480.0))
    assert heavy.mass > tip_inertial(ft.preset("aligned")).mass


def test_tip_cache_skips_the_rebuild(tmp_path, quick):
    spec = ft.custom(-20.0, 0.0, name="concave")
    first = tip_geometry(spec, quick, cache=tmp_path)
    assert not first.decomposition.cached and first.decomposition.report["n_hulls"] >= 2
    assert len(list(tmp_path.glob("tip_*.npz"))) == 1 and len(list(tmp_path.glob("*.npz"))) == 2
    _tip_geometry.cache_clear()  # as in a fresh process
    again = tip_geometry(spec, quick, cache=tmp_path)
    assert again.decomposition.cached
    assert again.decomposition.report["key"] == first.decomposition.report["key"]
    np.testing.assert_array_equal(again.visual.vertices, first.visual.vertices)
    assert again.inertial.mass == pytest.approx(first.inertial.mass, rel=1e-12)


def test_named_menagerie_base_needs_robot_descriptions():
    try:
        import robot_descriptions  # noqa: F401
    except ImportError:
        with pytest.raises(HandModelError, match="robot_descriptions"):
            resolve_base("menagerie")
    else:
        assert resolve_base("menagerie").kind == "mjcf"


def test_kinematics_table_is_consistent():
    assert len(kin.JOINT_NAMES) == 16 and kin.JOINT_NAMES[:4] == ("ffj0", "ffj1", "ffj2", "ffj3")
    for f in kin.HAND:
        for link in f.links:
            lo, hi = link.range
            assert lo < hi and np.isclose(np.linalg.norm(link.axis), 1.0)
            assert np.isclose(np.linalg.norm(link.quat()), 1.0)
    # the distal boxes end on the distal end faces (15.7 mm / 31.3 mm from the joint)
    assert kin.finger("ff").links[3].box.half[2] * 2 == pytest.approx(0.0157)
    assert kin.finger("th").links[3].box.half[2] * 2 == pytest.approx(0.0313)

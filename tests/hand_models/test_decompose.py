"""CoACD decomposition: convex shortcut, real multi-hull decomposition, determinism, cache, bad meshes."""

from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh

import fingertips as ft
from hand_models import CoacdParams, HandModelError, decompose
from hand_models.decompose import cache_dir, mesh_key
from hand_models.tips import outer_mesh


@pytest.mark.parametrize("name", ft.PRESET_NAMES)
def test_convex_presets_use_one_exact_hull(name, tmp_path):
    mesh = outer_mesh(ft.preset(name))
    d = decompose(mesh, cache=tmp_path)
    assert d.convex and d.report["n_hulls"] == 1 and len(d.hulls) == 1
    assert d.report["method"].startswith("single convex hull")
    assert abs(d.report["volume_ratio"] - 1.0) <= 1e-3
    assert d.report["surface_distance_max"] < 2e-4  # m


@pytest.fixture(scope="module")
def concave():
    return outer_mesh(ft.custom(-20.0, 0.0, name="concave"))


@pytest.mark.slow
def test_concave_tip_is_decomposed_with_fidelity(concave, quick, tmp_path):
    assert concave.convex_hull.volume > 1.01 * concave.volume  # really concave
    d = decompose(concave, quick, cache=tmp_path)
    r = d.report
    assert not d.convex and r["method"] == "coacd"
    assert 2 <= r["n_hulls"] <= quick.max_convex_hull and len(d.hulls) == r["n_hulls"]
    assert 0.999 < r["volume_ratio"] < 1.02
    assert r["surface_distance_mean"] < 1e-4 and r["surface_distance_max"] < 1e-3
    assert all(h.is_convex for h in d.hulls)
    centroids = [tuple(np.round(h.center_mass, 7)) for h in d.hulls]
    assert centroids == sorted(centroids)  # deterministic order
    # cache: the second call reads the stored hulls, with the same content and report
    t = time.perf_counter()
    again = decompose(concave, quick, cache=tmp_path)
    assert again.cached and time.perf_counter() - t < 1.0
    assert again.report["key"] == r["key"] and again.report["n_hulls"] == r["n_hulls"]
    assert again.report["volume_ratio"] == pytest.approx(r["volume_ratio"], rel=1e-10)
    for a, b in zip(d.hulls, again.hulls):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.faces, b.faces)
    # a rerun without the cache gives the same hulls (CoACD is deterministic for a seed)
    fresh = decompose(concave, quick, cache=tmp_path, use_cache=False)
    for a, b in zip(d.hulls, fresh.hulls):
        np.testing.assert_array_equal(a.vertices, b.vertices)


def test_cache_key_tracks_mesh_and_parameters(concave, quick, tmp_path, monkeypatch):
    k = mesh_key(concave, quick)
    assert k == mesh_key(concave.copy(), quick)
    assert k != mesh_key(concave, CoacdParams(threshold=0.2))
    moved = concave.copy()
    moved.apply_translation([1e-6, 0, 0])
    assert k != mesh_key(moved, quick)
    monkeypatch.setenv("TIPCAST_CACHE", str(tmp_path / "root"))
    assert cache_dir() == tmp_path / "root" / "coacd"
    assert cache_dir(tmp_path / "x") == tmp_path / "x"


def test_bad_meshes_and_parameters_are_rejected(tmp_path):
    box = trimesh.creation.box([0.01, 0.01, 0.01])
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)
    with pytest.raises(HandModelError, match="not a closed solid"):
        decompose(open_box, cache=tmp_path)
    bad = trimesh.Trimesh(
        np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0], [0, 0, 1.0]]),
        np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]]),
        process=False,
    )
    with pytest.raises(HandModelError, match="corrupt"):
        decompose(bad, cache=tmp_path)
    with pytest.raises(HandModelError, match="threshold"):
        CoacdParams(threshold=5.0)
    with pytest.raises(HandModelError, match="max_convex_hull"):
        CoacdParams(max_convex_hull=0)


def test_fidelity_ignores_walls_between_touching_hulls():
    from hand_models.decompose import fidelity

    whole = trimesh.creation.box([0.02, 0.02, 0.02])
    halves = []
    for sign, gap in ((-1, 0.0), (1, 1e-6)):  # one exact contact face, one hairline gap
        h = trimesh.creation.box([0.01, 0.02, 0.02])
        h.apply_translation([sign * (0.005 + gap / 2), 0, 0])
        halves.append(h)
    r = fidelity(whole, halves)
    assert r["n_hulls"] == 2
    assert r["volume_ratio"] == pytest.approx(1.0, abs=1e-3)
    assert r["surface_distance_max"] < 1e-5  # the internal walls (10 mm deep inside) are not counted

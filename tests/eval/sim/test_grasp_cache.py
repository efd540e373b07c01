"""Grasp cache: shared candidates, filters with rejection counts, chunked disk cache keyed by every input."""

import json
from dataclasses import replace

import numpy as np
import pytest

import fingertips as ft
from eval.errors import EvalError
from eval.sim.candidates import CandidateSettings, candidates
from eval.sim.grasp_cache import CHUNK, CacheSettings, cache_key, chunks, grasp_chunk, grasp_set
from eval.sim.interface import HoldPolicy
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.runner import EpisodeSpec, run_episode
from eval.sim.scene import PhysicsSpec, Scene

CYL = PRESET_OBJECTS["cylinder"]


def test_cache_builds_filters_and_reloads(tmp_path):
    gs = grasp_set("stock", CYL, (0, 45), n_candidates=5, cache_dir=tmp_path)
    assert not gs.from_disk and gs.n_candidates == 5
    # the grid's tilts plus the paper's 90 deg steps
    assert set(gs.rejected) == {
        "far",
        "contacts",
        "height",
        "tip_palm",
        "unstable@0",
        "unstable@45",
        "unstable@90",
        "unstable@180",
        "unstable@270",
    }
    n_static_rejects = sum(v for k, v in gs.rejected.items() if not k.startswith("unstable"))
    assert len(gs.grasps) + n_static_rejects == 5  # every candidate is kept or counted once
    assert gs.candidates == sorted(gs.candidates) and set(gs.candidates) <= set(range(5))
    assert 0 in gs.stable_candidates()  # the canonical claw (candidate 0) holds the can at every checked tilt
    assert len(gs.all_stable()) == len(gs.grasps) - sum(v for k, v in gs.rejected.items() if k.startswith("unstable"))
    files = list(tmp_path.glob("grasps-cylinder-*.json"))  # keyed by geometry, not by the tip name (issue 13)
    assert len(files) == 1
    again = grasp_set("stock", CYL, (0, 45), n_candidates=5, cache_dir=tmp_path)
    assert again.from_disk and again.grasps == gs.grasps and again.key == gs.key
    assert again.candidates == gs.candidates and again.stable == gs.stable
    d = json.loads(files[0].read_text())
    assert len(d["grasps"][0]) == 40  # candidate index + xi (23) + initial targets (16)


def test_candidates_are_shared_by_every_fingertip_and_diverse():
    """The same seed gives the same starts whatever tip is mounted; the starts really differ."""
    a = candidates(Scene.create("stock", CYL, 0.0), 40, seed=3)
    b = candidates(Scene.create("aligned", CYL, 0.0), 40, seed=3)
    assert a == b
    assert a[:10] == candidates(Scene.create("stock", CYL, 0.0), 10, seed=3)  # a prefix of any larger set
    assert a != candidates(Scene.create("stock", CYL, 0.0), 40, seed=4)
    pos = np.array([c.obj_pos for c in a[1:]])
    q = np.array([c.q_t for c in a[1:]])
    axis = np.array([0.0, -1.0, 0.0])
    along = (pos - np.asarray(a[0].obj_pos)) @ axis  # offsets from the canonical placement (candidate 0)
    s = CandidateSettings()
    assert np.ptp(along) > 1.2 * s.axial_fraction * CYL.half_height  # axial offsets span most of their range
    assert np.abs(along).max() <= s.axial_fraction * CYL.half_height + 1e-9
    assert np.ptp(q, axis=0).min() > 0.5 * s.joint_noise  # every joint is perturbed (some near a limit, clipped)
    assert len({c.obj_quat for c in a}) == len(a)  # distinct rolls
    with pytest.raises(EvalError, match="joint_noise"):
        CandidateSettings(joint_noise=-0.1)


def test_each_tip_keeps_its_own_stable_subset_of_the_same_candidates(tmp_path):
    stock = grasp_set("stock", CYL, (0,), n_candidates=12, cache_dir=tmp_path)
    aligned = grasp_set("aligned", CYL, (0,), n_candidates=12, cache_dir=tmp_path)
    for gs in (stock, aligned):
        assert set(gs.stable_candidates()) <= set(range(12))
    common = set(stock.stable_candidates()) & set(aligned.stable_candidates())
    assert common  # the pairing has something to pair
    c = sorted(common)[0]
    # the same candidate: the same object placement before closing, different settled grasps per tip
    assert stock.by_candidate()[c].ctrl == aligned.by_candidate()[c].ctrl


def test_chunks_build_in_any_order_resume_and_extend(tmp_path):
    n = CHUNK + 3
    assert chunks(n) == [(0, CHUNK), (CHUNK, n)]
    rec = grasp_chunk("stock", CYL, (0,), n_candidates=n, chunk=1, cache_dir=tmp_path)  # the last chunk first
    assert rec["built"] and (rec["lo"], rec["hi"]) == (CHUNK, n)
    assert not grasp_chunk("stock", CYL, (0,), n_candidates=n, chunk=1, cache_dir=tmp_path)["built"]
    whole = grasp_set("stock", CYL, (0,), n_candidates=n, cache_dir=tmp_path)  # builds only the missing chunk
    assert whole.n_candidates == n and len(list(tmp_path.glob("*.json"))) == 2
    assert all(c < n for c in whole.candidates)
    first = grasp_set("stock", CYL, (0,), n_candidates=CHUNK, cache_dir=tmp_path)
    assert first.from_disk and first.candidates == [c for c in whole.candidates if c < CHUNK]  # reused, not rebuilt
    # a damaged chunk file is rebuilt, not trusted
    path = sorted(tmp_path.glob("*.json"))[0]
    path.write_text("{ not json")
    again = grasp_set("stock", CYL, (0,), n_candidates=n, cache_dir=tmp_path)
    assert again.candidates == whole.candidates and not again.from_disk
    with pytest.raises(EvalError, match="chunk = 5"):
        grasp_chunk("stock", CYL, (0,), n_candidates=n, chunk=5, cache_dir=tmp_path)


def test_every_input_of_the_cache_key_changes_it():
    """One change per input: a stale cache could otherwise be reused silently."""
    tip, phys, cs, cand = ft.preset("aligned"), PhysicsSpec(), CacheSettings(), CandidateSettings()
    base = dict(
        tip=tip,
        obj=CYL,
        tilts=(0.0, 90.0),
        physics=phys,
        task_axis_h=(0.0, -1.0, 0.0),
        seed=0,
        settings=cs,
        cand=cand,
        model_xml="<mujoco/>",
        lo=0,
        hi=50,
    )
    k0 = cache_key(**base)
    changes = {
        "tip": ft.preset("orth"),
        "obj": CYL.with_(mass=0.03),
        "tilts": (0.0, 45.0),
        "physics": replace(phys, sim=replace(phys.sim, timestep=0.001)),
        "task_axis_h": (0.0, 1.0, 0.0),
        "seed": 1,
        "settings": replace(cs, hold_s=0.5),
        "cand": replace(cand, joint_noise=0.05),
        "model_xml": "<mujoco model='x'/>",
        "lo": 50,
        "hi": 100,
    }
    keys = {name: cache_key(**{**base, name: v}) for name, v in changes.items()}
    assert all(k != k0 for k in keys.values()), [n for n, k in keys.items() if k == k0]
    assert len(set(keys.values())) == len(keys)
    assert cache_key(**base) == k0
    assert cache_key(**{**base, "tilts": (90.0, 0.0, 360.0)}) == k0  # the same checked tilts (sorted, mod 360)


def test_cached_grasps_meet_the_filters_and_hold(tmp_path):
    box = PRESET_OBJECTS["cuboid"]
    gs = grasp_set("stock", box, (0,), n_candidates=4, cache_dir=tmp_path, settings=CacheSettings(hold_s=0.5))
    assert gs.stable_grasps()
    for tilt in (0.0, 180.0):
        scene = Scene.create("stock", box, tilt)
        for g in gs.stable_grasps()[:2]:
            r = run_episode(scene, HoldPolicy(), g, seed=0, spec=EpisodeSpec(cap_s=1.0))
            assert r.summary["termination"] == "timeout"
            assert r.tip_mask[0].sum() >= 3
            assert np.linalg.norm(np.asarray(g.obj_pos) - r.obj_pos_h[-1]) < 0.01


def test_no_stable_grasp_means_no_grasp_not_a_fallback(tmp_path):
    """A cache whose candidates all fail gives no grasp; the grid then records the cell as no_grasp."""
    gs = grasp_set("stock", CYL, (0,), n_candidates=2, cache_dir=tmp_path, settings=CacheSettings(max_shift=1e-9))
    assert gs.grasps and not gs.stable_grasps()  # they pass the static filters but none holds within 1 nm
    assert gs.rejected["unstable@0"] == len(gs.grasps)  # the first checked tilt ends the check

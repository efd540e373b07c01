"""Initial grasp cache: filters with rejection counts, disk cache keyed by a hash of the inputs."""

import json

import numpy as np

from eval.sim.grasp_cache import CacheSettings, grasp_set
from eval.sim.interface import HoldPolicy
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.runner import EpisodeSpec, run_episode
from eval.sim.scene import Scene


def test_cache_builds_filters_and_reloads(tmp_path):
    cyl = PRESET_OBJECTS["cylinder"]
    gs = grasp_set("stock", cyl, (0, 45), n_candidates=5, cache_dir=tmp_path)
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
    assert len(gs.all_stable()) >= 1  # the canonical claw holds the can at every checked tilt
    assert len(gs.all_stable()) == len(gs.grasps) - sum(v for k, v in gs.rejected.items() if k.startswith("unstable"))
    files = list(tmp_path.glob("grasps-cylinder-*.json"))  # keyed by geometry, not by the tip name (issue 13)
    assert len(files) == 1
    again = grasp_set("stock", cyl, (0, 45), n_candidates=5, cache_dir=tmp_path)
    assert again.from_disk and again.grasps == gs.grasps and again.key == gs.key
    # any input change gives another key
    other = grasp_set("stock", cyl.with_(mass=0.03), (0, 45), n_candidates=5, cache_dir=tmp_path)
    assert other.key != gs.key and len(list(tmp_path.glob("*.json"))) == 2
    d = json.loads(files[0].read_text())
    assert len(d["grasps"][0]) == 39  # xi (23) + initial targets (16)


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
    cyl = PRESET_OBJECTS["cylinder"]
    gs = grasp_set("stock", cyl, (0,), n_candidates=2, cache_dir=tmp_path, settings=CacheSettings(max_shift=1e-9))
    assert gs.grasps and not gs.stable_grasps()  # they pass the static filters but none holds within 1 nm

"""Objects: the paper's set, custom primitives and meshes (mass, friction) in real scenes."""

import numpy as np
import pytest
import trimesh

from eval import EvalError
from eval.sim.canonical import canonical_grasp
from eval.sim.interface import HoldPolicy
from eval.sim.objects import PRESET_OBJECTS, parse_object
from eval.sim.runner import EpisodeSpec, run_episode
from eval.sim.scene import Scene


def test_presets_match_the_paper():
    c, b, s = PRESET_OBJECTS["cylinder"], PRESET_OBJECTS["cuboid"], PRESET_OBJECTS["ball"]
    assert (c.shape, c.size, c.mass) == ("cylinder", (0.028, 0.065), 0.017)
    assert (b.shape, b.size, b.mass) == ("box", (0.03, 0.03, 0.06), 0.047)
    assert (s.shape, s.size, s.mass) == ("sphere", (0.025,), 0.018)


def test_parse_custom_primitives():
    o = parse_object("cylinder:40x100:25:1.5")
    assert o.size == pytest.approx((0.02, 0.05)) and o.mass == pytest.approx(0.025) and o.friction == 1.5
    assert parse_object("box:50x40x30:30").size == pytest.approx((0.025, 0.02, 0.015))
    assert parse_object("sphere:60:20").size == pytest.approx((0.03,))
    for bad, msg in (
        ("cone:1:2", "object = 'cone:1:2'"),
        ("box:50x40:30", "need 3 values"),
        ("sphere:60:heavy", "must be numbers"),
        ("sphere:6000:20", "size ="),
        ("cylinder:40x100:9000", "mass ="),
    ):
        with pytest.raises(EvalError, match=msg):
            parse_object(bad)


def test_scene_uses_object_mass_friction_and_contacts():
    o = parse_object("cylinder:56x130:30:0.8")
    scene = Scene.create("stock", o, 0.0)
    m = scene.model
    assert m.body_mass[scene.obj_body] == pytest.approx(0.030)
    assert m.geom_friction[scene.obj_geom][0] == pytest.approx(0.8)
    assert m.geom_condim[scene.obj_geom] == 4 and m.opt.timestep == pytest.approx(0.002)
    assert m.geom_priority[scene.obj_geom] > m.geom_priority[np.where(scene.tip_of_geom >= 0)[0]].max()
    np.testing.assert_allclose(m.actuator_gainprm[scene.act_ids, 0], 3.0)
    np.testing.assert_allclose(m.dof_damping[scene.dofadr], 0.1)


@pytest.mark.slow
def test_mesh_object(tmp_path):
    path = tmp_path / "hex.stl"
    trimesh.creation.cylinder(radius=0.028, height=0.13, sections=6).export(path)
    o = parse_object(f"mesh:{path}:20")
    assert o.shape == "mesh" and o.half_height == pytest.approx(0.065)
    scene = Scene.create("stock", o, 0.0)
    assert scene.model.body_mass[scene.obj_body] == pytest.approx(0.020)
    r = run_episode(scene, HoldPolicy(), canonical_grasp(scene), seed=0, spec=EpisodeSpec(cap_s=1.0))
    assert r.summary["termination"] == "timeout"
    with pytest.raises(EvalError, match="does not exist"):
        parse_object("mesh:/nonexistent.stl:20")

"""Simulation options are pinned in every model tipcast builds and recorded with the MuJoCo version."""

import mujoco
import pytest

import fingertips as ft
from hand_models import HandModelError, builtin_spec, variant_spec
from hand_models.physics import SimOptions

MULTI, NATIVE = int(mujoco.mjtDisableBit.mjDSBL_MULTICCD), int(mujoco.mjtDisableBit.mjDSBL_NATIVECCD)


def test_flags_are_set_both_ways():
    spec = mujoco.MjSpec()
    SimOptions(multiccd=False, nativeccd=False).apply(spec)
    assert spec.option.disableflags & MULTI and spec.option.disableflags & NATIVE
    SimOptions().apply(spec)
    assert not spec.option.disableflags & MULTI and not spec.option.disableflags & NATIVE
    m = builtin_spec().compile()
    assert m.opt.timestep == 0.002 and m.opt.impratio == 10.0 and not m.opt.disableflags & MULTI
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON


def test_variants_of_any_base_pin_the_options(shared_allegro):
    base = shared_allegro / "menagerie_wonik_allegro" / "right_hand.xml"
    m = variant_spec(ft.preset("aligned"), base=str(base)).compile()
    assert m.opt.impratio == 10.0 and not m.opt.disableflags & MULTI and m.opt.iterations == 100


def test_options_record_the_mujoco_version_and_refuse_bad_values():
    d = SimOptions().to_dict()
    assert d["mujoco"] == mujoco.__version__ and d["multiccd"] is True
    with pytest.raises(HandModelError, match="timestep"):
        SimOptions(timestep=0.01)
    with pytest.raises(HandModelError, match="cone"):
        SimOptions(cone="round")


def test_grid_config_hash_follows_physics_and_version():
    from dataclasses import replace

    from eval.api import make_grid
    from eval.experiment.spec import GridSpec
    from eval.sim.scene import PhysicsSpec
    from hand_models.physics import SimOptions

    g = make_grid(fingertips="stock", objects="cylinder", tilts="0", episodes=1, policy="hold")
    assert g.config()["physics"]["mujoco"] == mujoco.__version__
    other = replace(g, physics=PhysicsSpec(sim=SimOptions(multiccd=False)))
    assert isinstance(other, GridSpec) and other.config_hash() != g.config_hash()


def test_joint_dynamics_are_part_of_the_physics_and_checked():
    from dataclasses import replace

    from eval import EvalError
    from eval.api import make_grid
    from eval.sim.scene import PhysicsSpec

    g = make_grid(fingertips="stock", objects="cylinder", tilts="0", episodes=1, policy="hold")
    assert g.config()["physics"]["frictionloss"] == 0.0 and g.config()["physics"]["armature"] == 0.0
    assert replace(g, physics=PhysicsSpec(frictionloss=0.01)).config_hash() != g.config_hash()
    for bad in ({"armature": -1.0}, {"frictionloss": float("nan")}, {"frictionloss": 11.0}):
        with pytest.raises(EvalError, match=next(iter(bad))):
            PhysicsSpec(**bad)

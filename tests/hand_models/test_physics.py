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


def test_physics_spec_holds_the_one_sim_options_type_and_keys_journals_flat():
    """eval's PhysicsSpec keeps the MuJoCo options as a SimOptions (no copy of its fields); its dict stays flat,
    as every journal and grasp cache has keyed it, and reads back to the same spec."""
    from dataclasses import fields

    from eval import EvalError
    from eval.sim.scene import PhysicsSpec

    ph = PhysicsSpec(sim=SimOptions(timestep=0.001, multiccd=False), kp=2.5)
    d = ph.to_dict()
    own = {f.name for f in fields(PhysicsSpec)} - {"sim"}
    assert set(d) == {f.name for f in fields(SimOptions)} | own | {"mujoco"}
    assert d["timestep"] == 0.001 and d["multiccd"] is False and d["kp"] == 2.5 and ph.timestep == 0.001
    assert ph.sim_options() is ph.sim and PhysicsSpec.from_dict(d) == ph
    assert PhysicsSpec.from_dict(PhysicsSpec().to_dict()) == PhysicsSpec()
    assert not set(f.name for f in fields(SimOptions)) & own  # nothing repeated
    with pytest.raises(EvalError, match="unknown settings bogus"):
        PhysicsSpec.from_dict({**d, "bogus": 1})
    with pytest.raises(EvalError, match="timestep"):
        PhysicsSpec.from_dict({**d, "timestep": 0.5})

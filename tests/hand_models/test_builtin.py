"""The embedded Allegro model: names, gains, frames, determinism, and FK against Menagerie and its URDF."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import hand_models as hm
from hand_models import kinematics as kin
from hand_models.urdf import builtin_urdf


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return hm.builtin_spec().compile()


def _names(m, obj, n):
    return [mujoco.mj_id2name(m, obj, i) for i in range(n)]


def test_names_follow_menagerie(model):
    assert _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt) == list(hm.JOINT_NAMES)
    assert _names(model, mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu) == list(hm.ACTUATOR_NAMES)
    bodies = set(_names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody))
    assert {"palm", *(f"{f}_{link}" for f in kin.FINGERS for link in (*kin.LINKS, "tip"))} <= bodies
    for f in kin.FINGERS:
        assert model.site(f"{f}_tip_site").bodyid[0] == model.body(f"{f}_tip").id
        assert model.geom(f"{f}_tip_collision_0").bodyid[0] == model.body(f"{f}_tip").id


def test_gains_ranges_and_tip_frames(model):
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], kin.KP)
    np.testing.assert_allclose(model.actuator_biasprm[:, 1], -kin.KP)
    np.testing.assert_allclose(model.dof_damping, kin.DAMPING)
    np.testing.assert_allclose(model.actuator_forcerange, [[-0.5, 0.5]] * 16)
    np.testing.assert_allclose(model.actuator_ctrlrange, model.jnt_range)
    for f in kin.HAND:
        b = model.body(f.tip_body)
        assert b.parentid[0] == model.body(f.distal_body).id
        np.testing.assert_allclose(b.pos, [0, 0, f.tip_offset])
        np.testing.assert_allclose(b.quat, [1, 0, 0, 0])
        np.testing.assert_allclose(model.site(f"{f.name}_tip_site").pos, 0.0)
    tip = model.geom("ff_tip_collision_0")
    assert tip.condim[0] == 4
    np.testing.assert_allclose(tip.solref, [0.004, 1.0])
    np.testing.assert_allclose(tip.solimp[:3], [0.95, 0.99, 0.001])


def test_steps_without_nan(model):
    data = mujoco.MjData(model)
    data.ctrl[:] = model.actuator_ctrlrange.mean(axis=1)
    mujoco.mj_step(model, data, 1000)
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
    np.testing.assert_allclose(data.qpos, data.ctrl, atol=0.15)  # position control reaches its targets


def test_mjcf_and_urdf_are_deterministic():
    a, b = hm.builtin_spec().to_xml(), hm.builtin_spec().to_xml()
    assert a == b
    assert builtin_urdf() == builtin_urdf()
    mujoco.MjModel.from_xml_string(a)  # the written MJCF reloads


def _tips_mujoco(m: mujoco.MjModel, q: np.ndarray, site: bool) -> np.ndarray:
    d = mujoco.MjData(m)
    for i, j in enumerate(kin.JOINT_NAMES):
        d.qpos[m.joint(j).qposadr[0]] = q[i]
    mujoco.mj_kinematics(m, d)
    palm = d.body("palm")
    r, p = palm.xmat.reshape(3, 3), palm.xpos
    out = []
    for f in kin.HAND:
        if site:
            x = d.site(f"{f.name}_tip_site").xpos
        else:  # Menagerie: tip bodies sit at the distal frame; the tip frame is tip_offset further along z
            b = d.body(f.tip_body)
            x = b.xpos + b.xmat.reshape(3, 3) @ [0, 0, f.tip_offset]
        out.append(r.T @ (x - p))  # palm frame F_h
    return np.array(out)


def test_fk_matches_menagerie_and_urdf(upstream, tmp_path):
    import yourdfpy

    men = mujoco.MjModel.from_xml_path(str(upstream["menagerie"]))
    emb = hm.builtin_spec().compile()
    path = tmp_path / "allegro.urdf"
    path.write_text(builtin_urdf())
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    urdf_mj = mujoco.MjModel.from_xml_path(str(path))
    rng = np.random.default_rng(7)
    lo, hi = men.jnt_range[:, 0], men.jnt_range[:, 1]
    assert [men.joint(i).name for i in range(men.njnt)] == list(kin.JOINT_NAMES)
    for _ in range(25):
        q = rng.uniform(lo, hi)
        ref = _tips_mujoco(men, q, site=False)
        np.testing.assert_allclose(_tips_mujoco(emb, q, site=True), ref, atol=1e-4)
        urdf.update_cfg(dict(zip(kin.JOINT_NAMES, q)))
        tips = np.array([urdf.get_transform(f.tip_body, "palm")[:3, 3] for f in kin.HAND])
        np.testing.assert_allclose(tips, ref, atol=1e-4)
        # the URDF compiled by MuJoCo (tip links kept as bodies) agrees too
        d = mujoco.MjData(urdf_mj)
        for i, j in enumerate(kin.JOINT_NAMES):
            d.qpos[urdf_mj.joint(j).qposadr[0]] = q[i]
        mujoco.mj_kinematics(urdf_mj, d)
        np.testing.assert_allclose([d.body(f.tip_body).xpos for f in kin.HAND], ref, atol=1e-4)
    # the tips move: the test can fail
    assert np.ptp(_tips_mujoco(emb, hi, True) - _tips_mujoco(emb, lo, True)) > 0.01

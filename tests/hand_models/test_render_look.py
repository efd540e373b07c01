"""Render copies of hand models (hand_models.render_look, hand_models.camera): visual-only additions, the
tinted designed patch, Menagerie meshes kept, camera framing. No GL needed."""

import mujoco
import numpy as np

import fingertips as ft
from fingertips.patch import classify, designed_patch
from hand_models import variant_spec
from hand_models.camera import View, frame_camera
from hand_models.render_look import PATCH_LIFT, RenderLook, decorate_hand, patch_mesh, stock_patch_mesh


def _stl(spec, name="ff_tip_visual") -> bytes:
    return spec.assets[spec.mesh(spec.geom(name).meshname).file]


def test_patch_mesh_is_the_designed_patch_lifted():
    tip = ft.preset("sphere")
    spec = variant_spec(tip)
    verts, faces = patch_mesh(tip, _stl(spec))
    assert len(faces) > 50
    centroids = verts[faces].mean(axis=1)
    assert np.all(classify(designed_patch(tip), centroids) == 0)  # every overlay face on the patch
    p = designed_patch(tip)
    assert abs(verts[:, 0].max() - (p.palmar_x + PATCH_LIFT)) < 2e-4  # the face's apex, lifted outward


def test_stock_tip_gets_the_cap_its_landing_counts_as_patch():
    """The stock tip's overlay is the cap of its capsule that classify() counts as patch (about 6 x 6 mm around
    the palmar apex), not the cast tips' 21 x 20 mm face; every decorated stock finger carries one."""
    tip = ft.preset("stock")
    verts, faces = stock_patch_mesh(tip, 0.012, 0.0055, np.array([0.0, 0.0, -0.0055]))
    centroids = verts[faces].mean(axis=1)
    assert len(faces) > 100 and np.mean(classify(designed_patch(tip), centroids) == 0) > 0.95
    assert np.ptp(verts[:, 1]) < 0.008 and np.ptp(verts[:, 2]) < 0.008 and verts[:, 0].min() > 0.011
    spec = variant_spec(tip)
    names = decorate_hand(spec, tip)
    assert len(names) == 4 and all(spec.geom(n).contype == 0 for n in names)


def test_decoration_is_visual_only_and_adds_no_freedom():
    tip = ft.preset("aligned")
    spec = variant_spec(tip)
    ref = spec.copy().compile()
    names = decorate_hand(spec, tip, RenderLook(), cameras={"palm": 2, "ff_tip": 1})
    m = spec.compile()
    assert (m.nq, m.nv, m.nbody, m.nu) == (ref.nq, ref.nv, ref.nbody, ref.nu)
    assert names == [f"tc_{f}_patch" for f in ("ff", "mf", "rf", "th")]
    added = [i for i in range(m.ngeom) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "").startswith("tc_")]
    assert len(added) == 5 and all(m.geom_contype[i] == 0 and m.geom_conaffinity[i] == 0 for i in added)

    def colliding(mm):
        return sorted(
            mujoco.mj_id2name(mm, mujoco.mjtObj.mjOBJ_GEOM, i) or ""
            for i in range(mm.ngeom)
            if mm.geom_contype[i] or mm.geom_conaffinity[i]
        )

    assert colliding(m) == colliding(ref)
    assert m.ncam == 3 and all(m.light_active[: m.nlight - 2] == 0)  # the model's own lights off, two added
    assert m.vis.quality.offsamples == 0


def test_menagerie_base_keeps_its_meshes(upstream):
    tip = ft.preset("aligned")
    spec = variant_spec(tip, base=upstream["menagerie"])
    decorate_hand(spec, tip)
    m = spec.compile()
    links = [
        i
        for i in range(m.ngeom)
        if m.geom_group[i] == 2 and m.geom_bodyid[i] != m.body("ff_tip").id and m.geom_contype[i] == 0
    ]
    assert links and all(m.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH for i in links)
    mats = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_MATERIAL, m.geom_matid[i]) for i in links}
    assert "tc_link" not in mats  # Menagerie's own materials


def test_frame_camera_fits_the_points():
    pts = np.array([[0.0, -0.05, 0.0], [0.0, 0.05, 0.0], [0.02, 0.0, 0.1], [-0.02, 0.0, -0.03]])
    view = View("v", (1.0, 0.2, 0.1), (0.0, 0.0, 1.0), margin=1.0, fovy_deg=40.0)
    pos, quat, _ = frame_camera(view, pts, aspect=4 / 3)
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, quat)
    r = r.reshape(3, 3)
    local = (pts - pos) @ r  # camera frame: looking along -z
    assert np.all(local[:, 2] < 0)
    tan_v = np.tan(np.radians(20.0))
    assert np.all(np.abs(local[:, 1] / -local[:, 2]) <= tan_v + 1e-9)
    assert np.all(np.abs(local[:, 0] / -local[:, 2]) <= tan_v * 4 / 3 + 1e-9)
    assert np.isclose(
        max(
            np.max(np.abs(local[:, 1] / -local[:, 2])) / tan_v,
            np.max(np.abs(local[:, 0] / -local[:, 2])) / (tan_v * 4 / 3),
        ),
        1.0,
    )  # as close as fits

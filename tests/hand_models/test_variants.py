"""Variant folders on the embedded base and on the upstream Menagerie / SimLab / HORA models."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata

import mujoco
import numpy as np
import pytest

import fingertips as ft
import hand_models as hm
from fingertips.common import sha256_file
from hand_models import kinematics as kin
from hand_models.bases import base_spec, resolve_base
from hand_models.compare import diff_models
from hand_models.inertia import tip_inertial

REPO_CLI = [sys.executable, "-c", "import cli; cli.main()"]


@pytest.fixture(scope="module")
def builtin_variants(tmp_path_factory, quick):
    out = tmp_path_factory.mktemp("variants")
    paths = hm.write_variants(ft.all_presets(), out, coacd=quick)
    return {p.name: p for p in paths}


def _step(model: mujoco.MjModel, n: int = 1000) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.ctrl[:] = model.actuator_ctrlrange.mean(axis=1)
    mujoco.mj_step(model, data, n)
    return data


def _tip_site_palm(model: mujoco.MjModel, q=None) -> np.ndarray:
    d = mujoco.MjData(model)
    if q is not None:
        for i, j in enumerate(kin.JOINT_NAMES):
            d.qpos[model.joint(j).qposadr[0]] = q[i]
    mujoco.mj_kinematics(model, d)
    palm = d.body("palm")
    return np.array([palm.xmat.reshape(3, 3).T @ (d.site(s).xpos - palm.xpos) for s in kin.TIP_SITES])


def test_every_variant_folder_compiles_steps_and_loads_as_urdf(builtin_variants, quick):
    import yourdfpy

    assert sorted(builtin_variants) == sorted(ft.PRESET_NAMES)
    builtin = hm.builtin_spec().compile()
    for name, folder in builtin_variants.items():
        model = mujoco.MjModel.from_xml_path(str(folder / hm.MJCF_NAME))
        data = _step(model)
        assert np.isfinite(data.qpos).all(), name
        assert diff_models(builtin, model, tol=1e-6) == [], name  # MJCF text keeps 6 significant digits
        assert diff_models(builtin, hm.variant_spec(ft.preset(name), coacd=quick).compile(), tol=1e-12) == [], name
        manifest = json.loads((folder / "manifest.json").read_text())
        n = manifest["decomposition"]["n_hulls"]
        for f in kin.FINGERS:
            assert [model.geom(f"{f}_tip_collision_{i}").bodyid[0] for i in range(n)] == [model.body(f"{f}_tip").id] * n
        tips = [model.body(t).id for t in kin.TIP_BODIES]
        np.testing.assert_allclose(model.body_mass[tips], tip_inertial(ft.preset(name)).mass, rtol=1e-5)
        assert not np.allclose(model.body_mass[tips], builtin.body_mass[tips]) or name == "stock"
        np.testing.assert_allclose(_tip_site_palm(model), _tip_site_palm(builtin), atol=1e-6)
        urdf = yourdfpy.URDF.load(
            str(folder / hm.URDF_NAME),
            force_collision_mesh=False,
            build_collision_scene_graph=True,
            load_collision_meshes=True,
        )
        cols = urdf.link_map["ff_tip"].collisions
        assert [c.name for c in cols] == [f"ff_tip_collision_{i}" for i in range(n)]
        assert all(c.geometry.mesh is not None for c in cols)
        umodel = mujoco.MjModel.from_xml_path(str(folder / hm.URDF_NAME))
        assert umodel.njnt == 16 and np.isfinite(_step(umodel, 200).qpos).all()
        for rel, digest in manifest["files"].items():
            assert sha256_file(folder / rel) == digest, rel
        assert manifest["tools"]["mujoco"] == mujoco.__version__
        assert manifest["tools"] == {k: metadata.version(k) for k in manifest["tools"]}


def test_outputs_are_byte_identical(builtin_variants, quick, tmp_path):
    again = hm.write_variant(ft.preset("aligned"), tmp_path / "aligned", coacd=quick)
    first = builtin_variants["aligned"]
    files = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for rel in files:
        assert (first / rel).read_bytes() == (again / rel).read_bytes(), rel
    assert (
        hm.variant_spec(ft.preset("orth"), coacd=quick).to_xml()
        == hm.variant_spec(ft.preset("orth"), coacd=quick).to_xml()
    )


def test_variant_spec_is_fresh_and_contact_settable(quick):
    a = hm.variant_spec(ft.preset("flat"), coacd=quick, contact=hm.TipContact().with_friction(1.4))
    b = hm.variant_spec(ft.preset("flat"), coacd=quick)
    assert a is not b
    ma, mb = a.compile(), b.compile()
    assert ma.geom("th_tip_collision_0").friction[0] == pytest.approx(1.4)
    assert mb.geom("th_tip_collision_0").friction[0] == pytest.approx(1.0)
    assert mb.geom("th_tip_collision_0").condim[0] == 4


def test_concave_tip_gets_several_named_hulls(quick):
    spec = ft.custom(-20.0, 0.0, name="concave")
    model = hm.variant_spec(spec, coacd=quick).compile()
    hulls = [model.geom(i).name for i in range(model.ngeom) if model.geom(i).name.startswith("rf_tip_collision_")]
    assert len(hulls) >= 2
    assert np.isfinite(_step(model).qpos).all()


@pytest.mark.parametrize("which", ["menagerie", "simlab", "hora"])
def test_upstream_bases_keep_everything_but_the_tips(which, upstream, quick, tmp_path):
    import yourdfpy

    path = upstream[which]
    base = base_spec(resolve_base(path)).compile()
    folder = hm.write_variant(ft.preset("aligned"), tmp_path / which, base=path, coacd=quick)
    model = mujoco.MjModel.from_xml_path(str(folder / hm.MJCF_NAME))
    assert diff_models(base, model, tol=1e-6) == []  # MJCF text keeps 6 significant digits
    assert diff_models(base, hm.variant_spec(ft.preset("aligned"), base=path, coacd=quick).compile(), tol=1e-12) == []
    assert np.isfinite(_step(model).qpos).all()
    # tip sites sit at the Allegro tip frame: distal frame + tip offset along z
    rng = np.random.default_rng(3)
    q = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
    d = mujoco.MjData(model)
    d.qpos[:] = q
    mujoco.mj_kinematics(model, d)
    for f in kin.HAND:
        dist = d.body(f.distal_body)
        want = dist.xpos + dist.xmat.reshape(3, 3) @ [0, 0, f.tip_offset]
        np.testing.assert_allclose(d.site(f"{f.name}_tip_site").xpos, want, atol=1e-9)
    assert not (tmp_path / which / "meshes" / "base").is_symlink()
    urdf = yourdfpy.URDF.load(
        str(folder / hm.URDF_NAME),
        force_collision_mesh=False,
        build_collision_scene_graph=True,
        load_collision_meshes=True,
    )
    th_tip = "th_tip" if which == "menagerie" else "link_15.0_tip"
    assert [c.name for c in urdf.link_map[th_tip].collisions] == ["th_tip_collision_0"]
    umodel = mujoco.MjModel.from_xml_path(str(folder / hm.URDF_NAME))
    assert np.isfinite(_step(umodel, 200).qpos).all()
    # the URDF has the MJCF's kinematics: same tip positions at a random configuration
    urdf.update_cfg(dict(zip(urdf.actuated_joint_names, q[[model.joint(j).id for j in _urdf_to_mj(urdf)]])))
    for f in kin.HAND:
        tip_link = f.tip_body if which == "menagerie" else f"link_{4 * kin.FINGERS.index(f.name) + 3}.0_tip"
        palm = "palm" if which == "menagerie" else ("palm_link" if which == "simlab" else "base_link")
        x = urdf.get_transform(tip_link, palm)
        want = d.body("palm").xmat.reshape(3, 3).T @ (d.site(f"{f.name}_tip_site").xpos - d.body("palm").xpos)
        tip_T = np.eye(4)
        if which == "menagerie":
            tip_T[2, 3] = f.tip_offset  # Menagerie tip bodies sit at the distal frame
        np.testing.assert_allclose((x @ tip_T)[:3, 3], want, atol=1e-5)


def _urdf_to_mj(urdf) -> list[str]:
    from hand_models.bases import URDF_JOINTS

    return [URDF_JOINTS.get(n, n) for n in urdf.actuated_joint_names]


def _cli(*args, cwd):
    import os
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    env = dict(os.environ, PYTHONPATH=str(repo))
    return subprocess.run([*REPO_CLI, *args], cwd=cwd, env=env, capture_output=True, text=True)


@pytest.mark.slow
def test_cli_bad_inputs_exit_2_without_output(tmp_path):
    no_tips = tmp_path / "no_tips.xml"
    no_tips.write_text('<mujoco><worldbody><body name="palm"><geom size="0.01"/></body></worldbody></mujoco>')
    bad_mesh = tmp_path / "bad_mesh.xml"
    (tmp_path / "junk.stl").write_bytes(b"solid junk\nthis is not a mesh\n")
    bad_mesh.write_text(
        '<mujoco><asset><mesh file="junk.stl"/></asset><worldbody><body name="ff_tip">'
        '<geom type="mesh" mesh="junk"/></body></worldbody></mujoco>'
    )
    for base, needle in (
        (tmp_path / "missing.xml", "is not a file"),
        (no_tips, "no Allegro tip bodies"),
        (bad_mesh, "does not load"),
        (tmp_path / "junk.stl", "suffix"),
    ):
        out = tmp_path / f"out_{base.stem}"
        r = _cli("hand", "--preset", "aligned", "--out", str(out), "--base", str(base), cwd=tmp_path)
        assert r.returncode == 2, r.stderr
        assert r.stderr.startswith("tipcast: error: base = ") and needle in r.stderr and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
        assert not out.exists()
    for flag, value, needle in (("--coacd-threshold", "7", "threshold"), ("--friction", "-1", "friction")):
        r = _cli("hand", "--preset", "aligned", "--out", str(tmp_path / "o"), flag, value, cwd=tmp_path)
        assert r.returncode == 2 and needle in r.stderr and not (tmp_path / "o").exists()


@pytest.mark.slow
def test_cli_hand_with_render(tmp_path):
    r = _cli(
        "hand",
        "--preset",
        "sphere",
        "--out",
        str(tmp_path / "hands"),
        "--render",
        "--coacd-threshold",
        "0.05",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    folder = tmp_path / "hands" / "sphere"
    assert "convex: single hull" in r.stdout
    png = (folder / "hand.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    import imageio.v3 as iio

    img = iio.imread(folder / "hand.png")
    assert img.shape == (480, 1280, 3) and img.std() > 5  # full hand + 2 x 2 close-ups; not a blank frame
    assert "render: " in r.stdout and "hand.png (1280x480 px" in r.stdout
    assert json.loads((folder / "manifest.json").read_text())["files"]["hand.png"]


def _stl_triangles(path) -> np.ndarray:
    """(n, 3, 3) float32 triangles exactly as a binary STL file holds them."""
    raw = path.read_bytes()
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    return np.frombuffer(raw[84:], dtype=rec)["v"].astype(np.float64)


def _closed_and_clean(path) -> tuple[bool, int]:
    """(every edge shared by exactly two triangles after merging equal vertices, zero-area triangles)."""
    t = _stl_triangles(path)
    verts, idx = np.unique(t.reshape(-1, 3), axis=0, return_inverse=True)
    faces = idx.reshape(-1, 3)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    area = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    return bool((counts == 2).all()), int((area == 0).sum())


def test_simulator_meshes_are_watertight_files(builtin_variants):
    """Every hull and visual STL of every preset variant is closed as written (float32), no zero-area facets
    (aligned and orth hulls used to have 3-4 disconnected facets)."""
    for name, folder in builtin_variants.items():
        for stl in sorted((folder / "meshes").glob("*.stl")):
            closed, zero = _closed_and_clean(stl)
            assert closed and zero == 0, (name, stl.name)


def test_surface_distance_does_not_depend_on_face_order():
    """The fidelity report is computed on a canonical union surface: shuffled hull faces, same numbers."""
    import trimesh

    from hand_models.decompose import canonical_mesh, fidelity, watertight_hull
    from hand_models.tips import outer_mesh

    mesh = outer_mesh(ft.preset("sphere"))
    hull = watertight_hull(mesh.vertices)
    rng = np.random.default_rng(0)
    perm_v = rng.permutation(len(hull.vertices))
    inv = np.empty_like(perm_v)
    inv[perm_v] = np.arange(len(perm_v))
    shuffled = trimesh.Trimesh(hull.vertices[perm_v], inv[hull.faces][rng.permutation(len(hull.faces))], process=False)
    a, b = canonical_mesh(hull.vertices, hull.faces), canonical_mesh(shuffled.vertices, shuffled.faces)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    reports = [fidelity(mesh, [h]) for h in (hull, shuffled, hull)]
    assert reports[0] == reports[1] == reports[2]

"""Fingertip solids: watertight, shared envelope and core, curvature measured back, concave pairs."""

import numpy as np
import pytest

import fingertips as ft
from fingertips.measure import fit_curvature
from fingertips.spec import ContactMapping

PRESETS = ft.PRESET_NAMES


@pytest.fixture(scope="module")
def solids():
    return {n: ft.build(ft.preset(n)) for n in PRESETS}


@pytest.mark.parametrize("name", PRESETS)
def test_every_preset_is_watertight_and_manifold(solids, name):
    for part, mesh in solids[name].meshes().items():
        assert mesh.is_watertight, (name, part)
        assert mesh.is_winding_consistent, (name, part)
        assert mesh.is_volume, (name, part)
        assert mesh.volume > 0
        assert mesh.euler_number == 2, (name, part)  # one closed genus-0 surface, no internal walls
        assert len(mesh.split(only_watertight=False)) == 1, (name, part)


def test_cast_presets_share_envelope(solids):
    boxes = [solids[n].meshes()["outer"].bounds for n in ft.CAST_PRESETS]
    for b in boxes[1:]:
        np.testing.assert_allclose(b, boxes[0], atol=1e-5)  # 0.01 mm
    np.testing.assert_allclose(boxes[0], ft.preset("flat").envelope_bounds(), atol=1e-6)


def test_cast_presets_share_core_and_mount_bytes(solids):
    from fingertips.common import mesh_bytes

    cores = {mesh_bytes(solids[n].meshes()["core"], "stl") for n in ft.CAST_PRESETS}
    assert len(cores) == 1
    holes = {ft.insert_positions(ft.preset(n)).tobytes() for n in ft.CAST_PRESETS}
    assert len(holes) == 1
    # the mount face of every cast tip covers the core's mount face completely
    for n in ft.CAST_PRESETS:
        outer = solids[n].outer
        section = outer.slice(ft.preset(n).mount_z + 1e-6)
        core_section = solids[n].core.slice(ft.preset(n).mount_z + 1e-6)
        assert (core_section - section).area() < 1e-12


@pytest.mark.parametrize("name", ft.CAST_PRESETS + ("stock",))
def test_curvature_measured_back_matches_spec(solids, name):
    spec = ft.preset(name)
    k = fit_curvature(spec, solids[name].meshes()["outer"])
    for want, got in ((spec.kx, k.kx), (spec.ky, k.ky)):
        tol = 0.02 * abs(want) if want else 0.5
        if name == "stock":
            tol = 0.03 * abs(want)  # faceted 12 mm hemisphere
        assert abs(got - want) <= tol, (name, want, got)


@pytest.mark.parametrize("kx,ky", [(-20.0, -10.0), (-30.0, 0.0), (30.0, -15.0), (25.0, 10.0), (40.0, 5.0)])
def test_general_pairs_including_concave_and_saddle(kx, ky):
    spec = ft.custom(kx, ky)
    sol = ft.build(spec)
    outer = sol.meshes()["outer"]
    assert outer.is_watertight and outer.is_volume
    assert sol.min_skin >= spec.skin_min
    k = fit_curvature(spec, outer)
    assert abs(k.kx - kx) <= max(0.02 * abs(kx), 0.5)
    assert abs(k.ky - ky) <= max(0.02 * abs(ky), 0.5)
    # the highest point of the contact surface touches the envelope's palmar face
    assert outer.bounds[1][0] == pytest.approx(spec.palmar_x, abs=1e-9)


def test_concave_surface_is_below_its_rim():
    spec = ft.custom(-20.0, -20.0)
    outer = ft.build(spec).meshes()["outer"]
    c = spec.contact_point()
    d = np.linalg.norm(outer.vertices[:, 1:] - c[1:], axis=1)
    centre = outer.vertices[(d < 0.0011) & (outer.vertices[:, 0] > 0.005)][:, 0].max()
    assert centre < spec.palmar_x - 0.001  # the middle is dished in by more than 1 mm


def test_rolling_axis_mapping_moves_the_curvature():
    spec = ft.custom(25.0, 0.0, mapping=ContactMapping.for_rolling_axis("+y"))
    assert spec.mapping.offaxis_axis == "+z"
    outer = ft.build(spec).meshes()["outer"]
    k = fit_curvature(spec, outer)
    assert k.kx == pytest.approx(25.0, rel=0.02)
    # measured in the default mapping (X_c = +z, along the finger), the same mesh is curved along Y_c instead
    k_default = fit_curvature(ft.custom(0.0, 0.0), outer)
    assert k_default.ky == pytest.approx(25.0, rel=0.02) and abs(k_default.kx) < 0.5
    assert ft.preset("aligned").mapping.rolling_axis == "+z"


def test_masses_follow_densities():
    a = ft.build(ft.preset("aligned")).meshes()
    from fingertips.design import design_record

    rec = design_record(ft.build(ft.preset("aligned")))
    assert rec["masses"]["skin"] == pytest.approx(a["skin"].volume * 1080.0)
    assert rec["masses"]["core"] == pytest.approx(a["core"].volume * 1240.0)
    assert a["skin"].volume + ft.build(ft.preset("aligned")).core.volume() < a["outer"].volume  # holes are not skin


@pytest.mark.parametrize("name", PRESETS)
def test_exported_stl_files_stay_watertight_when_welded(solids, name):
    """A slicer welds the float32 STL vertices; the result must still be a closed manifold."""
    import io

    import trimesh

    from fingertips.common import mesh_bytes

    for part, mesh in solids[name].meshes().items():
        assert mesh.edges_unique_length.min() > 1e-6, (name, part)
        reloaded = trimesh.load(io.BytesIO(mesh_bytes(mesh, "stl")), file_type="stl")
        assert reloaded.is_watertight and reloaded.is_winding_consistent, (name, part)

"""Geometry of the mold sets: every check the generator runs, re-measured independently where possible."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import fingertips as ft
import molds
from fingertips.common import mesh_bytes
from fingertips.solid import to_trimesh
from molds.checks import min_wall_thickness
from molds.parting import undercut_areas
from tests.molds.conftest import DESIGNS

NAMES = list(DESIGNS)


@pytest.mark.parametrize("name", NAMES)
def test_parts_watertight_one_body(mold_sets, name):
    for part_name, part in mold_sets[name].parts.items():
        tm = to_trimesh(part)
        assert tm.is_watertight and tm.is_winding_consistent, part_name
        assert tm.volume > 0, part_name
        assert len(trimesh.graph.connected_components(tm.face_adjacency, nodes=np.arange(len(tm.faces)))) == 1, (
            part_name
        )


@pytest.mark.parametrize("name", NAMES)
def test_min_wall_measured_on_geometry(mold_sets, name):
    ms = mold_sets[name]
    for part_name, rec in ms.checks["parts"].items():
        assert rec["min_wall"] >= ms.params.min_wall, part_name
    # The ray test is live: a stricter limit finds the thin walls (vents next to the funnel, ~1.3 mm).
    t, where = min_wall_thickness(ms.parts["cavity_a"], 0.002)
    assert t < 0.002 and where is not None


def test_min_wall_detects_a_thin_plate():
    from molds.geometry import box

    plate = box([0, 0, 0], [0.02, 0.02, 0.0008])
    t, _ = min_wall_thickness(plate, 0.0012)
    assert abs(t - 0.0008) < 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_parts_do_not_overlap(mold_sets, name):
    parts = list(mold_sets[name].parts.items())
    for i, (a, pa) in enumerate(parts):
        for b, pb in parts[i + 1 :]:
            inter = pa ^ pb
            vol = 0.0 if inter.is_empty() else inter.volume()
            assert vol < 1e-12, f"{a} & {b}: {vol * 1e9:.4f} mm^3"


@pytest.mark.parametrize("name", NAMES)
def test_void_is_the_skin_and_block_is_filled(mold_sets, name):
    ms = mold_sets[name]
    skin = ft.build(ms.spec).skin.volume()
    v = ms.checks["void"]
    assert abs(v["volume"] / skin - 1.0) < 0.005
    assert v["bodies"] == 1
    # base + halves + core + silicone + designed openings = the block
    assert abs(v["block_volume"] - v["parts_volume"] - v["volume"] - v["designed_openings"]) < 1e-12
    assert v["designed_openings"] > 0


@pytest.mark.parametrize("name", NAMES)
def test_demolding_along_pull(mold_sets, name):
    ms = mold_sets[name]
    d = ms.checks["demold"]
    assert d["undercut_free_range"][0] <= d["parting_x"] <= d["undercut_free_range"][1]
    assert undercut_areas(ms.cavity_shape, np.array([ms.parting_x]))[0] < 1e-9
    # a plane near the dorsal face would leave an undercut: the projection test is live
    assert undercut_areas(ms.cavity_shape, np.array([ms.spec.dorsal_x + 0.0005]))[0] > 1e-7
    for half in ("cavity_a", "cavity_b"):
        assert d["max_normal_against_pull"][half] <= 0.0088
    assert d["contact_patch_clearance"] > 0.005  # parting line far off the contact patch
    bb_a, bb_b = ms.parts["cavity_a"].bounding_box(), ms.parts["cavity_b"].bounding_box()
    assert bb_a[0] >= ms.parting_x - 1e-9 and bb_b[3] <= ms.parting_x + ms.params.pin_length + 1e-9


def test_concave_palmar_face_checked_on_cavity_faces(mold_sets):
    """Independent face-normal check of the palmar half of the concave design: the triangles lying on
    the fingertip surface (found by proximity) have no normal component along the pull (+x)."""
    ms = mold_sets["concave"]
    tm = to_trimesh(ms.parts["cavity_a"])
    outer = to_trimesh(ms.cavity_shape)
    centres = tm.triangles_center
    _, dist, _ = trimesh.proximity.closest_point(outer, centres)
    on_surface = (dist < 1e-7) & (tm.area_faces > 1e-13)
    assert on_surface.sum() > 1000
    assert (tm.face_normals[on_surface] @ np.array([1.0, 0, 0])).max() <= 0.0088


@pytest.mark.parametrize("name", NAMES)
def test_no_trapped_air(mold_sets, name):
    air = mold_sets[name].checks["air"]
    assert air["trapped_voxels"] == 0 and air["void_voxels"] > 50000
    kinds = [c.kind for c in mold_sets[name].channels]
    assert kinds.count("sprue") == 1 and kinds.count("vent") >= 2


def test_air_test_is_live_on_a_real_void(mold_sets):
    """Without openings every voxel of the aligned void is trapped; with the sprue alone none is."""
    from molds.air import trapped_air

    ms = mold_sets["aligned"]
    void = ft.build(ms.spec).skin
    assert trapped_air(void, [], 0.001).trapped_voxels > 0
    sprue = [(c.x, c.y, c.radius) for c in ms.channels if c.kind == "sprue"]
    assert trapped_air(void, sprue, 0.001).ok


def test_air_pocket_found_and_vented():
    """An inverted U (two towers joined at the bottom) poured into one tower traps air in the other."""
    from molds.air import trapped_air
    from molds.geometry import box

    u = (
        box([0, 0, 0], [0.03, 0.01, 0.005])
        + box([0, 0, 0], [0.008, 0.01, 0.02])
        + box([0.022, 0, 0], [0.03, 0.01, 0.02])
    )
    res = trapped_air(u, [(0.004, 0.005, 0.001)], 0.0005)
    assert not res.ok and len(res.pockets) == 1
    x, y, z = res.pockets[0]
    assert 0.022 < x < 0.03 and z > 0.019
    assert trapped_air(u, [(0.004, 0.005, 0.001), (x, y, 0.0008)], 0.0005).ok


def test_shared_parts_byte_identical(mold_sets):
    base = {n: mesh_bytes(to_trimesh(ms.parts["base"]), "stl") for n, ms in mold_sets.items()}
    core = {n: mesh_bytes(to_trimesh(ms.parts["core"]), "stl") for n, ms in mold_sets.items()}
    assert len(set(base.values())) == 1 and len(set(core.values())) == 1
    halves = {n: mesh_bytes(to_trimesh(ms.parts["cavity_a"]), "stl") for n, ms in mold_sets.items()}
    assert len(set(halves.values())) == len(halves)  # only the cavity halves change


def test_core_is_located_by_base_pins(mold_sets):
    ms = mold_sets["flat"]
    L = ms.layout
    holes = ft.insert_positions(ms.spec)
    assert np.allclose([p[:2] for p in L.core_pins], holes[:, :2])
    base, core = ms.parts["base"], ms.parts["core"]
    for x, y, z in holes:  # pin material right under the hole centre, inside the core's hole
        probe = molds.geometry.box([x - 1e-4, y - 1e-4, z + 0.001], [x + 1e-4, y + 1e-4, z + 0.0011])
        assert (probe ^ base).volume() > 0.9 * probe.volume()
        assert (probe ^ core).is_empty()
    assert base.bounding_box()[5] == pytest.approx(L.mount_z + L.core_pin_height, abs=1e-7)
    assert L.core_pin_radius == pytest.approx(ms.spec.core.inserts.hole_diameter / 2 - ms.params.clearance)


def test_clearance_is_settable(mold_sets):
    loose = molds.MoldParams(clearance=0.0004)
    ms = molds.make_mold(ft.preset("flat"), loose)
    assert ms.layout.core_pin_radius == pytest.approx(mold_sets["flat"].layout.core_pin_radius - 0.0002)
    # on the geometry: a thin ring between the two pin radii is base material only at the tight fit
    x, y, z = ft.insert_positions(ms.spec)[0]
    r_tight, r_loose = mold_sets["flat"].layout.core_pin_radius, ms.layout.core_pin_radius
    ring = molds.geometry.cyl_z(x, y, z + 0.001, z + 0.002, r_tight - 2e-5) - molds.geometry.cyl_z(
        x, y, z + 0.0009, z + 0.0021, r_loose + 2e-5
    )
    assert (ring ^ mold_sets["flat"].parts["base"]).volume() == pytest.approx(ring.volume(), rel=1e-6)
    assert (ring ^ ms.parts["base"]).is_empty()
    # a looser fit opens more designed gap volume
    assert ms.checks["void"]["designed_openings"] > mold_sets["flat"].checks["void"]["designed_openings"]


def test_shrinkage_scales_the_cavity_not_the_core(mold_sets):
    ms = molds.make_mold(ft.preset("sphere"), molds.MoldParams(shrinkage=0.02))
    sol = ft.build(ms.spec)
    S = 1 / 0.98
    blank = (sol.outer - sol.skin).volume()
    assert ms.checks["void"]["volume"] == pytest.approx(sol.outer.volume() * S**3 - blank, rel=0.005)
    ref = mold_sets["sphere"]
    assert mesh_bytes(to_trimesh(ms.parts["core"]), "stl") == mesh_bytes(to_trimesh(ref.parts["core"]), "stl")
    assert ms.parts["cavity_a"].volume() != ref.parts["cavity_a"].volume()


def test_wall_is_settable(mold_sets):
    ms = molds.make_mold(ft.preset("flat"), molds.MoldParams(wall=0.004))
    ref = mold_sets["flat"]
    bb, bb0 = np.array(ms.parts["cavity_a"].bounding_box()), np.array(ref.parts["cavity_a"].bounding_box())
    assert bb[3] - bb0[3] == pytest.approx(0.001, abs=1e-9)


def test_undemoldable_design_refused():
    from fingertips.spec import CoreSpec, InsertSpec

    small = CoreSpec(
        x_min=-0.0068,
        x_max=-0.002,
        width=0.010,
        length=0.008,
        inserts=InsertSpec(count=2, spacing=0.005, hole_diameter=0.002, hole_depth=0.004),
    )
    spec = ft.custom(40.0, 0.0, name="bullet", tip_fillet=0.0105, edge_fillet=0.0105, core=small)
    with pytest.raises(molds.MoldError, match="cannot be demolded with two halves"):
        molds.build_mold(spec)


def test_bed_too_small_refused(mold_sets):
    with pytest.raises(molds.MoldError, match=r"bed = .* too small for base"):
        molds.run_checks(molds.build_mold(ft.preset("flat"), molds.MoldParams(bed=(0.05, 0.05, 0.05))))


def test_stock_refused():
    with pytest.raises(molds.MoldError, match="stock"):
        molds.build_mold(ft.preset("stock"))


def test_extra_vent_for_a_pocket_is_built_and_checked(mold_sets):
    """make_mold adds a vent at the top of every pocket the pour test finds; the extra-vent path
    builds a real channel from the cavity ceiling up through the block and keeps every check green."""
    ref = mold_sets["sphere"]
    at = (ref.parting_x - 0.0035, 0.0095)
    ms = molds.build_mold(ref.spec, ref.params, extra_vents=(at,))
    assert len(ms.channels) == len(ref.channels) + 1
    vent = ms.channels[-1]
    assert vent.kind == "vent" and (vent.x, vent.y) == at and vent.z_start <= ref.spec.distal_z + 1e-6
    molds.run_checks(ms)
    assert ms.checks["void"]["sprue_and_vents"] > ref.checks["void"]["sprue_and_vents"]
    assert ms.parts["cavity_b"].volume() < ref.parts["cavity_b"].volume()


def test_a_bed_too_small_for_every_design_is_refused_before_any_mold():
    """The base plate and the cavity halves share the layout of the envelope: a bed that cannot hold them is
    refused from the layout alone (no mold made), naming the smallest footprint."""
    from molds.layout import check_bed_floor

    check_bed_floor(ft.custom(0.0, 0.0), molds.params_from_cli(bed_mm="180"))
    for bed in ("30", "300,20,300", "20,300,300"):
        with pytest.raises(molds.MoldError, match="is too small for .* of any design on this envelope"):
            check_bed_floor(ft.custom(0.0, 0.0), molds.params_from_cli(bed_mm=bed))

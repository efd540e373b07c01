"""Files of a mold set, the bill of materials, the CLI and the demo stage."""

from __future__ import annotations

import hashlib
import json
import platform
from importlib import metadata

import pytest

import fingertips as ft
import molds
from fingertips.common import sha256_file
from tests.conftest import run_cli

FILES = {"base.stl", "core.stl", "cavity_a.stl", "cavity_b.stl", "fabrication.md", "mold.json"}


def test_files_and_record(written):
    folder, rec = written["aligned"]
    assert FILES | {"exploded.png", ".tipcast"} == {p.name for p in folder.iterdir()}
    assert (folder / "exploded.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    on_disk = json.loads((folder / "mold.json").read_text())
    for name, sha in on_disk["files"].items():
        assert sha256_file(folder / name) == sha
    assert on_disk["schema"] == "tipcast.mold/1" and on_disk["spec"]["name"] == "aligned"
    assert set(on_disk["volumes"]) == {"base", "core", "cavity_a", "cavity_b"}
    tools = dict(on_disk["tools"])
    assert tools.pop("python") == platform.python_version()
    assert tools == {k: metadata.version(k) for k in ("tipcast", "manifold3d", "trimesh", "numpy")}


def test_stl_in_mm_in_assembly_position(written, mold_sets):
    import trimesh

    folder, _ = written["flat"]
    mesh = trimesh.load(folder / "cavity_a.stl", process=False)
    bb = mold_sets["flat"].parts["cavity_a"].bounding_box()
    assert mesh.bounds[1][0] == pytest.approx(bb[3] * 1e3, abs=1e-3)
    assert mesh.volume == pytest.approx(mold_sets["flat"].parts["cavity_a"].volume() * 1e9, rel=1e-5)  # mm^3


def test_shared_files_byte_identical_across_designs(written):
    for part in ("base.stl", "core.stl"):
        digests = {hashlib.sha256((f / part).read_bytes()).hexdigest() for f, _ in written.values()}
        assert len(digests) == 1, part
    digests = {hashlib.sha256((f / "cavity_b.stl").read_bytes()).hexdigest() for f, _ in written.values()}
    assert len(digests) == len(written)


def test_bill_of_materials(written, mold_sets):
    folder, rec = written["sphere"]
    bom = rec["bill_of_materials"]
    sil = bom["silicone"]
    ms = mold_sets["sphere"]
    expect = (ms.checks["void"]["volume"] + ms.channel_volume) * 1080.0 * 1.10
    assert sil["total_mass"] == pytest.approx(expect)
    assert sil["part_a_mass"] == sil["part_b_mass"] == pytest.approx(expect / 2)
    assert 0.008 < sil["total_mass"] < 0.015  # ~10 g of Dragon Skin for a 27 x 22 x 23 mm tip
    for name, mass in bom["pla"]["mass"].items():
        assert mass == pytest.approx(ms.parts[name].volume() * 1240.0)
    assert bom["inserts"]["count"] == 2 and bom["inserts"]["thread"] == "M2"
    assert bom["bolts"] == {"count": 4, "size": "M3", "length": 0.03, "nuts": 4}
    md = (folder / "fabrication.md").read_text()
    for needle in (
        "Part A",
        "Part B",
        "1:1 by mass",
        "sand",
        "release agent",
        "degas",
        "5 minutes",
        "16 hours",
        "heat-set",
        "M3 x 30 mm",
        f"{sil['part_a_mass'] * 1e3:.1f} g",
    ):
        assert needle in md, needle


def test_waste_margin_settable():
    a = molds.bom.bill_of_materials(molds.make_mold(ft.preset("flat")))
    ms = molds.make_mold(ft.preset("flat"), molds.MoldParams(waste=0.3))
    b = molds.bom.bill_of_materials(ms)
    assert b["silicone"]["total_mass"] == pytest.approx(a["silicone"]["total_mass"] * 1.3 / 1.1)


def test_deterministic_rewrite(tmp_path, mold_sets):
    ms = mold_sets["orth"]
    r1 = molds.write_mold(ms, tmp_path / "a", picture=False)
    r2 = molds.write_mold(molds.make_mold.__wrapped__(ms.spec, ms.params), tmp_path / "b", picture=False)
    assert r1["files"] == r2["files"]
    assert (tmp_path / "a" / "mold.json").read_bytes() == (tmp_path / "b" / "mold.json").read_bytes()


def test_cli_preset_and_errors(tmp_path, capsys):
    code, out, err = run_cli(["mold", "--preset", "aligned", "--out", tmp_path], capsys)
    assert code == 0, err
    assert FILES | {"exploded.png"} <= {p.name for p in (tmp_path / "aligned").iterdir()}
    code, out, err = run_cli(["mold", "--preset", "stock", "--out", tmp_path / "s"], capsys)
    assert code == 2 and err.startswith("tipcast: error:") and "stock" in err and err.count("\n") == 1
    assert not (tmp_path / "s").exists()
    code, out, err = run_cli(["mold", "--preset", "flat", "--out", tmp_path / "b", "--bed-mm", "50,50,50"], capsys)
    assert code == 2 and "too small" in err and err.count("\n") == 1
    assert not (tmp_path / "b").exists()
    code, out, err = run_cli(["mold", "--preset", "flat", "--out", tmp_path / "c", "--min-wall-mm", "0.1"], capsys)
    assert code == 2 and "min_wall = 0.1 mm is out of range" in err
    code, out, err = run_cli(["mold", "--kx", "10", "--ky", "5", "--out", tmp_path / "d", "--bolt", "M7"], capsys)
    assert code == 2 and "bolt = 'M7'" in err and not (tmp_path / "d").exists()


def test_refused_design_writes_nothing(tmp_path):
    """A batch with one undemoldable design writes no folder at all (not even the good design's)."""
    from fingertips.spec import CoreSpec, InsertSpec

    small = CoreSpec(
        x_min=-0.0068,
        x_max=-0.002,
        width=0.010,
        length=0.008,
        inserts=InsertSpec(count=2, spacing=0.005, hole_diameter=0.002, hole_depth=0.004),
    )
    bullet = ft.custom(40.0, 0.0, name="bullet", tip_fillet=0.0105, edge_fillet=0.0105, core=small)
    with pytest.raises(molds.MoldError, match="'bullet' cannot be demolded with two halves"):
        molds.write_molds([ft.preset("flat"), bullet], tmp_path / "out")
    assert not (tmp_path / "out").exists()
    with pytest.raises(molds.MoldError, match="too small"):
        molds.write_molds([ft.preset("flat")], tmp_path / "bed", molds.MoldParams(bed=(0.05, 0.05, 0.05)))
    assert not (tmp_path / "bed").exists()


@pytest.mark.slow
def test_cli_all_presets_skips_stock(tmp_path, capsys, mold_sets):
    code, out, err = run_cli(["mold", "--all-presets", "--out", tmp_path], capsys)
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(ft.CAST_PRESETS)
    assert "stock" in out and "no mold" in out


@pytest.mark.slow
def test_demo_stage(tmp_path, mold_sets):
    from eval.demo import STAGES, _molds

    assert _molds in STAGES
    lines = _molds(tmp_path, True, None)
    assert sorted(p.name for p in (tmp_path / "molds").iterdir()) == sorted([".tipcast", *ft.CAST_PRESETS])
    assert "molds: 4" in lines[0]


def test_params_validation():
    with pytest.raises(molds.MoldError, match=r"clearance = 2 mm is out of range; valid: 0 to 1 mm"):
        molds.MoldParams(clearance=0.002)
    with pytest.raises(molds.MoldError, match="shrinkage"):
        molds.MoldParams(shrinkage=0.2)
    with pytest.raises(molds.MoldError, match="wall = 1 mm"):
        molds.MoldParams(wall=0.001)
    assert molds.params.parse_bed_mm("200,210,180") == (0.2, 0.21, 0.18)
    assert molds.params.parse_bed_mm("180") == (0.18, 0.18, 0.18)
    with pytest.raises(molds.MoldError, match="bed_mm"):
        molds.params.parse_bed_mm("1,2")


def test_byte_identical_across_processes(tmp_path, written):
    """A fresh process writes the same STL, fabrication.md and mold.json bytes."""
    import subprocess
    import sys

    from tests.conftest import REPO

    code = (
        "import fingertips as ft, molds, sys; "
        "molds.write_mold(molds.make_mold(ft.preset('flat')), sys.argv[1], picture=False)"
    )
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "flat")], cwd=REPO, check=True, capture_output=True)
    folder, _ = written["flat"]
    for name in FILES:
        assert (tmp_path / "flat" / name).read_bytes() == (folder / name).read_bytes(), name


def test_written_stls_are_closed_without_zero_area_facets(written):
    """Every part file, as its float32 bytes hold it: closed, and no zero-area facet (cavity_b.stl of every
    preset used to hold two collinear slivers along the parting plane's bottom edge)."""
    from tests.hand_models.test_variants import _closed_and_clean

    for name, (folder, _) in written.items():
        for stl in sorted(folder.glob("*.stl")):
            closed, zero = _closed_and_clean(stl)
            assert closed and zero == 0, (name, stl.name)


def test_close_slivers_keeps_a_closed_mesh_closed():
    """A closed mesh with one collinear sliver: dropping the sliver alone opens a crack; close_slivers splits
    the face across the crack instead, so the mesh stays closed, consistently wound, same volume."""
    import numpy as np
    import trimesh

    from fingertips.common import close_slivers, degenerate_faces

    box = trimesh.creation.box((1.0, 1.0, 1.0))
    faces = box.faces.tolist()
    f1 = faces[0]
    a, b, c = f1
    f2 = next(f for f in faces[1:] if any((f[k], f[(k + 1) % 3]) == (b, a) for k in range(3)))
    m = len(box.vertices)
    v = np.vstack([box.vertices, (box.vertices[a] + box.vertices[b]) / 2])
    faces = [f for f in faces if f is not f1] + [[a, m, c], [m, b, c], [m, a, b]]  # [m, a, b]: the sliver
    assert f2 in faces
    broken = trimesh.Trimesh(v, np.array(faces), process=False)
    assert broken.is_watertight and degenerate_faces(v, faces).sum() == 1
    assert not trimesh.Trimesh(v, np.array(faces[:-1]), process=False).is_watertight
    fixed = trimesh.Trimesh(v, close_slivers(v, faces), process=False)
    assert fixed.is_watertight and fixed.is_winding_consistent and not degenerate_faces(v, fixed.faces).any()
    assert abs(fixed.volume - 1.0) < 1e-12 and len(fixed.faces) == len(faces)

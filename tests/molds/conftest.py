"""Mold sets built once per test session (real manifold3d geometry, default parameters)."""

from __future__ import annotations

import pytest

import fingertips as ft
import molds

#: The four cast presets, a concave design and an asymmetric one (kx != ky, both non-zero).
DESIGNS = {
    **{n: ft.preset(n) for n in ft.CAST_PRESETS},
    "concave": ft.custom(-20.0, -15.0, name="concave"),
    "asym": ft.custom(30.0, -12.0, name="asym"),
}


@pytest.fixture(scope="session")
def mold_sets() -> dict[str, molds.MoldSet]:
    """Checked mold sets of every design in DESIGNS (cached by make_mold too)."""
    return {name: molds.make_mold(spec) for name, spec in DESIGNS.items()}


@pytest.fixture(scope="session")
def written(tmp_path_factory, mold_sets) -> dict:
    """The preset and custom molds written to disk once: {name: (folder, record)}."""
    out = tmp_path_factory.mktemp("molds")
    recs = {name: molds.write_mold(ms, out / name, picture=name == "aligned") for name, ms in mold_sets.items()}
    return {name: (out / name, rec) for name, rec in recs.items()}

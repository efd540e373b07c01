"""Versions from distribution metadata, the declared ranges, and the CLI's check of them (real installs)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from packaging.requirements import Requirement

import fingertips as ft
from fingertips.common.versions import requirements, tool_versions, unsupported, version_of, version_report
from fingertips.design import write_design

REPO = Path(__file__).resolve().parents[2]


def test_versions_come_from_the_distributions():
    assert version_of("numpy") == np.__version__ == metadata.version("numpy")
    assert version_of("manifold3d") == metadata.version("manifold3d")  # the module has no __version__
    assert version_of("no-such-distribution-tipcast") is None
    assert list(tool_versions("mujoco", "numpy")) == ["mujoco", "numpy"]


def test_every_declared_dependency_has_a_lower_and_an_upper_bound():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    lines = list(project["dependencies"])
    for reqs in project["optional-dependencies"].values():
        lines += [r for r in reqs if not r.startswith("tipcast")]
    assert len(lines) > 20
    for line in lines:
        ops = {s.operator for s in Requirement(line).specifier}
        assert ">=" in ops and "<" in ops, line


def test_installed_metadata_matches_pyproject():
    """The installed tipcast declares the ranges of this source tree (a stale install would check old ranges)."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    declared = {Requirement(r).name.lower(): str(Requirement(r).specifier) for r in project["dependencies"]}
    installed = {r.name.lower(): str(r.specifier) for r in requirements()}
    assert installed == declared


def test_unsupported_names_package_version_and_range():
    reqs = [Requirement("manifold3d>=3.1,<5"), Requirement("numpy>=1.24,<3")]
    assert unsupported(reqs, {"manifold3d": "4.0.0", "numpy": "2.4.6"}) is None
    line = unsupported(reqs, {"manifold3d": "5.0.0", "numpy": "2.4.6"})
    assert line.startswith("manifold3d 5.0.0 is installed; tipcast supports manifold3d")
    assert "<5" in line and ">=3.1" in line and "\n" not in line
    assert "3.0.2" in unsupported(reqs, {"manifold3d": "3.0.2", "numpy": "2.4.6"})
    assert unsupported(reqs, {"manifold3d": "4.0.0", "numpy": "3.0.0"}).startswith("numpy 3.0.0 is installed")
    assert "not installed" in unsupported(reqs, {"numpy": "2.4.6"})
    assert unsupported() is None  # this environment is a supported one


def test_version_report_lists_the_scientific_dependencies():
    lines = version_report()
    assert lines[0] == f"tipcast {metadata.version('tipcast')}"
    assert f"  mujoco {metadata.version('mujoco')}" in lines
    assert f"  manifold3d {metadata.version('manifold3d')}" in lines


def _cli(args, env=None, cwd=None):
    return subprocess.run(
        [sys.executable, "-c", "import cli; cli.main()", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd or REPO,
        timeout=300,
    )


def test_cli_version():
    r = _cli(["--version"])
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == f"tipcast {metadata.version('tipcast')}"
    assert f"manifold3d {metadata.version('manifold3d')}" in r.stdout


def test_cli_refuses_an_unsupported_release(tmp_path):
    """A manifold3d 5 distribution first on the path (the real module still imports): one line, exit 2, nothing
    written."""
    fake = tmp_path / "site" / "manifold3d-5.0.0.dist-info"
    fake.mkdir(parents=True)
    (fake / "METADATA").write_text("Metadata-Version: 2.1\nName: manifold3d\nVersion: 5.0.0\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path / "site"), str(REPO)])}
    out = tmp_path / "tips"
    r = _cli(["fingertip", "--preset", "flat", "--out", str(out)], env=env)
    assert r.returncode == 2
    assert r.stderr.startswith("tipcast: error: manifold3d 5.0.0 is installed; tipcast supports manifold3d")
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()


def test_design_json_tools_are_real_versions(tmp_path):
    write_design(ft.build(ft.preset("flat")), tmp_path / "flat")
    tools = json.loads((tmp_path / "flat" / "design.json").read_text())["tools"]
    assert tools == {
        "tipcast": metadata.version("tipcast"),
        "manifold3d": metadata.version("manifold3d"),
        "trimesh": metadata.version("trimesh"),
        "numpy": metadata.version("numpy"),
    }


@pytest.mark.parametrize("name", ["manifold3d", "mujoco", "coacd", "trimesh", "numpy", "xacro"])
def test_no_provenance_says_unknown(name):
    assert version_of(name) not in (None, "unknown")

"""fingertips.common is the ground floor: it imports no pipeline module, and no stage imports a later one."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STAGES = ["fingertips", "molds", "hand_models", "eval"]  # pipeline order
LATER = {
    "fingertips": {"molds", "hand_models", "eval"},
    "molds": {"hand_models", "eval"},
    "hand_models": {"eval"},
    "eval": set(),
}


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield 0, a.name
        elif isinstance(node, ast.ImportFrom):
            yield node.level, node.module or ""


def test_common_imports_no_pipeline_module():
    for path in sorted((ROOT / "fingertips" / "common").glob("*.py")):
        for level, name in _imports(path):
            assert level <= 1, (path.name, level, name)  # only siblings inside common/
            assert name.split(".")[0] not in STAGES, (path.name, name)


def test_no_stage_imports_a_later_one():
    bad = []
    for stage in STAGES:
        for path in sorted((ROOT / stage).rglob("*.py")):
            for level, name in _imports(path):
                if level == 0 and name.split(".")[0] in LATER[stage]:
                    bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, bad


def test_common_helpers_round_trip(tmp_path):
    from fingertips.common import atomic_write_bytes, json_bytes, sha256_file, sha256_json

    data = json_bytes({"b": 1.0 / 3.0, "a": [1, 2]})
    assert data == b'{\n  "a": [\n    1,\n    2\n  ],\n  "b": 0.333333333333\n}\n'
    atomic_write_bytes(tmp_path / "x" / "f.json", data)
    assert sha256_file(tmp_path / "x" / "f.json") == sha256_json({"a": [1, 2], "b": 1.0 / 3.0})
    assert [p.name for p in (tmp_path / "x").iterdir()] == ["f.json"]  # no temporary left behind

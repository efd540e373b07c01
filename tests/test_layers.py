"""The import rule (tests/layers.py): every import of every module of the packages and the CLI, module-level and
function-level alike, goes to its own room or a lower layer, never to a sibling; no module imports a private
name or module of another room; the module import graph has no cycle."""

from __future__ import annotations

import pytest

from tests.layers import LAYERS, ROOMS, Edge, all_edges, allowed, edges_of, module_files, room_of


def violations(edges: list[Edge]) -> list[str]:
    """What breaks the rule among ``edges``: one line each, naming the file, line and import."""
    out = []
    for e in edges:
        mine, theirs = room_of(e.importer), room_of(e.target)
        if mine is None or theirs is None:
            out.append(
                f"{e.where}: {e.text}  ({e.importer if mine is None else e.target} is in no room of tests/layers.py)"
            )
            continue
        if not allowed(mine, theirs):
            how = "a sibling on its layer" if _layer(mine) == _layer(theirs) else "a higher layer"
            out.append(f"{e.where}: {e.text}  ({mine} imports {theirs}: {how})")
        if mine != theirs:
            private = [n for n in e.names if n.startswith("_") and not n.startswith("__")]
            private += [p for p in e.target.split(".") if p.startswith("_") and not p.startswith("__")]
            if private:
                out.append(f"{e.where}: {e.text}  (private {', '.join(private)} of {theirs} imported by {mine})")
    return out


def _layer(room: str) -> int:
    return next(k for k, layer in enumerate(LAYERS) if room in layer)


def cycles(edges: list[Edge]) -> list[list[str]]:
    """The import cycles among modules (strongly connected components of more than one module)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        if e.target != e.importer:
            graph.setdefault(e.importer, set()).add(e.target)
            graph.setdefault(e.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found = []

    def visit(v: str) -> None:  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_every_import_follows_the_layers():
    bad = violations(all_edges())
    assert not bad, "imports against the layers of tests/layers.py:\n" + "\n".join(bad)


def test_the_import_graph_has_no_cycle():
    found = cycles(all_edges())
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_every_module_is_in_a_room_and_every_room_exists():
    files = module_files()
    assert not [m for m in files if room_of(m) is None]
    assert not [r for r in ROOMS if not any(m == r or m.startswith(r + ".") for m in files)]


@pytest.mark.parametrize(
    "module,source,words",
    [
        ("eval.sim.scene", "from eval.report import tables", "eval.sim imports eval.report: a higher layer"),
        ("eval.sim.scene", "def f():\n    from ..experiment import journal", "eval.sim imports eval.experiment"),
        ("eval.sweep.run", "from ..rl.env import RotationEnv", "eval.sweep imports eval.rl: a sibling"),
        ("eval.render.video", "from ..experiment.worker import _build_state", "private _build_state"),
        ("fingertips.common.paths", "import fingertips.spec", "fingertips.common imports fingertips"),
        ("eval.sim.scene", "import newpackage_x", None),  # not tipcast's: not checked
    ],
)
def test_the_checker_names_a_bad_import(module, source, words):
    known = set(module_files())
    bad = violations(edges_of(module, source, known))
    if words is None:
        assert bad == []
    else:
        assert len(bad) == 1 and words in bad[0] and module in bad[0], bad


def test_the_checker_finds_a_cycle():
    known = {"eval.experiment.a", "eval.experiment.b"}
    edges = edges_of("eval.experiment.a", "from .b import x", known) + edges_of(
        "eval.experiment.b", "def f():\n    from .a import y", known
    )
    assert cycles(edges) == [["eval.experiment.a", "eval.experiment.b"]]

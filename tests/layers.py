"""tipcast's import rule, as data, and the parser that lists every import (read by tests/test_layers.py, which
checks the rule, and by docs/layers.py, which draws it).

``LAYERS`` lists the rooms from the bottom up; a room is a package or a module, named by its dotted path, and
holds every module under it that no more specific room claims (``fingertips`` holds ``fingertips.spec`` but
not ``fingertips.common.*``). The rule: a module may import its own room and the rooms of lower layers; the
rooms of one layer (siblings) may not import each other; no module imports a ``_private`` name or module of
another room; and the modules' import graph (module-level and function-level imports alike) has no cycle.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: The rooms, layer by layer from the bottom up (a layer of several rooms: siblings).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("fingertips.common",),
    ("fingertips",),
    ("molds",),
    ("hand_models",),
    ("eval.errors",),
    ("eval.exec",),
    ("eval.sim",),
    ("eval.policies",),
    ("eval.experiment",),
    ("eval.render",),
    ("eval.report",),
    ("eval.api",),
    ("eval.perturb",),
    ("eval.sweep", "eval.rl"),
    ("eval.demo", "eval.commands"),
    ("cli",),
)

#: Modules that belong to a room they are not under: the ``eval`` package itself only re-exports EvalError.
MEMBERS = {"eval": "eval.errors"}

#: The top-level packages and modules the rule covers (everything else is the standard library or a dependency).
TOPS = ("fingertips", "molds", "hand_models", "eval", "cli")

ROOMS = tuple(room for layer in LAYERS for room in layer)
LEVEL = {room: k for k, layer in enumerate(LAYERS) for room in layer}


def room_of(module: str) -> str | None:
    """The room of a dotted module name (None: not one of tipcast's)."""
    if module in MEMBERS:
        return MEMBERS[module]
    best = None
    for room in ROOMS:
        if (module == room or module.startswith(room + ".")) and (best is None or len(room) > len(best)):
            best = room
    return best


def allowed(importer: str, imported: str) -> bool:
    """Whether room ``importer`` may import room ``imported``."""
    return importer == imported or LEVEL[imported] < LEVEL[importer]


@dataclass(frozen=True)
class Edge:
    """One import: ``importer`` (module) imports ``target`` (module), naming ``names`` of it, at ``where``."""

    importer: str
    target: str
    names: tuple[str, ...]
    where: str
    text: str


def module_files(root: Path = REPO) -> dict[str, Path]:
    """Every module the rule covers: dotted name -> file."""
    out = {}
    for top in TOPS:
        if (root / f"{top}.py").is_file():
            out[top] = root / f"{top}.py"
        for p in sorted((root / top).rglob("*.py")) if (root / top).is_dir() else ():
            parts = list(p.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


def edges_of(module: str, source: str, known, is_package: bool = False, where: str = "") -> list[Edge]:
    """The imports of one module's source (relative imports resolved), restricted to tipcast's modules.
    ``known``: the dotted names of tipcast's modules (``from pkg import mod`` imports module ``pkg.mod``)."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    lines = source.splitlines()
    out = []
    for node in ast.walk(ast.parse(source)):
        text = lines[node.lineno - 1].strip() if hasattr(node, "lineno") else ""
        at = f"{where or module}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in TOPS:
                    out.append(Edge(module, alias.name, (), at, text))
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            if target.split(".")[0] not in TOPS:
                continue
            plain = []
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in known:  # from pkg import module
                    out.append(Edge(module, sub, (), at, text))
                else:
                    plain.append(alias.name)
            if plain or not node.names:
                out.append(Edge(module, target, tuple(plain), at, text))
    return out


def all_edges() -> list[Edge]:
    """Every import of every module the rule covers."""
    files = module_files()
    out = []
    for name, path in files.items():
        out += edges_of(
            name, path.read_text(encoding="utf-8"), files, path.name == "__init__.py", str(path.relative_to(REPO))
        )
    return out

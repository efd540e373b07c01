"""Installed versions of tipcast and its dependencies, read from the distributions' metadata.

One source of truth: the ranges are tipcast's own ``Requires-Dist`` (``pyproject.toml``), the versions
come from :mod:`importlib.metadata` (some modules, manifold3d among them, have no ``__version__``).
Provenance records (``design.json``, ``mold.json``, ``manifest.json``, journal configurations) call
:func:`tool_versions`; the CLI calls :func:`unsupported` before any command runs.
"""

from __future__ import annotations

from importlib import metadata

from packaging.requirements import InvalidRequirement, Requirement

DIST = "tipcast"

#: The scientific dependencies ``tipcast --version`` lists, in pipeline order.
SCIENTIFIC = (
    "numpy",
    "manifold3d",
    "trimesh",
    "coacd",
    "mujoco",
    "yourdfpy",
    "xacro",
    "matplotlib",
    "onnxruntime",
    "optuna",
    "scipy",
    "ray",
    "gymnasium",
    "skrl",
    "jax",
)


def version_of(name: str) -> str | None:
    """The installed version of distribution ``name`` (None when it is not installed)."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def tool_versions(*names: str) -> dict[str, str | None]:
    """``{name: installed version or None}`` for each distribution name, in the given order."""
    return {name: version_of(name) for name in names}


def requirements(extras: tuple[str, ...] = ()) -> list[Requirement]:
    """tipcast's declared requirements: the core ones plus those of ``extras`` (empty when tipcast is not
    installed, e.g. when run from a bare source tree)."""
    try:
        lines = metadata.requires(DIST) or []
    except metadata.PackageNotFoundError:
        return []
    out = []
    for line in lines:
        try:
            req = Requirement(line)
        except InvalidRequirement:  # pragma: no cover - pip wrote it, so it parses
            continue
        if req.marker is None or any(req.marker.evaluate({"extra": e}) for e in ("", *extras)):
            out.append(req)
    return out


def unsupported(reqs: list[Requirement] | None = None, installed: dict[str, str | None] | None = None) -> str | None:
    """The first declared core dependency whose installed version lies outside its range, as one line naming
    the package, the installed version and the supported range; None when every one fits.

    ``reqs`` defaults to tipcast's core requirements, ``installed`` to the installed versions (both are
    parameters so that the rule can be checked on any case). A missing optional dependency is not checked
    here: the command that needs it says so."""
    reqs = requirements() if reqs is None else reqs
    for req in reqs:
        have = installed.get(req.name) if installed is not None else version_of(req.name)
        if have is None:
            return (
                f"{req.name} is not installed; tipcast needs {req.name}{req.specifier} "
                f"(install tipcast with pip, see the README)"
            )
        if not req.specifier.contains(have, prereleases=True):
            return (
                f"{req.name} {have} is installed; tipcast supports {req.name}{req.specifier} "
                f"(reinstall with: python3 -m pip install -c requirements.lock .)"
            )
    return None


def version_report() -> list[str]:
    """Lines for ``tipcast --version``: tipcast's version, then each scientific dependency's."""
    lines = [f"tipcast {version_of(DIST) or 'not installed (source tree)'}"]
    for name, v in tool_versions(*SCIENTIFIC).items():
        lines.append(f"  {name} {v or '-'}")
    return lines

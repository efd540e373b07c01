"""Policy loaders and registry: ``load_policy("builtin" | "hold" | "zero" | path.onnx | path.npz)``.

- ``builtin``: the built-in gait policy, entry point ``eval.policies.builtin:load()``; when that module is not
  present the registry returns the clearly labelled ``hold (builtin missing)`` fallback.
- ``builtin-hold``: the built-in gait's hold mode (its static squeeze of the pads, zero sweep amplitude): the
  default hold of ``tipcast perturb``.
- ``hold``: holds the initial grasp (no rotation; a baseline). ``zero``: zero actions around the grasp.
- ``*.npz``: a plain numpy MLP (:mod:`eval.policies.mlp`), or a learned residual on a base gait when the file
  holds ``residual_base`` (:mod:`eval.policies.residual`, written by ``tipcast policy train --residual``).
- ``*.onnx``: an ONNX network (:mod:`eval.policies.onnx_policy`).

Every loaded policy is shape-checked (:func:`eval.sim.interface.check_policy`) before it is returned.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from pathlib import Path

from ..errors import EvalError, opt
from ..sim.interface import HoldPolicy, ZeroPolicy, check_policy

REGISTRY: dict[str, Callable[[], object]] = {
    "hold": HoldPolicy,
    "zero": ZeroPolicy,
}


def _builtin(direction: int = 1):
    try:
        mod = importlib.import_module("eval.policies.builtin")
    except ModuleNotFoundError as exc:
        if exc.name != "eval.policies.builtin":
            raise
        return HoldPolicy(name="hold (builtin missing)")
    return mod.load(direction=direction)


def _builtin_hold(direction: int = 1):
    """The built-in gait's hold mode: its static squeeze, no sweep (:meth:`PadGaitPolicy.hold_mode`)."""
    policy = _builtin(direction)
    return policy.hold_mode() if hasattr(policy, "hold_mode") else policy


REGISTRY["builtin"] = _builtin
REGISTRY["builtin-hold"] = _builtin_hold


def _shown(ref: str) -> str:
    from fingertips.common import shown

    return shown(ref)


def register(name: str, factory: Callable[[], object]) -> None:
    """Register a named policy factory (no arguments) for :func:`load_policy`."""
    REGISTRY[name] = factory


def load_policy(ref: str, direction: int = 1, what: str = "policy"):
    """A shape-checked policy from a registry name or a ``.onnx`` / ``.npz`` file path (raises EvalError naming
    option ``what``, :func:`eval.errors.opt`).

    ``direction`` (+1 / -1) is passed to registry factories that take it (the built-in gait has one gait per
    direction); file policies rotate the way they were trained and the sign only changes what is measured."""
    ref = str(ref)
    if ref in REGISTRY:
        factory = REGISTRY[ref]
        try:
            import inspect

            takes = "direction" in inspect.signature(factory).parameters
        except (TypeError, ValueError):
            takes = False
        policy = factory(direction=direction) if takes else factory()
    else:
        path = Path(ref)
        suffix = path.suffix.lower()
        if suffix not in (".onnx", ".npz"):
            raise EvalError(
                f"{opt(what)} = {_shown(ref)} is neither a registered name ({', '.join(sorted(REGISTRY))}) "
                f"nor a .onnx / .npz file"
            )
        if not os.path.lexists(path):
            raise EvalError(f"{opt(what)}: policy file {_shown(ref)} does not exist")
        if not os.path.isfile(path):
            raise EvalError(
                f"{opt(what)}: policy file {_shown(ref)} is not a regular file; valid: a .onnx or .npz file"
            )
        if suffix == ".npz":
            from .mlp import mlp_from_arrays, read_npz

            arrays, where = read_npz(path)
            if "residual_base" in arrays:  # a learned residual on a base gait (eval.policies.residual)
                from .residual import residual_from_arrays

                policy = residual_from_arrays(arrays, where)
            else:
                policy = mlp_from_arrays(arrays, where)
        else:
            from .onnx_policy import load_onnx

            policy = load_onnx(path)
    check_policy(policy)
    return policy


def policy_digest(ref: str) -> str | None:
    """sha256 of the file behind a policy reference (``builtin``: its shipped JSON; a .onnx / .npz path: that
    file), so a journal made with another policy file is not resumed; None for code-only policies."""
    import hashlib

    ref = str(ref)
    if ref in ("builtin", "builtin-hold"):
        try:
            from .builtin import DEFAULT_PATH
        except ModuleNotFoundError:
            return None
        path = DEFAULT_PATH
    elif ref in REGISTRY:
        return None
    else:
        path = Path(ref)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


__all__ = ["REGISTRY", "load_policy", "policy_digest", "register"]

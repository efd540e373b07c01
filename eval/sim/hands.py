"""Fingertips and hand models for evaluation, from stages 1 and 3.

**The fingertip grammar**, the one every command reads (``--fingertips`` items, ``--hand``, ``--fingertip``), parsed
here only (:func:`parse_fingertip`): a preset name (``stock``, ``aligned``, ...), a curvature pair ``KX:KY`` in 1/m
(``30:5``, ``-10:25``; negative = concave), named ``kx30_ky5`` / ``kx-10_ky25`` (:func:`pair_name`), the path of a
``tipcast fingertip`` design folder or its ``design.json``, or a ``tipcast hand`` variant folder (evaluated as
written, :mod:`eval.sim.variants`).

The evaluation hand of a fingertip spec is the embedded (builtin) Allegro model with the tip spliced in
(``hand_models.variant_spec(tip, base="builtin")``). It is built from the spec's **geometry only**: the spec's
``name`` is replaced by :data:`CANONICAL_NAME` (:func:`geometry_spec`) so a preset and the same curvature pair
given as numbers (``aligned`` and ``25:0``) compile to the same model and share the CoACD and grasp caches.
One base MjSpec per geometry is kept per process and every caller gets a copy (scenes add an object to it).
Hand variant folders written by ``tipcast hand`` (any base) are evaluated as written: :mod:`eval.sim.variants`.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
from pathlib import Path

import mujoco

import fingertips as ft

from ..errors import EvalError, opt

#: Name every fingertip spec gets inside an evaluation hand model (see :func:`geometry_spec`).
CANONICAL_NAME = "tip"
_NUM = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?|[+-]?nan|[+-]?inf(?:inity)?"
_PAIR = re.compile(rf"\s*({_NUM})\s*:\s*({_NUM})\s*", re.IGNORECASE)
#: What a fingertip item may be (for error messages).
VALID_ITEMS = (
    f"a preset ({', '.join(ft.PRESET_NAMES)}), a curvature pair KX:KY in 1/m (e.g. 30:5, -10:25), a "
    "tipcast fingertip design folder / design.json, or a tipcast hand variant folder"
)


pair_name = ft.pair_name  # the one name of a curvature pair (fingertips.presets.pair_name)


def pair_spec(kx: float, ky: float, what: str = "fingertips") -> ft.FingertipSpec:
    """The cast fingertip of curvatures ``kx``, ``ky`` (1/m) on the preset envelope, named :func:`pair_name`.
    Raises EvalError naming option ``what`` when a value is not finite or outside the envelope's valid range."""
    what = opt(what)
    for axis, v in (("kx", kx), ("ky", ky)):
        if not math.isfinite(v):
            raise EvalError(
                f"{what}: {axis} = {v} is not a finite number; valid: a curvature in 1/m (e.g. 25 = R 40 mm)"
            )
    try:
        return ft.custom(float(kx), float(ky), name=pair_name(kx, ky))
    except ft.FingertipError as exc:
        raise EvalError(f"{what}: {exc}") from None


def design_spec(path, what: str = "fingertips") -> ft.FingertipSpec:
    """The spec of a ``tipcast fingertip`` design (its folder or its ``design.json``); EvalError otherwise."""
    from fingertips.common import shown
    from fingertips.design import SCHEMA

    what = opt(what)
    p = Path(path)
    if os.path.isdir(p):
        p = p / "design.json"
    if not os.path.isfile(p):
        raise EvalError(
            f"{what}: {shown(str(path))} is not a fingertip design (no design.json there); valid: {VALID_ITEMS}"
        )
    try:
        doc = json.loads(p.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise EvalError(
            f"{what}: {shown(str(p))} cannot be read as JSON ({type(exc).__name__}); valid: the "
            "design.json tipcast fingertip writes"
        ) from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA or not isinstance(doc.get("spec"), dict):
        raise EvalError(
            f"{what}: {shown(str(p))} is not a tipcast fingertip design (schema {SCHEMA} with a spec); "
            "valid: the design.json tipcast fingertip writes"
        )
    try:
        return ft.FingertipSpec.from_dict(doc["spec"])
    except (ft.FingertipError, TypeError, ValueError) as exc:
        raise EvalError(
            f"{what}: {shown(str(p))} holds an invalid fingertip spec: {' '.join(str(exc).split())}"
        ) from None


def parse_fingertip(item: str, what: str = "fingertips"):
    """One fingertip item of the grammar (module docstring) -> (FingertipSpec, HandRef or None): the HandRef of a
    ``tipcast hand`` variant folder (:func:`eval.sim.variants.hand_ref`; its spec is named ``<variant>-<base>``),
    None for the rest (:func:`fingertip_spec`). Raises EvalError naming option ``what`` (:func:`eval.errors.opt`)
    and the valid forms."""
    from .variants import is_variant_folder

    if is_variant_folder(item):
        from .variants import hand_ref

        return tuple(reversed(hand_ref(item, opt(what))))
    return fingertip_spec(item, what), None


def fingertip_spec(tip: str | ft.FingertipSpec, what: str = "fingertips") -> ft.FingertipSpec:
    """A FingertipSpec from a spec or a fingertip item that is simulated on the embedded hand (preset name,
    ``KX:KY`` pair or design path, see the module docstring; a hand variant folder is refused: it is evaluated as
    written, :func:`parse_fingertip`). Raises EvalError naming option ``what`` and the valid forms otherwise."""
    if isinstance(tip, ft.FingertipSpec):
        return tip
    what = opt(what)
    text = str(tip)
    if text in ft.PRESET_NAMES:
        return ft.preset(text)
    m = _PAIR.fullmatch(text)
    if m:
        return pair_spec(float(m.group(1)), float(m.group(2)), what)
    if ":" in text and "/" not in text and not os.path.exists(text):
        raise EvalError(
            f"{what}: fingertip = {text!r} is not a curvature pair; valid: KX:KY as two numbers in 1/m "
            "(e.g. 30:5, -10:25)"
        )
    if "/" in text or text.endswith(".json") or os.path.exists(text):
        from .variants import is_variant_folder

        if is_variant_folder(text):
            raise EvalError(
                f"{what}: {text!r} is a tipcast hand variant folder, evaluated as written only by tipcast eval / "
                "perturb / policy study; valid here: a preset, a curvature pair KX:KY or a design folder"
            )
        return design_spec(text, what)
    raise EvalError(f"{what}: fingertip = {text!r} is not known; valid: {VALID_ITEMS}")


def geometry_spec(spec: ft.FingertipSpec) -> ft.FingertipSpec:
    """``spec`` renamed :data:`CANONICAL_NAME`: everything that shapes the model, nothing that only names it."""
    return spec if spec.name == CANONICAL_NAME else spec.with_(name=CANONICAL_NAME)


def hand_spec(tip: str | ft.FingertipSpec) -> mujoco.MjSpec:
    """A fresh MjSpec (a copy; safe to modify) of the embedded Allegro hand with fingertip ``tip`` (names as in
    docs/names.md; the tip meshes are named after :data:`CANONICAL_NAME`, see :func:`geometry_spec`)."""
    return _base_spec(geometry_spec(fingertip_spec(tip))).copy()


@functools.lru_cache(maxsize=32)
def _base_spec(spec: ft.FingertipSpec) -> mujoco.MjSpec:
    from hand_models import variant_spec

    return variant_spec(spec, base="builtin")

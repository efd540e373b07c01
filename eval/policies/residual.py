"""A learned residual on top of a base policy: targets = base targets + scale * clip(residual(obs_r), -1, 1).

The base is a pad-gait policy (:mod:`eval.policies.pad_gait`, e.g. the built-in one) that outputs absolute joint
targets (rad) from its own observation; the residual is a numpy MLP (:mod:`eval.policies.mlp`) that sees
proprioception only (:data:`RESIDUAL_OBS`: normalised joint positions and the previous targets, which are the
composed targets). The composite declares one :class:`eval.sim.interface.PolicySpec` whose observation is the
residual's fields followed by the base's, so the evaluation runner feeds both from one observation.

File (.npz, the MLP layout of :mod:`eval.policies.mlp`) plus ``residual_base`` (its name, e.g. "builtin"),
``residual_base_json`` (the base policy file's full text, so the residual keeps working after the built-in gait
is re-tuned), ``residual_scale`` (rad) and ``residual_direction`` (+1 / -1, the gait the residual was trained
on). ``tipcast policy train --residual builtin`` writes such files.
"""

from __future__ import annotations

import json

import numpy as np

from ..errors import EvalError
from ..sim.interface import JOINT_NAMES, PolicySpec

#: Observation fields of the residual network (a single frame, THE joint order).
RESIDUAL_OBS = ("joint_pos_normalised", "prev_targets_normalised")
N_RESIDUAL_OBS = 32


def composite_spec(base_spec: PolicySpec, name: str = "residual") -> PolicySpec:
    """The composite's spec: absolute targets at the base's rate, observation = RESIDUAL_OBS + base fields.
    Refuses a base that is not absolute-mode, stacks history or uses another joint order (EvalError)."""
    if base_spec.action_mode != "absolute" or base_spec.history != 1 or tuple(base_spec.joint_order) != JOINT_NAMES:
        raise EvalError(
            f"residual base {base_spec.name!r}: needs absolute targets, history 1 and the standard joint "
            f"order (has {base_spec.action_mode}, history {base_spec.history})"
        )
    return PolicySpec(
        name=name,
        control_hz=base_spec.control_hz,
        obs_fields=RESIDUAL_OBS + tuple(base_spec.obs_fields),
        history=1,
        action_mode="absolute",
        joint_order=JOINT_NAMES,
    )


def compose(base_targets, action, scale: float) -> np.ndarray:
    """Joint targets (rad, before the runner's clip to the joint ranges): base + scale * clip(action, -1, 1)."""
    return np.asarray(base_targets, float).reshape(16) + scale * np.clip(np.asarray(action, float).reshape(16), -1, 1)


def load_base(ref: str, direction: int = 1) -> tuple:
    """(base policy, its file text) for ``ref`` = "builtin" or a pad-gait policy JSON file (EvalError naming
    ``--residual`` otherwise)."""
    from pathlib import Path

    from .builtin import DEFAULT_PATH
    from .pad_gait import policy_from_dict

    valid = "builtin or a pad-gait policy JSON file (as tipcast policy tune --out writes)"
    path = DEFAULT_PATH if ref == "builtin" else Path(ref)
    if ref != "builtin" and (path.suffix.lower() != ".json" or not path.is_file()):
        raise EvalError(f"⟦residual⟧ = {ref!r} does not exist or is not a .json file; valid: {valid}")
    try:
        text = path.read_text(encoding="utf-8")
        d = json.loads(text)
    except (OSError, ValueError) as exc:
        raise EvalError(f"⟦residual⟧ = {ref!r} cannot be read ({type(exc).__name__}); valid: {valid}") from None
    return policy_from_dict(d, str(path), direction), text


class ResidualPolicy:
    """Base policy + scaled residual MLP (the eval Policy interface; see the module doc)."""

    def __init__(
        self,
        base,
        residual,
        scale: float,
        base_name: str = "builtin",
        base_text: str = "",
        direction: int = 1,
        name: str = "residual",
    ):
        self.base, self.residual, self.scale = base, residual, float(scale)
        self.base_name, self.base_text, self.direction = base_name, base_text, int(direction)
        self.spec = composite_spec(base.spec, name)
        rin = getattr(residual, "input_dim", N_RESIDUAL_OBS)
        if int(rin) != N_RESIDUAL_OBS or getattr(residual, "output_dim", 16) != 16:
            raise EvalError(
                f"residual network takes {rin} inputs; valid: {N_RESIDUAL_OBS} (normalised joints and "
                "previous targets) and 16 outputs"
            )

    def reset(self, seed: int, q_grasp: np.ndarray) -> None:
        self.base.reset(seed, q_grasp)
        self.residual.reset(seed, q_grasp)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, float)
        return compose(self.base.act(obs[N_RESIDUAL_OBS:]), self.residual.act(obs[:N_RESIDUAL_OBS]), self.scale)


def residual_from_arrays(arrays: dict, where: str) -> ResidualPolicy:
    """The residual policy held by an .npz's members (see the module doc); EvalError naming the file."""
    from .mlp import mlp_from_arrays
    from .pad_gait import policy_from_dict

    mlp = mlp_from_arrays(arrays, where)
    try:
        base_name = str(arrays["residual_base"])
        text = str(arrays["residual_base_json"])
        scale = float(arrays["residual_scale"])
        direction = int(arrays.get("residual_direction", np.array(1)))
    except (KeyError, TypeError, ValueError) as exc:
        raise EvalError(
            f"{where}: residual policy lacks or has a malformed {exc} (residual_base, "
            "residual_base_json, residual_scale)"
        ) from None
    if not (np.isfinite(scale) and 0.0 < scale <= 3.0) or direction not in (1, -1):
        raise EvalError(f"{where}: residual_scale = {scale} / residual_direction = {direction}; valid: (0, 3] rad, +-1")
    try:
        base = policy_from_dict(json.loads(text), f"{where} (residual base {base_name!r})", direction)
    except ValueError:
        raise EvalError(f"{where}: residual_base_json is not JSON") from None
    return ResidualPolicy(base, mlp, scale, base_name, text, direction, name=f"{mlp.spec.name}")


__all__ = [
    "N_RESIDUAL_OBS",
    "RESIDUAL_OBS",
    "ResidualPolicy",
    "composite_spec",
    "compose",
    "load_base",
    "residual_from_arrays",
]

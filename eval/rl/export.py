"""Export a trained actor to a policy file ``tipcast eval --policy`` loads, with its provenance.

- Plain policy: the numpy MLP format of :mod:`eval.policies.mlp` (ELU hidden layers, tanh output), declaring
  the training observation (normalised joints + previous targets) and action mapping (``default_plus_scaled``:
  targets = grasp targets + action_scale * a). The evaluation runs the deterministic mean action.
- Residual policy (``--residual``): the same MLP plus the base gait's file text and the residual scale
  (:mod:`eval.policies.residual`).

Both carry ``provenance`` (JSON text: settings, seed, steps, reward weights, library versions) inside the file.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from fingertips.common import atomic_write_bytes, json_bytes

from ..policies.mlp import MlpPolicy
from ..policies.residual import RESIDUAL_OBS
from ..sim.interface import PolicySpec


def policy_arrays(weights, biases, name: str, action_scale: float, residual: dict | None, provenance: dict) -> dict:
    """The .npz members of an exported policy (see the module doc). ``residual``: None, or {"base": name,
    "base_json": text, "scale": rad, "direction": +-1}."""
    if residual is None:
        spec = PolicySpec(
            name=name, obs_fields=RESIDUAL_OBS, action_mode="default_plus_scaled", action_scale=float(action_scale)
        )
    else:  # the residual network's own view: its observation block; the composite adds the base's fields
        spec = PolicySpec(name=name, obs_fields=RESIDUAL_OBS, action_mode="absolute")
    mlp = MlpPolicy(spec, weights, biases, activation="elu", output_activation="tanh")
    arrays = {
        "spec": np.array(json.dumps(spec.to_dict(), sort_keys=True)),
        "activation": np.array("elu"),
        "output_activation": np.array("tanh"),
        "provenance": np.array(json_bytes(provenance).decode()),
    }
    for i, (w, b) in enumerate(zip(mlp.weights, mlp.biases)):
        arrays[f"W{i}"], arrays[f"b{i}"] = w, b
    if residual is not None:
        arrays["residual_base"] = np.array(str(residual["base"]))
        arrays["residual_base_json"] = np.array(str(residual["base_json"]))
        arrays["residual_scale"] = np.array(float(residual["scale"]))
        arrays["residual_direction"] = np.array(int(residual.get("direction", 1)))
    return arrays


def write_policy(path, arrays: dict, provenance: dict) -> None:
    """Write the policy (.npz) and ``provenance.json`` beside it, each atomically."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path = Path(path)
    atomic_write_bytes(path, buf.getvalue())
    atomic_write_bytes(path.with_name("provenance.json"), json_bytes(provenance))


__all__ = ["policy_arrays", "write_policy"]

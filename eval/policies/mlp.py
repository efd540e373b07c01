"""Plain numpy MLP policy stored in one ``.npz`` file.

File layout: ``spec`` (JSON string of :class:`eval.policy.PolicySpec` fields), ``W0, b0, W1, b1, ...``
(W_i shape (in, out): y = x @ W_i + b_i), ``activation`` ("elu" | "relu" | "tanh"; hidden layers),
``output_activation`` ("none" | "tanh"), optional ``obs_mean`` / ``obs_std`` (input normalisation).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import EvalError
from ..policy import PolicySpec

_ACT = {
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0))),
    "relu": lambda x: np.maximum(x, 0),
    "tanh": np.tanh,
    "none": lambda x: x,
}


def spec_from_dict(d: dict) -> PolicySpec:
    """PolicySpec from its ``to_dict`` form (lists become tuples)."""
    d = dict(d)
    for k in ("obs_fields", "joint_order"):
        if k in d:
            d[k] = tuple(d[k])
    try:
        return PolicySpec(**d)
    except TypeError as exc:
        raise EvalError(f"policy spec has unknown fields: {exc}") from None


class MlpPolicy:
    """A feed-forward numpy MLP; deterministic, no state besides the observation history kept by the runner."""

    def __init__(self, spec: PolicySpec, weights, biases, activation="elu", output_activation="none",
                 obs_mean=None, obs_std=None):
        if activation not in _ACT or output_activation not in _ACT:
            raise EvalError(f"MLP activation = {activation!r}/{output_activation!r}; valid: {', '.join(_ACT)}")
        self.spec = spec
        self.weights = [np.asarray(w, float) for w in weights]
        self.biases = [np.asarray(b, float) for b in biases]
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.ndim != 2 or b.shape != (w.shape[1],):
                raise EvalError(f"MLP layer {i}: W shape {w.shape} and b shape {b.shape} do not fit")
            if i and w.shape[0] != self.weights[i - 1].shape[1]:
                raise EvalError(f"MLP layer {i}: input {w.shape[0]} != previous output {self.weights[i - 1].shape[1]}")
        self.input_dim = self.weights[0].shape[0]
        self.output_dim = self.weights[-1].shape[1]
        self._act, self._out = _ACT[activation], _ACT[output_activation]
        self.activation, self.output_activation = activation, output_activation
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, float)
        self.obs_std = None if obs_std is None else np.asarray(obs_std, float)

    def reset(self, seed: int, q_grasp: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, float)
        if self.obs_mean is not None:
            x = (x - self.obs_mean) / np.maximum(self.obs_std, 1e-8)
        n = len(self.weights)
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            x = x @ w + b
            x = self._out(x) if i == n - 1 else self._act(x)
        return x


def save_mlp(path, policy: MlpPolicy) -> None:
    """Write ``policy`` to ``path`` (.npz) in the layout above."""
    arrays = {"spec": np.array(json.dumps(policy.spec.to_dict(), sort_keys=True)),
              "activation": np.array(policy.activation), "output_activation": np.array(policy.output_activation)}
    for i, (w, b) in enumerate(zip(policy.weights, policy.biases)):
        arrays[f"W{i}"], arrays[f"b{i}"] = w, b
    if policy.obs_mean is not None:
        arrays["obs_mean"], arrays["obs_std"] = policy.obs_mean, policy.obs_std
    np.savez(path, **arrays)


def load_mlp(path) -> MlpPolicy:
    """Read an MLP policy from ``path`` (.npz); raises EvalError on a malformed file."""
    path = Path(path)
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001
        raise EvalError(f"policy file {str(path)!r} is not a readable .npz: {exc}") from None
    if "spec" not in z or "W0" not in z:
        raise EvalError(f"policy file {str(path)!r} lacks 'spec' or 'W0' (see eval.policies.mlp)")
    spec = spec_from_dict(json.loads(str(z["spec"])))
    n = sum(1 for k in z.files if k.startswith("W"))
    ws = [z[f"W{i}"] for i in range(n)]
    bs = [z[f"b{i}"] for i in range(n)]
    return MlpPolicy(spec, ws, bs, str(z["activation"]) if "activation" in z else "elu",
                     str(z["output_activation"]) if "output_activation" in z else "none",
                     z["obs_mean"] if "obs_mean" in z else None, z["obs_std"] if "obs_std" in z else None)

"""Plain numpy MLP policy stored in one ``.npz`` file.

File layout: ``spec`` (JSON string of :class:`eval.sim.interface.PolicySpec` fields), ``W0, b0, W1, b1, ...``
(W_i shape (in, out): y = x @ W_i + b_i), ``activation`` ("elu" | "relu" | "tanh"; hidden layers),
``output_activation`` ("none" | "tanh"), optional ``obs_mean`` / ``obs_std`` (input normalisation).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ..errors import EvalError
from ..sim.interface import PolicySpec

_ACT = {
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0))),
    "relu": lambda x: np.maximum(x, 0),
    "tanh": np.tanh,
    "none": lambda x: x,
}


def spec_from_dict(d, where: str = "policy spec") -> PolicySpec:
    """PolicySpec from its ``to_dict`` form (lists become tuples); EvalError naming ``where`` (the file the
    spec came from) when it is not a JSON object with fields of the right types."""
    if not isinstance(d, dict):
        raise EvalError(
            f"{where}: the policy spec is a JSON {type(d).__name__}, not an object; valid: the fields "
            "of eval.sim.interface.PolicySpec"
        )
    d = dict(d)
    types = {
        "name": (str,),
        "control_hz": (int, float),
        "history": (int,),
        "action_mode": (str,),
        "action_scale": (int, float),
    }
    for key, kinds in types.items():
        if key in d and (not isinstance(d[key], kinds) or isinstance(d[key], bool)):
            raise EvalError(
                f"{where}: policy spec field {key} = {json.dumps(d[key])[:40]} is not a "
                f"{'string' if kinds == (str,) else 'integer' if kinds == (int,) else 'number'}"
            )
    for key in ("control_hz", "action_scale"):
        if key in d and not np.isfinite(d[key]):
            raise EvalError(f"{where}: policy spec field {key} = {d[key]} is not finite")
    for k in ("obs_fields", "joint_order"):
        if k in d:
            if not isinstance(d[k], list) or not all(isinstance(x, str) for x in d[k]):
                raise EvalError(f"{where}: policy spec field {k} is not a list of names")
            d[k] = tuple(d[k])
    try:
        return PolicySpec(**d)
    except EvalError as exc:
        raise EvalError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise EvalError(f"{where}: the policy spec is invalid ({exc})") from None


class MlpPolicy:
    """A feed-forward numpy MLP; deterministic, no state besides the observation history kept by the runner."""

    def __init__(
        self, spec: PolicySpec, weights, biases, activation="elu", output_activation="none", obs_mean=None, obs_std=None
    ):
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
    arrays = {
        "spec": np.array(json.dumps(policy.spec.to_dict(), sort_keys=True)),
        "activation": np.array(policy.activation),
        "output_activation": np.array(policy.output_activation),
    }
    for i, (w, b) in enumerate(zip(policy.weights, policy.biases)):
        arrays[f"W{i}"], arrays[f"b{i}"] = w, b
    if policy.obs_mean is not None:
        arrays["obs_mean"], arrays["obs_std"] = policy.obs_mean, policy.obs_std
    np.savez(path, **arrays)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:160]


def _string(arrays: dict, key: str, where: str, default: str | None = None) -> str:
    if key not in arrays:
        if default is None:
            raise EvalError(f"{where} lacks {key!r} (see eval.policies.mlp)")
        return default
    a = arrays[key]
    if a.ndim != 0 or a.dtype.kind not in "US":
        raise EvalError(f"{where}: {key!r} is not a string (dtype {a.dtype}, shape {a.shape})")
    return str(a)


def _numeric(arrays: dict, key: str, where: str, ndim: int) -> np.ndarray:
    a = arrays[key]
    if a.dtype.kind not in "fiu" or a.ndim != ndim:
        raise EvalError(f"{where}: {key} has dtype {a.dtype} and shape {a.shape}; valid: a {ndim}-D array of numbers")
    a = a.astype(float)
    if not np.isfinite(a).all():
        raise EvalError(
            f"{where}: {key} holds {int((~np.isfinite(a)).sum())} NaN or infinite value(s); valid: finite weights"
        )
    return a


def read_npz(path) -> tuple[dict, str]:
    """(every member of the .npz at ``path`` as arrays, the file's name for messages); EvalError naming the
    file when it is not a readable npz (broken member, object array)."""
    path = Path(path)
    where = f"policy file {str(path)!r}"
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}  # reads every member: a broken one fails here
    except Exception as exc:  # noqa: BLE001 - zipfile, numpy and OS errors alike
        raise EvalError(f"{where} is not a readable .npz ({type(exc).__name__}: {_one_line(exc)})") from None
    return arrays, where


def load_mlp(path) -> MlpPolicy:
    """Read an MLP policy from ``path`` (.npz); raises EvalError naming the file on a malformed file: not a
    readable npz (broken member, object array), a spec that is not JSON, a missing or non-numeric layer,
    wrong shapes, NaN or infinite weights."""
    return mlp_from_arrays(*read_npz(path))


def mlp_from_arrays(arrays: dict, where: str) -> MlpPolicy:
    """The MLP policy held by the members ``arrays`` of an .npz (``where`` names the file in errors)."""
    if not isinstance(arrays, dict) or "spec" not in arrays or "W0" not in arrays:
        raise EvalError(f"{where} lacks 'spec' or 'W0' (see eval.policies.mlp)")
    try:
        spec_json = json.loads(_string(arrays, "spec", where))
    except json.JSONDecodeError as exc:
        raise EvalError(f"{where}: 'spec' is not JSON ({exc.msg}); valid: the JSON of a PolicySpec") from None
    spec = spec_from_dict(spec_json, where)
    w_idx = sorted(int(m.group(1)) for k in arrays if (m := re.fullmatch(r"W(\d+)", k)))
    b_idx = sorted(int(m.group(1)) for k in arrays if (m := re.fullmatch(r"b(\d+)", k)))
    n = len(w_idx)
    if w_idx != list(range(n)):
        raise EvalError(
            f"{where}: layers W{', W'.join(map(str, w_idx))} are not numbered 0..{n - 1}; valid: W0, b0, W1, b1, ..."
        )
    if b_idx != list(range(n)):
        missing = sorted(set(range(n)) - set(b_idx)) or sorted(set(b_idx) - set(range(n)))
        raise EvalError(
            f"{where}: bias b{missing[0]} does not match the weights W0..W{n - 1}; valid: one b<i> per W<i>"
        )
    ws = [_numeric(arrays, f"W{i}", where, 2) for i in range(n)]
    bs = [_numeric(arrays, f"b{i}", where, 1) for i in range(n)]
    mean = std = None
    if ("obs_mean" in arrays) != ("obs_std" in arrays):
        raise EvalError(f"{where}: has only one of obs_mean / obs_std; valid: both or neither")
    if "obs_mean" in arrays:
        mean, std = _numeric(arrays, "obs_mean", where, 1), _numeric(arrays, "obs_std", where, 1)
        if mean.shape != (ws[0].shape[0],) or std.shape != mean.shape or not (std > 0).all():
            raise EvalError(
                f"{where}: obs_mean {mean.shape} / obs_std {std.shape} do not fit the input size "
                f"{ws[0].shape[0]} (std must be > 0)"
            )
    try:
        return MlpPolicy(
            spec,
            ws,
            bs,
            _string(arrays, "activation", where, "elu"),
            _string(arrays, "output_activation", where, "none"),
            mean,
            std,
        )
    except EvalError as exc:
        raise EvalError(f"{where}: {exc}") from None

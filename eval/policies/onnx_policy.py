"""ONNX policy via onnxruntime (CPU, one thread).

The PolicySpec comes from the model's metadata property ``tipcast_policy_spec`` (JSON) or a sidecar file
``<model>.json``. The network takes one float32 input of shape (1, n_obs) or (1, history, frame_dim)
(batch dims may be symbolic) and returns (1, 16).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..errors import EvalError
from .mlp import spec_from_dict


class OnnxPolicy:
    """Runs an ONNX network each control step."""

    def __init__(self, path, spec=None):
        import onnxruntime as ort

        path = Path(path)
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001
            raise EvalError(
                f"policy file {str(path)!r} is not a loadable ONNX model: {exc}".replace("\n", " ")
            ) from None
        if spec is None:
            meta = self.session.get_modelmeta().custom_metadata_map
            if "tipcast_policy_spec" in meta:
                where = f"policy file {str(path)!r} (metadata tipcast_policy_spec)"
                spec = spec_from_dict(_json(meta["tipcast_policy_spec"], where), where)
            else:
                side = path.with_suffix(".json")
                if not os.path.isfile(side):
                    raise EvalError(
                        f"policy file {str(path)!r} has no 'tipcast_policy_spec' metadata and no sidecar {side.name}"
                    )
                where = f"policy sidecar {str(side)!r}"
                try:
                    text = side.read_bytes().decode("utf-8")
                except (OSError, UnicodeDecodeError) as exc:
                    raise EvalError(f"{where} cannot be read as UTF-8 text ({type(exc).__name__})") from None
                spec = spec_from_dict(_json(text, where), where)
        _check_weights(path)
        self.spec = spec
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        if len(inputs) != 1:
            raise EvalError(f"policy {spec.name!r}: ONNX model has {len(inputs)} inputs; one is supported")
        self._in = inputs[0].name
        shape = [d if isinstance(d, int) else None for d in inputs[0].shape]
        self._shape = shape
        if len(shape) == 3 and shape[1] is not None and shape[2] is not None:
            self.input_dim = shape[1] * shape[2]
            self._reshape = (1, shape[1], shape[2])
        elif len(shape) == 2 and shape[1] is not None:
            self.input_dim = shape[1]
            self._reshape = (1, shape[1])
        else:
            raise EvalError(
                f"policy {spec.name!r}: ONNX input shape {inputs[0].shape} is not (batch, n_obs) "
                f"or (batch, history, frame_dim)"
            )
        oshape = outputs[0].shape
        self.output_dim = oshape[-1] if isinstance(oshape[-1], int) else None

    def reset(self, seed: int, q_grasp: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, np.float32).reshape(self._reshape)
        return np.asarray(self.session.run(None, {self._in: x})[0], float).reshape(-1)


def _json(text: str, where: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise EvalError(
            f"{where} is not JSON ({exc.msg} at line {exc.lineno}); valid: the JSON of a PolicySpec"
        ) from None


def _check_weights(path: Path) -> None:
    """Refuse a model whose stored weights (initializers, constants) hold NaN or infinite values."""
    import onnx
    from onnx import numpy_helper

    try:
        model = onnx.load(str(path), load_external_data=False)
        tensors = list(model.graph.initializer) + [
            a.t for n in model.graph.node for a in n.attribute if a.type == onnx.AttributeProto.TENSOR
        ]
        for t in tensors:
            arr = numpy_helper.to_array(t)
            if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
                raise EvalError(
                    f"policy file {str(path)!r}: weight {t.name or '(constant)'!r} holds "
                    f"{int((~np.isfinite(arr)).sum())} NaN or infinite value(s); valid: finite weights"
                )
    except EvalError:
        raise
    except Exception:  # noqa: BLE001 - external data, exotic dtypes: the session loaded them, keep going
        pass


def load_onnx(path) -> OnnxPolicy:
    """An OnnxPolicy from ``path``; raises EvalError on a malformed file or spec."""
    return OnnxPolicy(path)

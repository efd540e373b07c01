"""tipcast's built-in fixed in-hand rotation policy: the shipped, frozen pad-gait file and its loader.

The gait (:mod:`eval.policies.pad_gait`) was tuned on the stock fingertip only (``tipcast policy tune --seed 0``,
:mod:`eval.policies.tuning`) and is one code path for every fingertip and object.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import EvalError
from .pad_gait import PadGait, PadGaitPolicy, policy_dict, policy_from_dict  # noqa: F401

DEFAULT_PATH = Path(__file__).with_name("builtin_gait.json")


def load(path: Path | None = None, direction: int = 1) -> PadGaitPolicy:
    """Load the frozen built-in policy (default: the shipped ``builtin_gait.json``)."""
    path = Path(path) if path is not None else DEFAULT_PATH
    try:
        d = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise EvalError(f"policy file {path}: cannot read ({exc.__class__.__name__})") from None
    return policy_from_dict(d, str(path), direction)

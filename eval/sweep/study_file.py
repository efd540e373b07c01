"""``OUT/study.journal`` (Optuna's JournalFileBackend) checked on read, before ``--resume`` appends to it.

Every complete line must be a UTF-8 JSON object with an integer ``op_code`` Optuna knows and the fields that
operation needs, and the whole log must replay in Optuna's own journal storage; otherwise the sweep is refused
with one line naming the file, the line and what was expected (nothing is written). A partial last line, left
by a process killed while appending, is ignored when read and cut off on resume (:func:`truncate_partial`),
as :class:`eval.experiment.journal.Journal` does for the evaluation's journal, so a killed search resumes.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path

from ..errors import EvalError

#: Optuna's journal operations (optuna.storages.journal JournalOperation) -> the fields each one needs, as
#: (name, JSON type) pairs: "int", "str", "list", "dict", "number" (int or float), "any".
OPERATIONS: dict[int, tuple[tuple[str, str], ...]] = {
    0: (("study_name", "str"), ("directions", "list")),  # create study
    1: (("study_id", "int"),),  # delete study
    2: (("study_id", "int"), ("user_attr", "dict")),
    3: (("study_id", "int"), ("system_attr", "dict")),
    4: (("study_id", "int"),),  # create trial
    5: (("trial_id", "int"), ("param_name", "str"), ("distribution", "str"), ("param_value_internal", "number")),
    6: (("trial_id", "int"), ("state", "int")),
    7: (("trial_id", "int"), ("step", "int"), ("intermediate_value", "any")),
    8: (("trial_id", "int"), ("user_attr", "dict")),
    9: (("trial_id", "int"), ("system_attr", "dict")),
    10: (),  # discard trials (written by other Optuna front ends only)
}

_TYPES = {
    "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "str": lambda v: isinstance(v, str),
    "list": lambda v: isinstance(v, list),
    "dict": lambda v: isinstance(v, dict),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "any": lambda v: True,
}


def _problem(raw: bytes) -> tuple[str | None, dict | None]:
    if b"\0" in raw:
        return "it holds NUL bytes", None
    try:
        log = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        return "it is not UTF-8 text", None
    except (ValueError, RecursionError):
        return "it is not JSON", None
    if not isinstance(log, dict):
        return f"it holds a JSON {type(log).__name__}, not an object", None
    op = log.get("op_code")
    if not _TYPES["int"](op) or op not in OPERATIONS:
        return f"op_code = {json.dumps(op)[:30]} is not an Optuna journal operation (0..{max(OPERATIONS)})", None
    if not isinstance(log.get("worker_id"), str):
        return "it has no 'worker_id' string", None
    for name, kind in OPERATIONS[op]:
        if name not in log or not _TYPES[kind](log[name]):
            return f"operation {op} has no '{name}' of type {kind}", None
    return None, log


def read_logs(path) -> list[dict]:
    """The operations of a study journal, each checked (see the module doc); a partial last line is left out.
    Raises EvalError naming the file and the line on a damaged one."""
    path = Path(path)
    logs = []
    try:
        with open(path, "rb") as fh:
            for n, raw in enumerate(fh, start=1):
                if not raw.endswith(b"\n"):
                    break  # partial last line of a killed process
                problem, log = _problem(raw)
                if problem is not None:
                    raise _damaged(path, n, problem)
                logs.append(log)
    except OSError as exc:
        raise EvalError(f"study journal {path} cannot be read: {exc.strerror}") from None
    return logs


def _damaged(path: Path, line: int, problem: str) -> EvalError:
    return EvalError(
        f"study journal {path} line {line} is damaged: {problem}; valid: the study.journal tipcast sweep --search "
        "writes (repair or remove the line, or choose another --out)"
    )


def check_study_file(path) -> None:
    """Check ``path`` (when it exists): every line (:func:`read_logs`), then a replay of the whole log in Optuna's
    JournalStorage (read-only, in memory), which refuses what the line checks let through (a trial of a study
    that does not exist, a parameter outside its distribution). EvalError naming the line."""
    path = Path(path)
    if not os.path.lexists(path):
        return
    logs = read_logs(path)
    if not logs:
        return
    from optuna.storages import JournalStorage
    from optuna.storages.journal import BaseJournalBackend

    count = [0]

    class _Replay(BaseJournalBackend):
        def read_logs(self, log_number_from: int) -> Iterator[dict]:
            for k in range(log_number_from, len(logs)):
                count[0] = k + 1
                yield logs[k]

        def append_logs(self, logs_: list[dict]) -> None:  # pragma: no cover - never called on a replay
            raise EvalError("a replay of the study journal does not write")

    try:
        storage = JournalStorage(_Replay())
        for study in storage.get_all_studies():
            storage.get_all_trials(study._study_id, None)
    except EvalError:
        raise
    except Exception as exc:  # noqa: BLE001 - whatever Optuna's replay of a damaged log raises
        raise _damaged(path, count[0], f"Optuna cannot replay it ({type(exc).__name__})") from None


def truncate_partial(path) -> bool:
    """Cut a partial last line (no newline) off ``path`` so that appends start on a line of their own.
    Returns whether anything was cut."""
    path = Path(path)
    if not os.path.lexists(path):
        return False
    with open(path, "r+b") as fh:
        size = fh.seek(0, os.SEEK_END)
        if size == 0:
            return False
        fh.seek(size - 1)
        if fh.read(1) == b"\n":
            return False
        fh.seek(0)
        data = fh.read()
        fh.truncate(data.rfind(b"\n") + 1)
        fh.flush()
        os.fsync(fh.fileno())
    return True

"""The files of a training run folder checked on read, before ``tipcast policy train --resume`` does any work.

``run.json``, ``checkpoint.json``, ``checkpoint.msgpack`` and ``curves.csv`` are read back; each must be a
regular file of the right schema and types, and together they must agree: the checkpoint's env steps are its
updates x rollout x environments and equal the ``env_steps`` that ``curves.csv`` recorded for that update,
and ``checkpoint.msgpack`` is the state whose sha256 ``checkpoint.json`` names. ``--resume`` therefore never
continues (or re-exports) from a checkpoint claiming more than the run did. Files tipcast exports at the end
(``policy.npz``, ``provenance.json``) are replaced only while they are the ones the run's marker lists.
Every refusal is one EvalError line naming the file, the field and what was expected.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import stat
from pathlib import Path

from ..errors import EvalError

#: The counters of a curriculum state (checkpoint.json "curriculum").
CURRICULUM_KEYS = ("stage", "ema", "stage_steps")


def _int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_regular(path: Path) -> None:
    """Refuse a run file that exists but is not a regular file (a folder, a link, a FIFO)."""
    if os.path.lexists(path) and not stat.S_ISREG(os.lstat(path).st_mode):
        raise EvalError(
            f"--out: {path} is not a regular file; valid: the {path.name} tipcast policy train writes "
            "(move it away or choose another --out)"
        )


def read_json(path: Path, what: str) -> dict:
    """A run file's JSON object (EvalError naming the file when it is not one)."""
    check_regular(path)
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise EvalError(f"{what}: {path} is damaged ({type(exc).__name__}); valid: the file tipcast wrote") from None
    if not isinstance(doc, dict):
        raise EvalError(f"{what}: {path} holds a JSON {type(doc).__name__}; valid: the JSON object tipcast wrote")
    return doc


def read_curve_rows(path: Path, fields: tuple[str, ...]) -> list[dict]:
    """The rows of ``curves.csv`` (numbers as floats; '' and 'nan' as NaN), checked: the header is ``fields``,
    every value a number, ``iteration`` 1, 2, 3, ... and ``env_steps`` non-decreasing. EvalError naming the
    file, the line and the field."""
    check_regular(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise EvalError(
            f"--resume: {path} is damaged ({type(exc).__name__}); valid: the curves.csv tipcast wrote"
        ) from None
    if not lines or tuple(lines[0]) != tuple(fields):
        raise EvalError(
            f"--resume: {path} line 1 is not the curves header ({', '.join(fields[:3])}, ...); valid: the "
            "curves.csv tipcast policy train writes (or remove it with checkpoint.* to start over)"
        )
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if len(line) != len(fields):
            raise EvalError(f"--resume: {path} line {n} has {len(line)} fields; valid: {len(fields)}")
        row = {}
        for k, v in zip(fields, line):
            try:
                row[k] = float("nan") if v in ("", "nan") else float(v)
            except ValueError:
                raise EvalError(
                    f"--resume: {path} line {n}: {k} = {v[:20]!r} is not a number; valid: the curves.csv tipcast wrote"
                ) from None
        if row["iteration"] != len(rows) + 1:
            raise EvalError(
                f"--resume: {path} line {n}: iteration = {line[0][:20]}; valid: {len(rows) + 1} (updates in order)"
            )
        if not math.isfinite(row["env_steps"]) or (rows and row["env_steps"] < rows[-1]["env_steps"]):
            raise EvalError(f"--resume: {path} line {n}: env_steps = {line[1][:20]} goes back or is not finite")
        rows.append(row)
    return rows


def check_checkpoint(meta: dict, path: Path, state_path: Path, per_update: int, max_stages: int, max_steps: int):
    """Check ``checkpoint.json`` (``meta``): ``steps`` an integer 1..max_steps equal to ``iteration`` x
    ``per_update`` (env steps per PPO update), ``curriculum`` a state with ``stage`` < ``max_stages``, and
    ``checkpoint.msgpack`` the state it names (sha256, when recorded) and a msgpack map. EvalError naming the
    field."""
    steps, it = meta.get("steps"), meta.get("iteration")
    if not _int(it) or it < 1:
        raise EvalError(f"--resume: {path}: iteration = {json.dumps(it)[:30]}; valid: an integer >= 1 (PPO updates)")
    if not _int(steps) or not 1 <= steps <= max_steps:
        raise EvalError(
            f"--resume: {path}: steps = {json.dumps(steps)[:30]}; valid: an integer 1..{max_steps} (env steps)"
        )
    if steps != it * per_update:
        raise EvalError(
            f"--resume: {path}: steps = {steps} after {it} updates; valid: {it * per_update} "
            f"({per_update} env steps per update): the checkpoint claims what the run did not do"
        )
    cur = meta.get("curriculum")
    if not isinstance(cur, dict) or any(k not in cur for k in CURRICULUM_KEYS):
        raise EvalError(
            f"--resume: {path}: curriculum = {json.dumps(cur)[:40]}; valid: an object with {', '.join(CURRICULUM_KEYS)}"
        )
    if not _int(cur["stage"]) or not 0 <= cur["stage"] < max_stages:
        raise EvalError(f"--resume: {path}: curriculum.stage = {cur['stage']!r}; valid: 0..{max_stages - 1}")
    if not _int(cur["stage_steps"]) or not 0 <= cur["stage_steps"] <= steps:
        raise EvalError(f"--resume: {path}: curriculum.stage_steps = {cur['stage_steps']!r}; valid: 0..{steps}")
    ema = cur["ema"]
    if ema is not None and (not isinstance(ema, (int, float)) or isinstance(ema, bool) or not 0 <= ema <= 1):
        raise EvalError(f"--resume: {path}: curriculum.ema = {ema!r}; valid: null or a success rate 0..1")
    check_regular(state_path)
    data = state_path.read_bytes()
    digest = meta.get("state_sha256")
    if digest is not None and digest != hashlib.sha256(data).hexdigest():
        raise EvalError(
            f"--resume: {state_path} is not the state {path.name} names (sha256 differs); valid: the checkpoint "
            "pair tipcast wrote (or remove checkpoint.* to start over)"
        )
    import flax.serialization

    try:
        state = flax.serialization.msgpack_restore(data)
    except Exception as exc:  # noqa: BLE001 - msgpack's errors on damaged bytes
        raise EvalError(
            f"--resume: {state_path} is damaged ({type(exc).__name__}); valid: the checkpoint tipcast wrote "
            "(or remove checkpoint.* to start over)"
        ) from None
    if not isinstance(state, dict) or not {"policy", "value", "sample_counter"} <= set(state):
        raise EvalError(f"--resume: {state_path} is not a training state; valid: the checkpoint tipcast wrote")


def check_recorded(meta: dict, rows: list[dict], path: Path) -> None:
    """The checkpoint never claims more than ``curves.csv`` recorded: its update must be there, with its steps."""
    it, steps = meta["iteration"], meta["steps"]
    if len(rows) < it or rows[it - 1]["env_steps"] != steps:
        recorded = f"{int(rows[-1]['env_steps'])} env steps in {len(rows)} updates" if rows else "no update"
        raise EvalError(
            f"--resume: {path} claims {steps} env steps in {it} updates but curves.csv records {recorded}; "
            "valid: the checkpoint of this run (or remove checkpoint.* to start over)"
        )


def check_exports(out: Path, names: tuple[str, ...], marker: dict | None) -> None:
    """``policy.npz`` / ``provenance.json`` are replaced only while they are the files the run's marker lists."""
    from fingertips.common import sha256_file

    listed = (marker or {}).get("files") or {}
    for name in names:
        p = out / name
        if not os.path.lexists(p):
            continue
        check_regular(p)
        if listed.get(name) != sha256_file(p):
            raise EvalError(
                f"--out: {p} is not the file this training run wrote (its marker does not list it as it is); "
                "valid: move it away, or choose another --out"
            )


def exported_steps(path: Path) -> int | None:
    """The env steps of the policy a run exported (``provenance.json``'s ``env_steps``; None without one)."""
    if not os.path.lexists(path):
        return None
    doc = read_json(path, "--resume")
    steps = doc.get("env_steps")
    if not _int(steps) or steps < 0:
        raise EvalError(f"--resume: {path}: env_steps = {json.dumps(steps)[:30]}; valid: a non-negative integer")
    return steps


def check_not_lower(exported: int | None, resume_at: int, out: Path) -> None:
    """``--resume`` never lowers what a run has done: refuse to continue from ``resume_at`` env steps when the
    run already exported a policy trained for more (its checkpoint was replaced by an older one, or removed)."""
    if exported is not None and exported > resume_at:
        raise EvalError(
            f"--resume: {out / 'policy.npz'} was exported after {exported} env steps but the checkpoint is at "
            f"{resume_at}; valid: the run's own last checkpoint (--resume never lowers what a run has done), or "
            "another --out"
        )

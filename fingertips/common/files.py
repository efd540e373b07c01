"""All-or-nothing output: atomic folders and files, and canonical JSON (stdlib + numpy; no units).

Every command writes into a temporary sibling folder and renames it into place only when all files are
written, so a failure never leaves a half-written output; it replaces only folders it wrote itself (marker
file ``.tipcast``, see :mod:`fingertips.common.paths`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np


@contextlib.contextmanager
def atomic_dir(
    target: str | os.PathLike, replace: bool = True, kind: str = "output", what: str = "--out"
) -> Iterator[Path]:
    """Yield a temporary folder next to ``target``; on success it becomes ``target`` (marked as a tipcast
    ``kind`` folder, see :mod:`fingertips.paths`); on any error it is removed and ``target`` is untouched.

    tipcast replaces only what it wrote itself: an existing ``target`` is replaced only when ``replace``
    and :func:`fingertips.paths.check_replaceable` allows it (checked before the temporary folder is made
    and again just before the swap); a file, a link or a folder holding anything else is refused with
    :class:`fingertips.paths.PathError` (``what`` names the parameter in the message). Folders created
    for ``target`` are removed again if the write fails."""
    from .paths import PathError, check_replaceable, write_marker

    target = Path(target)
    if target.name in ("", ".", ".."):
        raise PathError(f"{what}: {str(target)!r} does not name a folder of its own; valid: a path ending in a name")
    check_replaceable(target, kind, what)
    if not replace and os.path.lexists(target):
        raise PathError(f"{what}: {str(target)!r} exists; valid: a new folder")
    created = []  # folders made for the target, removed again (when empty) if the write fails
    parent = Path(os.path.abspath(target.parent))
    while not os.path.lexists(parent) and parent != parent.parent:
        created.append(parent)
        parent = parent.parent
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    except BaseException:
        _remove_empty(created)
        raise
    try:
        yield tmp
        write_marker(tmp, kind)
        if os.path.lexists(target):
            check_replaceable(target, kind, what)
            if not replace:
                raise PathError(f"{what}: {str(target)!r} exists; valid: a new folder")
            trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
            old = trash / target.name
            try:
                target.rename(old)
                tmp.rename(target)
            except BaseException:
                if os.path.lexists(old) and not os.path.lexists(target):
                    old.rename(target)  # put the previous output back
                if not os.path.lexists(old):
                    shutil.rmtree(trash, ignore_errors=True)
                raise
            shutil.rmtree(trash, ignore_errors=True)
        else:
            tmp.rename(target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_empty(created)
        raise


def _remove_empty(folders: list[Path]) -> None:
    """Remove ``folders`` (innermost first) as long as they are empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            break


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _clean(obj):
    """Numpy -> Python, floats rounded to 12 significant digits (stable text across platforms)."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        if not math.isfinite(v):
            return None
        return float(f"{v:.12g}")
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, Path):
        return obj.as_posix()
    return obj


def json_bytes(obj) -> bytes:
    """Canonical JSON: sorted keys, 2-space indent, floats to 12 significant digits, newline."""
    return (json.dumps(_clean(obj), indent=2, sort_keys=True) + "\n").encode()


def write_json(path: str | os.PathLike, obj) -> None:
    """Write canonical JSON (see :func:`json_bytes`)."""
    Path(path).write_bytes(json_bytes(obj))

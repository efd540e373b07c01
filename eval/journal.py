"""Results journal: JSONL, one line per finished episode, flushed and fsynced at once.

Line 1 is a header ``{"type": "header", "config": ..., "config_hash": ...}``; every other line is
``{"type": "episode", "key": ..., "tip": ..., "object": ..., "tilt": ..., "index": ..., "seed": ..., "summary": {...}}``.
A run killed mid-write leaves at most one partial last line, which :func:`read_journal` ignores.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from . import EvalError

JOURNAL_NAME = "journal.jsonl"


def _line(obj) -> bytes:
    return (json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True) + "\n").encode()


class Journal:
    """Append-only journal file in ``out_dir``."""

    def __init__(self, out_dir, config: dict, config_hash: str, resume: bool):
        self.path = Path(out_dir) / JOURNAL_NAME
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.done: dict[str, dict] = {}
        if self.path.exists() and self.path.stat().st_size > 0:
            header, episodes = read_journal(self.path)
            if not resume:
                raise EvalError(f"{self.path} already holds {len(episodes)} episode(s); pass --resume to continue "
                                f"it or choose another --out")
            if header is None or header.get("config_hash") != config_hash:
                raise EvalError(f"{self.path} was written for a different grid configuration; "
                                f"resume needs the same options (or choose another --out)")
            self.done = {e["key"]: e for e in episodes}
            self._truncate_partial()
            self._fh = open(self.path, "ab")
        else:
            self._fh = open(self.path, "wb")
            self._write({"type": "header", "config": config, "config_hash": config_hash})

    def _truncate_partial(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(self.path, "r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def _write(self, obj) -> None:
        self._fh.write(_line(obj))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, record: dict) -> None:
        """Append one finished episode (dict with at least ``key``) and fsync."""
        rec = {"type": "episode", **record}
        self._write(rec)
        self.done[rec["key"]] = rec

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_journal(path) -> tuple[dict | None, list[dict]]:
    """(header, episode records) of a journal file; later duplicates of a key replace earlier ones."""
    path = Path(path)
    if path.is_dir():
        path = path / JOURNAL_NAME
    if not path.is_file():
        raise EvalError(f"no results journal at {path}")
    header, eps = None, {}
    with open(path, "rb") as fh:
        for raw in fh:
            if not raw.endswith(b"\n"):
                break  # partial last line of a killed run
            try:
                rec = json.loads(raw)
            except json.JSONDecodeError:
                continue
            if rec.get("type") == "header":
                header = rec
            elif rec.get("type") == "episode":
                eps[rec["key"]] = rec
    return header, list(eps.values())

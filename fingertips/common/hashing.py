"""Content hashes (cache keys, file digests) and the root of tipcast's on-disk caches."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from .files import json_bytes


def cache_root() -> Path:
    """Root of tipcast's on-disk caches: ``$TIPCAST_CACHE``, else ``~/.cache/tipcast``."""
    root = os.environ.get("TIPCAST_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "tipcast"


def sha256_file(path: str | os.PathLike) -> str:
    """sha256 hex digest of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sha256_json(obj) -> str:
    """sha256 hex digest of the canonical JSON of ``obj`` (cache keys)."""
    return hashlib.sha256(json_bytes(obj)).hexdigest()

"""Shared test fixtures. ``../shared`` (beside the repository) holds the upstream Allegro models; the tests that
splice into them always run: where the folder is in none of the places :func:`_shared_root` looks, they fail and
say how to point at it (``TIPCAST_SHARED``)."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

# Tests never read or fill the user's caches (~/.cache/tipcast or a $TIPCAST_CACHE of their own): one fresh
# cache root per test process, inherited by subprocesses and worker processes, removed when the session ends.
_CACHE_ROOT = tempfile.mkdtemp(prefix="tipcast-test-cache-")
os.environ["TIPCAST_CACHE"] = _CACHE_ROOT


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_CACHE_ROOT, ignore_errors=True)


def pytest_collection_modifyitems(config, items):
    """``TIPCAST_TEST_ORDER=reverse`` (with ``-p no:randomly``) runs the suite back to front: the tests must not
    depend on their order (CI runs them in a random one, pytest-randomly)."""
    if os.environ.get("TIPCAST_TEST_ORDER") == "reverse":
        items.reverse()


REPO = Path(__file__).resolve().parents[1]


def _shared_root() -> Path:
    """The shared-data folder: ``$TIPCAST_SHARED`` if set; else ``shared`` beside this repository, or beside the
    local repository it was cloned from (a scratch clone made elsewhere, ``git clone . /tmp/x``)."""
    if os.environ.get("TIPCAST_SHARED"):
        return Path(os.environ["TIPCAST_SHARED"])
    candidates = [REPO.parent / "shared"]
    try:
        origin = subprocess.run(
            ["git", "-C", str(REPO), "config", "--get", "remote.origin.url"], capture_output=True, text=True, timeout=10
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        origin = ""
    if origin and Path(origin).is_dir():
        candidates.append(Path(origin).resolve().parent / "shared")
    return next((c for c in candidates if (c / "allegro").is_dir()), candidates[0])


SHARED = _shared_root()


@pytest.fixture(scope="session")
def shared_allegro() -> Path:
    """Path to ``shared/allegro``; fails (never skips) where it is missing."""
    path = SHARED / "allegro"
    if not path.is_dir():
        pytest.fail(
            f"{path} is missing: the upstream Allegro models are needed; set TIPCAST_SHARED to the folder "
            "that holds allegro/"
        )
    return path


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


def run_cli(args, capsys=None):
    """Run ``tipcast ARGS`` in-process; returns (exit code, stdout, stderr) when capsys is given."""
    import cli

    try:
        cli.main([str(a) for a in args])
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    if capsys is None:
        return code, "", ""
    cap = capsys.readouterr()
    return code, cap.out, cap.err

"""Shared test fixtures. ``../shared`` (beside the repository) holds the upstream Allegro models;
tests that need it skip only when it is absent outside CI (on CI, CI=true, it must exist)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

# Tests never read or fill the user's caches (~/.cache/tipcast): one fresh cache root per run,
# inherited by subprocesses and worker processes.
os.environ.setdefault("TIPCAST_CACHE", tempfile.mkdtemp(prefix="tipcast-test-cache-"))

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("TIPCAST_SHARED", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def shared_allegro() -> Path:
    """Path to ``../shared/allegro`` (fails on CI if missing, skips elsewhere)."""
    path = SHARED / "allegro"
    if not path.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"{path} is missing on CI")
        pytest.skip(f"{path} not present")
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

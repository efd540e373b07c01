"""``--executor ray --address`` against a real Ray cluster: a head started here on the loopback address (its own
port, temp dir and one CPU), ``tipcast eval`` and ``tipcast sweep`` run on it as a user would (subprocesses),
their journals compared record for record with a process-pool run; the cluster is stopped by its process group
(only the processes this test started)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from tests.conftest import REPO

SMALL = ["--objects", "cylinder", "--tilts", "0", "--cap-s", "0.5", "--cache-candidates", "3", "--workers", "1"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _answers(port: int) -> bool:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


@pytest.fixture
def ray_head():
    """A Ray head on 127.0.0.1 (``ray start --head --block``) in its own session; yields its address."""
    port = _free_port()
    temp = Path(tempfile.mkdtemp(prefix="rt", dir="/tmp"))  # short: Ray's socket paths must fit in 107 bytes
    ray = Path(sys.executable).with_name("ray")
    proc = subprocess.Popen(
        [
            str(ray),
            "start",
            "--head",
            "--block",
            "--port",
            str(port),
            "--node-ip-address",
            "127.0.0.1",
            "--temp-dir",
            str(temp),
            "--num-cpus",
            "1",
            "--include-dashboard=false",
            "--disable-usage-stats",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.time() + 90
        while not _answers(port):
            assert proc.poll() is None and time.time() < deadline, "the Ray head did not start"
            time.sleep(0.2)
        yield f"127.0.0.1:{port}"
    finally:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(proc.pid, sig)
                proc.wait(timeout=30)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue
        shutil.rmtree(temp, ignore_errors=True)


def _cli(*args):
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    env["PYTHONPATH"] = str(REPO)
    return subprocess.run(
        [sys.executable, "-m", "cli", *map(str, args)], cwd=REPO, env=env, capture_output=True, text=True, timeout=300
    )


def _records(path: Path) -> dict:
    from eval.experiment.journal import read_journal

    header, eps = read_journal(path)
    return {"config_hash": header["config_hash"], "records": {e["key"]: e for e in eps}}


@pytest.mark.slow
def test_eval_and_sweep_on_a_ray_cluster_journal_what_the_process_pool_journals(ray_head, tmp_path):
    cache = ["--cache-dir", tmp_path / "grasps"]
    ev = ["eval", "--fingertips", "stock", *SMALL, "--episodes", "2", "--policy", "hold", *cache]
    sw = ["sweep", "--kx", "0", "--ky", "50", *SMALL, "--episodes", "1", "--no-plots", *cache]
    for argv, journal in ((ev, "journal.jsonl"), (sw, "points/kx0_ky50/journal.jsonl")):
        local = _cli(*argv, "--out", tmp_path / f"{argv[0]}-local")
        assert local.returncode == 0, local.stderr
        remote = _cli(*argv, "--executor", "ray", "--address", ray_head, "--out", tmp_path / f"{argv[0]}-ray")
        assert remote.returncode == 0, remote.stderr
        a = _records(tmp_path / f"{argv[0]}-local" / journal)
        b = _records(tmp_path / f"{argv[0]}-ray" / journal)
        assert a == b and len(a["records"]) == (2 if argv[0] == "eval" else 1), json.dumps(a)[:300]

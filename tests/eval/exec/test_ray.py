"""Ray executor on a local Ray runtime: same journal entries as the process pool."""

import pytest
import ray  # noqa: F401  (the CI installs tipcast[ray]; this test is never skipped)

from eval.api import make_grid
from eval.experiment.driver import run_grid
from eval.experiment.journal import read_journal


@pytest.mark.slow
def test_ray_matches_local_processes(tmp_path):
    g = make_grid(
        fingertips="stock",
        objects="cylinder",
        tilts="0",
        episodes=3,
        seed=11,
        policy="hold",
        cap_s=0.5,
        cache_candidates=2,
        cache_dir=str(tmp_path / "cache"),
    )
    run_grid(g, tmp_path / "local", workers=1)
    run = run_grid(g, tmp_path / "ray", workers=2, executor="ray")
    assert run.n_run == 3
    local = {e["key"]: e["summary"] for e in read_journal(tmp_path / "local")[1]}
    remote = {e["key"]: e["summary"] for e in read_journal(tmp_path / "ray")[1]}
    assert local == remote

"""Benchmark of the start-grasp caches: build time of the shared candidates' grasp sets, cold and warm.

Builds the grasp sets of N candidates (default 1000) x the five preset fingertips x the three preset objects,
checked at the paper grid's tilts, as `tipcast eval` builds them (chunks of 50 candidates as jobs on 2 worker
processes), into a fresh cache folder; then reads them back. Prints the cold wall time against the goal
(1,000 candidates x 5 tips x 3 objects in under 10 min on 2 cores), the time per candidate closing and the
share of candidates each tip keeps.

    python bench/grasps.py [--candidates 1000] [--workers 2]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

GOAL_S = 600.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--candidates", type=int, default=1000, help="candidates per object (default 1000)")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from eval.api import make_grid
    from eval.exec import Executor
    from eval.experiment.jobs import warm_job
    from eval.experiment.worker import grid_state, job_config
    from eval.sim.grasp_cache import cell_lines, chunks

    with tempfile.TemporaryDirectory() as tmp:
        grid = make_grid(cache_candidates=a.candidates, cache_dir=str(Path(tmp) / "grasps"))
        cfg = job_config(grid)
        jobs = [
            (cfg, s.name, o.name, c)
            for s in grid.fingertips
            for o in grid.objects
            for c in range(len(chunks(a.candidates)))
        ]
        recs: list[dict] = []
        t0 = time.perf_counter()
        with Executor("process", a.workers) as pool:
            pool.run(warm_job, jobs, recs.append)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        state = grid_state(cfg)
        kept = {
            (s.name, o.name): state.cells.grasp_set(s.name, o.name).kept_fraction
            for s in grid.fingertips
            for o in grid.objects
        }
        warm = time.perf_counter() - t0
    n = a.candidates * len(grid.fingertips) * len(grid.objects)
    full = cold * 15000 / n
    print(
        f"cold: {n} candidate closings ({a.candidates} x {len(grid.fingertips)} tips x {len(grid.objects)} objects) "
        f"on {a.workers} processes in {cold:.0f} s = {1e3 * cold * a.workers / n:.0f} ms per closing per core"
    )
    print(
        f"  -> 1000 x 5 x 3 = {full:.0f} s (goal <= {GOAL_S:.0f} s: ratio {full / GOAL_S:.2f}, "
        f"{'OK' if full <= GOAL_S else 'MISSED'})"
    )
    print(f"warm: all {len(kept)} sets read back in {warm:.1f} s")
    for line in cell_lines(recs):
        print("  " + line)


if __name__ == "__main__":
    main()

"""Benchmark of ``tipcast perturb``: the issue's grid (5 preset tips x can x palm tilts 0/90/180 x 10 start grasps,
every default test and direction: 17 ramps, 18 impulses, 4 random-push episodes per start) on 2 worker processes.

Prints the wall time of the grasp-cache phase and of the tests, each and together as a ratio against the goal
(the whole grid in under 10 min on 2 cores), the simulated seconds per wall second, and the machine's load. By
default the grasp caches are the user's (warm after a first run); ``--cold`` builds them in a fresh folder.

    python bench/perturb.py [--cold] [--workers 2] [--grasps 10] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

GOAL_S = 600.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="build the grasp caches in a fresh folder")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--grasps", type=int, default=10)
    ap.add_argument("--out", default=None, help="keep the run (journal and report) in this folder")
    a = ap.parse_args()
    from eval.perturb.driver import run_perturb
    from eval.perturb.journal import read_perturb
    from eval.perturb.options import make_perturb_grid

    with tempfile.TemporaryDirectory() as tmp:
        cache = str(Path(tmp) / "grasps") if a.cold else None
        out = Path(a.out) if a.out else Path(tmp) / "run"
        pg = make_perturb_grid(grasps=a.grasps, cache_dir=cache)
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        run = run_perturb(pg, out, workers=a.workers, resume=True)
        wall = time.perf_counter() - t0
        recs = read_perturb(out)[1]
        sim = sum((r["summary"].get("duration_s") or 0.0) for r in recs)
        sim += sum(pg.tests.impulse.observe_s + 0.05 for r in recs if r["test"] == "impulse")
        caches, tests = run.phases.get("caches", 0.0), run.phases.get("tests", 0.0)
        print(f"grid: 5 tips x can x 3 tilts x {a.grasps} grasps, {len(pg.starts())} starts, {len(recs)} records")
        print(f"grasp caches ({'cold' if a.cold else 'as found'}): {caches:.0f} s = {caches / GOAL_S:.2f} of the goal")
        print(
            f"tests: {tests:.0f} s = {tests / GOAL_S:.2f} of the goal ({sim / max(tests, 1e-9):.1f} simulated s per s)"
        )
        print(
            f"total: {wall:.0f} s = {wall / GOAL_S:.2f} of the {GOAL_S:.0f} s goal "
            f"({'met' if wall <= GOAL_S else 'not met'})"
        )
        print(f"load average at start / end: {load0:.1f} / {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()

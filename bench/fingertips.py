"""Median build time per preset fingertip, as a ratio to the 50 ms goal (run: python bench/fingertips.py)."""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fingertips as ft  # noqa: E402
from fingertips import solid  # noqa: E402

GOAL_S = 0.050


def main(repeats: int = 15) -> None:
    print(f"{'preset':>8} {'median ms':>10} {'ratio to 50 ms goal':>20}")
    for name in ft.PRESET_NAMES:
        spec = ft.preset(name)
        times = []
        for _ in range(repeats):
            solid.build.cache_clear()
            t = time.perf_counter()
            sol = solid.build(spec)
            sol.outer.num_tri()  # force manifold3d's lazy evaluation
            if sol.skin is not None:
                sol.skin.num_tri(), sol.core.num_tri()
            times.append(time.perf_counter() - t)
        med = statistics.median(times)
        print(f"{name:>8} {med * 1e3:10.1f} {med / GOAL_S:20.2f}")


if __name__ == "__main__":
    main()

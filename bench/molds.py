"""Benchmark: time to build one full, checked mold set (fingertip included), against a 1 s goal.

Each round clears every cache (fingertip build, base plate, mold set) and times ft.build +
build_mold + run_checks for one design; the figure printed is the median as a ratio to the goal.
Writing the files (STL, fabrication.md, mold.json, exploded PNG) is timed separately.

    python bench/molds.py [--rounds N] [--preset NAME]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fingertips as ft  # noqa: E402
import molds  # noqa: E402
from molds.assembly import build_base  # noqa: E402

GOAL_S = 1.0


def one_round(spec: ft.FingertipSpec) -> dict[str, float]:
    ft.build.cache_clear()
    build_base.cache_clear()
    molds.make_mold.cache_clear()
    t0 = time.perf_counter()
    ft.build(spec).outer.num_tri()
    t1 = time.perf_counter()
    ms = molds.build_mold(spec)
    for part in ms.parts.values():
        part.num_tri()
    t2 = time.perf_counter()
    molds.run_checks(ms)
    t3 = time.perf_counter()
    return {"fingertip": t1 - t0, "mold": t2 - t1, "checks": t3 - t2, "total": t3 - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--preset", default="sphere", choices=ft.CAST_PRESETS)
    args = ap.parse_args()
    spec = ft.preset(args.preset)
    one_round(spec)  # warm-up (imports, allocator)
    rounds = [one_round(spec) for _ in range(args.rounds)]
    med = {k: statistics.median(r[k] for r in rounds) for k in rounds[0]}
    print(f"mold set '{args.preset}', median of {args.rounds} rounds (caches cleared each round):")
    for k in ("fingertip", "mold", "checks"):
        print(f"  {k:>9}: {med[k] * 1e3:7.1f} ms")
    print(
        f"  {'total':>9}: {med['total'] * 1e3:7.1f} ms  -> {med['total'] / GOAL_S:.2f} x the {GOAL_S:g} s goal "
        f"({'met' if med['total'] <= GOAL_S else 'NOT met'})"
    )
    with tempfile.TemporaryDirectory() as tmp:
        ms = molds.make_mold(spec)
        t = time.perf_counter()
        molds.write_mold(ms, Path(tmp) / spec.name)
        w = time.perf_counter() - t
    print(f"  writing the files (4 STL, PNG, md, json): {w * 1e3:.0f} ms ({w / GOAL_S:.2f} x the goal, not part of it)")


if __name__ == "__main__":
    main()

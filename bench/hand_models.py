"""Benchmark: cold vs cached build time of the five preset hand variants (goal: cached <= 2 s total).

Each build runs in a fresh process (so in-process caches do not help) and times only the
``write_variants`` call. Cold = empty CoACD cache; cached = the same cache on a second run.
Also times CoACD on a concave tip (default settings) cold vs cached. Prints ratios to the goals.

    python bench/hand_models.py [--base PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
GOAL_CACHED_S = 2.0

_CHILD = r"""
import json, sys, time
import fingertips as ft
from hand_models.variant import write_variants
from hand_models.decompose import decompose, CoacdParams
from hand_models.tips import outer_mesh
base, out, what = sys.argv[1], sys.argv[2], sys.argv[3]
t = time.perf_counter()
if what == "variants":
    write_variants(ft.all_presets(), out, base=base)
else:
    decompose(outer_mesh(ft.custom(-20.0, 0.0, name="concave")), CoacdParams())
print(json.dumps({"seconds": time.perf_counter() - t}))
"""


def _run(cache: str, out: str, base: str, what: str) -> float:
    env = dict(os.environ, TIPCAST_CACHE=cache, PYTHONPATH=str(REPO))
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, base, out, what],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd=str(REPO),
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])["seconds"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="builtin", help="base hand (builtin or a path to an MJCF/URDF)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="tipcast_bench_") as tmp:
        cache = str(Path(tmp) / "cache")
        cold = _run(cache, str(Path(tmp) / "cold"), args.base, "variants")
        cached = _run(cache, str(Path(tmp) / "cached"), args.base, "variants")
        c_cold = _run(cache, "-", args.base, "coacd")
        c_cached = _run(cache, "-", args.base, "coacd")
    print(f"five preset variants (base {args.base}), goal cached <= {GOAL_CACHED_S:g} s total")
    print(f"  cold   {cold:7.2f} s  = {cold / GOAL_CACHED_S:5.2f} x goal")
    print(
        f"  cached {cached:7.2f} s  = {cached / GOAL_CACHED_S:5.2f} x goal  "
        f"({'meets' if cached <= GOAL_CACHED_S else 'misses'} the goal;"
        f" speed-up {cold / cached:.1f}x)"
    )
    print(
        f"CoACD, concave tip (kx -20 1/m), default settings: cold {c_cold:.2f} s, cached {c_cached:.3f} s"
        f" = {c_cached / c_cold:.4f} x cold"
    )


if __name__ == "__main__":
    main()

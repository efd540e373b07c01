"""Benchmark of ``tipcast sweep`` (issue 13). Prints figures as ratios against their goals.

1. Cold: a 5 x 5 grid (kx, ky from -10 to 50 1/m) x cylinder x palm tilts 0, 90, 180 x 4 episodes (35 s cap),
   empty caches (a fresh ``TIPCAST_CACHE``), 2 workers: total wall vs 600 s, and the time split by stage
   (geometry, molds, CoACD: their summed in-worker times share the wall of the stage-1-3 phase; grasp caches;
   episodes) as fractions of the total.
2. The same episodes run by ``tipcast eval``'s machinery (one grid of every feasible point, warm caches): the
   sweep's episode phase vs this one (goal: within 10 %).
3. Warm re-run: ``tipcast sweep ... --resume`` on the finished sweep, as a user runs it (a fresh process; all
   caches hit, journals complete): wall vs 5 s.
4. Ray: the sweep's episodes again on a local 2-worker Ray runtime (warm caches, fresh OUT): episode phase vs
   the process executor's (goal: within 10 %).

Each phase runs in its own process. ``--points N`` (per axis), ``--episodes``, ``--cap-s`` and ``--skip-ray``
shrink it; the figures then say so.

    python bench/sweep.py [--points 5] [--episodes 4] [--cap-s 35] [--workers 2] [--skip-ray]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _spec(a: dict):
    from eval.sweep import make_sweep

    rng = f"-10:50:{a['points']}"
    return make_sweep(
        kx=rng,
        ky=rng,
        objects="cylinder",
        tilts="0,90,180",
        episodes=a["episodes"],
        cap_s=a["cap_s"],
        cache_candidates=a["candidates"],
    )


def phase_sweep(a: dict) -> dict:
    """Run the sweep (cold or Ray) into a['out']; returns its phase walls and stage times."""
    from eval.sweep import run_sweep

    spec = _spec(a)
    t0 = time.perf_counter()
    run = run_sweep(spec, a["out"], workers=a["workers"], executor=a.get("executor", "process"))
    t_run = time.perf_counter() - t0
    from eval.sweep import finish

    t1 = time.perf_counter()
    finish(spec, run)
    return {
        "total": time.perf_counter() - t0,
        "run": t_run,
        "finish": time.perf_counter() - t1,
        "walls": run.walls,
        "stage_times": run.stage_times,
        "n_run": run.n_run,
        "feasible": [r["name"] for r in run.records if r["feasible"]],
        "infeasible": {r["name"]: f"{r['stage']}: {r['reason']}" for r in run.records if not r["feasible"]},
    }


def phase_eval(a: dict) -> dict:
    """The sweep's feasible points as one ``tipcast eval`` grid (warm caches): its phase walls."""
    from eval.api import make_grid
    from eval.experiment.driver import run_grid

    walls = {}
    grid = make_grid(
        fingertips=",".join(a["pairs"]),
        objects="cylinder",
        tilts="0,90,180",
        episodes=a["episodes"],
        cap_s=a["cap_s"],
        cache_candidates=a["candidates"],
    )
    t0 = time.perf_counter()
    run = run_grid(grid, a["out"], workers=a["workers"], on_phase=lambda k, v: walls.__setitem__(k, v))
    return {"total": time.perf_counter() - t0, "walls": walls, "n_run": run.n_run}


def _child(phase: str, args: dict, env: dict) -> dict:
    proc = subprocess.run(
        [sys.executable, __file__, "--phase", phase, json.dumps(args)], env=env, capture_output=True, text=True
    )
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr[-3000:])
        raise SystemExit(f"phase {phase} failed")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--cap-s", type=float, default=35.0)
    ap.add_argument("--candidates", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-ray", action="store_true")
    ap.add_argument("--phase", default=None, help=argparse.SUPPRESS)
    ap.add_argument("args", nargs="?", help=argparse.SUPPRESS)
    ns = ap.parse_args()
    if ns.phase:
        fn = {"sweep": phase_sweep, "eval": phase_eval}[ns.phase]
        print(json.dumps(fn(json.loads(ns.args))))
        return
    tmp = Path(tempfile.mkdtemp(prefix="tipcast-bench-sweep-"))
    env = {**os.environ, "TIPCAST_CACHE": str(tmp / "cache"), "PYTHONPATH": str(ROOT)}
    base = {
        "points": ns.points,
        "episodes": ns.episodes,
        "cap_s": ns.cap_s,
        "candidates": ns.candidates,
        "workers": ns.workers,
    }
    size = (
        f"{ns.points} x {ns.points} grid (kx, ky -10..50 1/m) x cylinder x tilts 0, 90, 180 x {ns.episodes} "
        f"episodes, cap {ns.cap_s:g} s, {ns.candidates} grasp candidates, {ns.workers} workers, cold caches"
    )
    print(
        f"bench/sweep.py: {size}; os.cpu_count() = {os.cpu_count()}; load average {os.getloadavg()[0]:.2f}", flush=True
    )

    # 1. cold sweep
    cold = _child("sweep", {**base, "out": str(tmp / "cold")}, env)
    w, st = cold["walls"], cold["stage_times"]
    prep_sum = sum(st.values()) or 1.0
    split = {k: w["prepare"] * v / prep_sum for k, v in st.items()}
    split.update({"grasp caches": w["caches"], "episodes": w["episodes"]})
    other = cold["total"] - sum(split.values())
    split["report + best + overhead"] = max(0.0, other)
    print(
        f"1. cold sweep: {cold['total']:.1f} s total (goal <= 600 s: ratio {cold['total'] / 600:.2f}); "
        f"{len(cold['feasible'])} feasible, {len(cold['infeasible'])} infeasible points; {cold['n_run']} episodes",
        flush=True,
    )
    for k, v in split.items():
        print(f"   {k:>26}: {v:7.1f} s  fraction {v / cold['total']:.3f}")
    for k, v in cold["infeasible"].items():
        print(f"   infeasible {k}: {v[:110]}")

    # 2. the same episodes by tipcast eval
    pairs = [n.replace("kx", "").replace("_ky", ":") for n in cold["feasible"]]
    ev = _child("eval", {**base, "out": str(tmp / "eval"), "pairs": pairs}, env)
    ratio = w["episodes"] / ev["walls"]["episodes"] if ev["walls"].get("episodes") else float("nan")
    print(
        f"2. episode phase: sweep {w['episodes']:.1f} s vs tipcast eval {ev['walls']['episodes']:.1f} s on the "
        f"same {ev['n_run']} episodes: ratio {ratio:.3f} (goal 0.90..1.10)",
        flush=True,
    )

    # 3. warm re-run as a user runs it
    rng = f"-10:50:{ns.points}"
    cmd = [
        sys.executable,
        "-m",
        "cli",
        "sweep",
        "--kx",
        rng,
        "--ky",
        rng,
        "--objects",
        "cylinder",
        "--tilts",
        "0,90,180",
        "--episodes",
        str(ns.episodes),
        "--cap-s",
        f"{ns.cap_s:g}",
        "--cache-candidates",
        str(ns.candidates),
        "--workers",
        str(ns.workers),
        "--out",
        str(tmp / "cold"),
        "--resume",
    ]
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=ROOT, check=True, capture_output=True)
    warm = time.perf_counter() - t0
    print(
        f"3. warm re-run (tipcast sweep --resume, complete journals, all caches hit): {warm:.2f} s "
        f"(goal < 5 s: ratio {warm / 5:.2f})",
        flush=True,
    )

    # 4. Ray
    if not ns.skip_ray:
        ray = _child("sweep", {**base, "out": str(tmp / "ray"), "executor": "ray"}, env)
        r = ray["walls"]["episodes"] / w["episodes"]
        print(
            f"4. Ray 2-worker local runtime: episode phase {ray['walls']['episodes']:.1f} s vs process "
            f"{w['episodes']:.1f} s: ratio {r:.3f} (goal 0.90..1.10); grasp caches {ray['walls']['caches']:.1f} s "
            f"(warm)",
            flush=True,
        )
    print(f"(scratch folder: {tmp})")


if __name__ == "__main__":
    main()

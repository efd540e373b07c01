"""Benchmark of the flex skin's contact-level press (``tipcast analyze --sim --skin flex``) against the rigid one.

For each fingertip x object: the wall time of the flex press and of the rigid press (the same load sequence:
0.5, 1, 2 N, each ramped 0.1 s and held 0.25 s at a 1 ms step), their ratio, the flex model's size (vertices,
dofs) and steps per second, against the goal (the probe per tip x object in under a minute on 2 cores). Prints
the machine's load average: on a shared machine the times are upper bounds.

    python bench/flex.py [--tips aligned,orth] [--objects cylinder,sphere]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

GOAL_S = 60.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tips", default="aligned")
    ap.add_argument("--objects", default="cylinder,sphere")
    a = ap.parse_args()
    import mujoco

    import fingertips as ft
    from eval.sim import flex_probe

    radius = {"cylinder": 0.028, "sphere": 0.025}
    print(f"mujoco {mujoco.__version__}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start")
    print("| tip | object | vertices | nv | flex s | rigid s | flex / rigid | flex steps/s | under 60 s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in a.tips.split(","):
        tip = ft.preset(name)
        for obj in a.objects.split(","):
            fx = flex_probe.press(tip, obj, radius[obj], "flex")
            rg = flex_probe.press(tip, obj, radius[obj], "rigid")
            total = fx["seconds"] + rg["seconds"]
            print(
                f"| {name} | {obj} | {fx['vertices']} | {fx['nv']} | {fx['seconds']:.1f} | {rg['seconds']:.2f} | "
                f"{fx['seconds'] / rg['seconds']:.0f} | {fx['steps'] / fx['seconds']:.0f} | "
                f"{'yes' if total < GOAL_S else 'no'} |",
                flush=True,
            )
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()

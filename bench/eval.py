"""Benchmarks of the evaluation harness (stage 4). Prints figures as ratios against their goals.

1. Harness physics throughput vs a bare ``mj_step(m, d, 25)`` loop on the same model (goal >= 0.9): the bare
   loop replays the harness episode's joint targets from the same state (same physics work; the harness time
   includes the policy, observation building, checks, contact recording and post-processing; the settle, pure
   physics in both, is left out of both). The two alternate in slices of 10 control steps, which cancels a
   shared machine's speed drift; medians of 5 episodes.
   Also the cost of the contact-landing bookkeeping: the same episodes with it switched off (goal <= 5 %).
2. Scaling from 1 to 2 worker processes (episodes/s ratio, goal >= 1.8x).
3. Wall time of the full grid 5 fingertips x 3 objects x 4 tilts x 10 episodes at 35 s on 2 processes
   (goal <= 300 s). ``--grid-episodes N`` runs N episodes per cell instead (and extrapolates to 10).

    python bench/eval.py [--policy builtin] [--grid-episodes 10] [--skip-grid]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402


def _scene_and_grasp(tip="stock", obj="cylinder", tilt=0.0):
    from eval.sim.canonical import canonical_grasp
    from eval.sim.objects import PRESET_OBJECTS
    from eval.sim.scene import Scene

    scene = Scene.create(tip, PRESET_OBJECTS[obj], tilt)
    return scene, canonical_grasp(scene)


def throughput(policy_ref: str, cap_s: float = 35.0, repeats: int = 5, chunk: int = 10) -> tuple[float, float]:
    """(bare steps/s, harness steps/s), medians over ``repeats`` episodes. The harness runs the episode loop of
    :func:`eval.sim.runner.run_episode` (policy, observations, checks, contact recording) and its post-processing;
    the bare loop repeats exactly its joint targets from the same state after the settle with
    ``mj_step(m, d, 25)`` per control step (same physics; the settle, pure physics in both, is left out of
    both). The two alternate in slices of ``chunk`` control steps, so a shared machine's speed drift slows
    both alike."""
    from eval.policies import load_policy
    from eval.sim.runner import Episode, EpisodeSpec, muted_warnings

    scene, grasp = _scene_and_grasp()
    policy = load_policy(policy_ref)
    m = scene.model
    spec = EpisodeSpec(cap_s=cap_s)
    nsub = scene.physics.substeps
    rates = []
    for _ in range(repeats):
        with muted_warnings():
            ep = Episode(scene, policy.spec, grasp, 0, spec)
            policy.reset(ep.policy_seed, ep.policy_grasp)
            d, d2 = ep.data, mujoco.MjData(m)
            d2.qpos[:], d2.qvel[:], d2.qacc_warmstart[:], d2.ctrl[:], d2.time = (
                d.qpos,
                d.qvel,
                d.qacc_warmstart,
                d.ctrl,
                d.time,
            )
            mujoco.mj_forward(m, d2)
            t_h = t_b = 0.0
            n = 0
            while not ep.done:
                ctrl = []
                t0 = time.perf_counter()
                for _ in range(chunk):
                    ep.step(policy.act(ep.obs))
                    ctrl.append(d.ctrl.copy())
                    if ep.done:
                        break
                t_h += time.perf_counter() - t0
                t0 = time.perf_counter()
                for c in ctrl:
                    d2.ctrl[:] = c
                    mujoco.mj_step(m, d2, nsub)
                t_b += time.perf_counter() - t0
                n += len(ctrl)
            t0 = time.perf_counter()
            ep.result()
            t_h += time.perf_counter() - t0
        if not np.array_equal(d2.qpos, d.qpos):
            print("   note: the replay diverged from the episode", flush=True)
        rates.append((n * nsub / t_b, n * nsub / t_h))
    return float(np.median([b for b, _ in rates])), float(np.median([h for _, h in rates]))


def landing_cost(policy_ref: str, cap_s: float = 35.0, repeats: int = 5) -> tuple[float, float]:
    """(episode wall with contact landing, without it), best of ``repeats`` (s): the runner with its landing
    post-processing switched off for the second figure (the raw contacts are recorded either way: the
    in-contact masks, mean contact points and grasp quality are computed from them)."""
    from eval.policies import load_policy
    from eval.sim import runner
    from eval.sim.runner import EpisodeSpec, run_episode

    scene, grasp = _scene_and_grasp()
    policy = load_policy(policy_ref)
    spec = EpisodeSpec(cap_s=cap_s)

    def best() -> float:
        out = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            run_episode(scene, policy, grasp, seed=0, spec=spec)
            out = min(out, time.perf_counter() - t0)
        return out

    with_landing = best()
    land = runner.Episode._landing
    # without landing: the same raw contact recording (the in-contact masks and mean points need it anyway),
    # none of the per-contact tip-frame transforms and region classification
    runner.Episode._landing = lambda self, *args: {}
    try:
        without = best()
    finally:
        runner.Episode._landing = land
    return with_landing, without


def _worker(args):
    policy_ref, n_eps, cap_s, start_at = args
    from eval.policies import load_policy
    from eval.sim.runner import EpisodeSpec, run_episode

    scene, grasp = _scene_and_grasp()
    policy = load_policy(policy_ref)
    spec = EpisodeSpec(cap_s=cap_s)
    run_episode(scene, policy, grasp, seed=99, spec=EpisodeSpec(cap_s=0.5))  # warm
    while time.time() < start_at:
        time.sleep(0.001)
    steps = 0
    for i in range(n_eps):
        r = run_episode(scene, policy, grasp, seed=i, spec=spec)
        steps += (len(r.t) - 1) * scene.physics.substeps
    return steps, time.time()


def _bare_worker(args):
    seconds, start_at = args
    scene, grasp = _scene_and_grasp()
    import numpy as np

    m, d = scene.model, mujoco.MjData(scene.model)
    scene.set_state(d, np.asarray(grasp.q), np.asarray(grasp.obj_pos), np.asarray(grasp.obj_quat))  # object held
    while time.time() < start_at:
        time.sleep(0.001)
    steps, t_end = 0, start_at + seconds
    while time.time() < t_end:
        mujoco.mj_step(m, d, 25)
        steps += 25
    return steps, time.time()


def bare_scaling(seconds: float = 10.0) -> tuple[float, float]:
    """The machine's own ceiling: (steps/s of a bare mj_step loop in 1 process, in 2 processes together)."""
    ctx = mp.get_context("spawn")
    rates = []
    for k in (1, 2):
        with ctx.Pool(k) as pool:
            start = time.time() + 6.0
            res = pool.map(_bare_worker, [(seconds, start)] * k)
        rates.append(sum(s for s, _ in res) / (max(t for _, t in res) - start))
    return rates[0], rates[1]


def scaling(policy_ref: str, n_eps: int = 6, cap_s: float = 10.0) -> tuple[float, float]:
    """(steps/s with 1 process, with 2 processes), each process running ``n_eps`` episodes, started together."""
    ctx = mp.get_context("spawn")
    rates = []
    for k in (1, 2):
        with ctx.Pool(k) as pool:
            start = time.time() + 8.0  # time for the workers to import and build their scenes
            res = pool.map(_worker, [(policy_ref, n_eps, cap_s, start)] * k)
        rates.append(sum(s for s, _ in res) / (max(t for _, t in res) - start))
    return rates[0], rates[1]


def full_grid(policy_ref: str, episodes: int, bare_rate: float) -> dict:
    """The full grid end to end on 2 processes, cold (fresh grasp caches, built first) and warm (the same grid
    again into another folder: caches read from disk). Its physics floor: the bare ``mj_step`` time of the same
    physics steps (every episode's settle plus its control steps, from the journal) at ``bare_rate`` steps/s on
    one core, divided by the 2 workers."""
    from eval.api import make_grid
    from eval.experiment.driver import run_grid
    from eval.experiment.journal import read_journal

    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        grid = make_grid(episodes=episodes, policy=policy_ref, cache_dir=str(Path(tmp) / "cache"))
        for phase in ("cold", "warm"):
            walls: dict = {}
            t0 = time.perf_counter()
            run = run_grid(grid, Path(tmp) / phase, workers=2, on_phase=lambda n, s, w=walls: w.__setitem__(n, s))
            out[phase] = {"wall": time.perf_counter() - t0, **walls, "n": run.n_run}
        _, eps = read_journal(Path(tmp) / "warm")
        dt = grid.physics.timestep
        steps = sum(
            (e["summary"]["duration"] + grid.episode.settle_s) / dt
            for e in eps
            if e["summary"]["termination"] not in ("skipped", "no_grasp")
        )
    out["floor"] = steps / bare_rate / 2
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="builtin", help="policy reference (builtin, hold, file)")
    ap.add_argument("--grid-episodes", type=int, default=10, help="episodes per grid cell (10 = the full grid)")
    ap.add_argument("--skip-grid", action="store_true", help="skip the full-grid timing")
    a = ap.parse_args()
    bare, harness = throughput(a.policy)
    print(
        f"throughput: bare mj_step {bare:,.0f} steps/s, harness {harness:,.0f} steps/s -> ratio "
        f"{harness / bare:.3f} (goal >= 0.9: {'OK' if harness / bare >= 0.9 else 'MISSED'})"
    )
    w, wo = landing_cost(a.policy)
    print(
        f"landing bookkeeping: episode {w:.3f} s with, {wo:.3f} s without -> +{100 * (w / wo - 1):.1f} % "
        f"(goal <= 5 %: {'OK' if w / wo - 1 <= 0.05 else 'MISSED'})"
    )
    r1, r2 = scaling(a.policy)
    b1, b2 = bare_scaling()
    print(
        f"scaling: 1 process {r1:,.0f} steps/s, 2 processes {r2:,.0f} steps/s -> {r2 / r1:.2f}x "
        f"(goal >= 1.8x: {'OK' if r2 / r1 >= 1.8 else 'MISSED'}); this machine's ceiling, a bare mj_step loop "
        f"in 1 vs 2 processes: {b2 / b1:.2f}x -> harness reaches {(r2 / r1) / (b2 / b1):.2f} of it"
    )
    if not a.skip_grid:
        g = full_grid(a.policy, a.grid_episodes, bare)
        cold, warm, floor = g["cold"], g["warm"], g["floor"]
        print(
            f"grid cold: {cold['n']} episodes (5 x 3 x 4 x {a.grid_episodes}, 35 s cap) on 2 processes in "
            f"{cold['wall']:.0f} s (grasp caches {cold.get('caches', 0):.0f} s, "
            f"episodes {cold.get('episodes', 0):.0f} s)"
        )
        print(
            f"grid warm: {warm['wall']:.0f} s (caches read in {warm.get('caches', 0):.1f} s); physics floor (bare "
            f"mj_step of the same steps / 2 workers) {floor:.0f} s -> floor / wall = {floor / warm['wall']:.2f} warm "
            f"(goal >= 0.8: {'OK' if floor / warm['wall'] >= 0.8 else 'MISSED'}), {floor / cold['wall']:.2f} cold"
        )


if __name__ == "__main__":
    main()

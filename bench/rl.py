"""Benchmarks of the RL environment and trainer (issue #14). Prints each figure as a ratio against its goal.

1. Environment steps/s vs the bare physics-plus-PD loop on the same scene (goal >= 0.85x): one episode of
   the environment (residual on the built-in gait, zero residual, pushes and randomisation on; line 1c: the
   plain environment, no residual, uniform random actions in [-1, 1], drawn before the episode; line 1d: the
   plain environment holding still, zero actions: the cheapest physics, so the hardest case) is recorded;
   the bare loop replays its joint targets and push forces from the same initial state with
   ``mj_step(m, d, 25)`` per control step, so both do the same physics; the environment's time includes the
   action mapping, the base gait, the episode loop's checks and recording, the reward and the observations.
   The two alternate in slices of 10 control steps (0.5 s simulated, about 60 ms of wall time), which cancels
   the speed drift of a shared machine; each repeat is one episode; the median ratio of ``--repeats``. The
   line also gives the env's own ``mj_step`` time over the replay's: the env's Python must not slow the
   physics that follows it (1.00 = it does not).
   1b. The same in a child process whose numpy and OpenBLAS load without their AVX-512 kernels (on a CPU that has
   AVX-512): 512-bit instructions lower an Intel core's clock for a while afterwards, so numpy arithmetic in the
   step could slow the ``mj_step`` that follows; 1b measures what switching the kernels off would gain (the step
   is plain numpy; the bit-exact float emulation that once avoided those kernels was removed, #23).
2. 2 worker processes vs 1 (goal >= 1.7x): :class:`eval.rl.vec.ProcBatchEnv` with ``--envs-per-worker``
   environments per worker, random actions, env steps/s; the two run alternately in slices (medians). Beside
   it the machine's own ceiling: bare ``mj_step`` loops in 2 processes vs 1, measured the same way.
3. PPO update share of the training wall time at the default settings (goal <= 20 %): a short
   ``eval.rl.train`` run (``--train-steps`` env steps) into a temporary folder; update time / wall time of the
   iterations (set-up and export excluded), with and without the first update (JAX compiles it).

    python bench/rl.py [--repeats 5] [--seconds 8] [--envs-per-worker 8] [--train-steps 4096] [--skip-train]
                       [--env-only]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402


def env_vs_bare(
    repeats: int = 3, steps: int = 400, chunk: int = 10, residual: str | None = "builtin", random_actions: bool = False
) -> list[tuple[float, float, float]]:
    """[(bare control steps/s, environment steps/s, the env's mj_step time / the replay's)] per repeat (one
    episode each; see the module doc). The environment and its replay run in alternating slices of ``chunk``
    control steps (the environment first, then the bare loop repeats exactly those steps on its own MjData), so
    a machine whose speed drifts over seconds slows both alike; compare the ratios, not the absolute rates. The
    third figure times the environment's own ``mj_step`` calls: above 1 the env's Python slows the physics that
    follows it (the AVX-512 clock drop of docs/rl.md, "Speed"), not only adds its own time."""
    from eval.rl.env import RotationEnv
    from eval.rl.settings import EnvSettings
    from eval.sim.runner import muted_warnings

    env = RotationEnv(EnvSettings(residual=residual, cap_s=steps / 20.0))
    env.mute = False  # muted around the whole loop, as eval.rl.vec.BatchEnv does
    sc, m = env.scene, env.scene.model
    nsub = sc.physics.substeps
    pairs = []
    rng = np.random.default_rng(0)
    step = mujoco.mj_step
    phys = [0.0]

    def timed_step(m_, d_, n_=1):  # the env's mj_step calls (eval.sim.runner calls mujoco.mj_step)
        t = time.perf_counter()
        step(m_, d_, n_)
        phys[0] += time.perf_counter() - t

    for r in range(repeats):
        # the episode's actions drawn up front: the random draw is the bench's work, not the environment's (and
        # numpy's vectorised arithmetic in it would slow the next mj_step, see the AVX-512 note in docs/rl.md)
        actions = rng.uniform(-1.0, 1.0, (steps + 1, 16)) if random_actions else np.zeros((steps + 1, 16))
        env.reset(seed=r)
        d = env.data
        d2 = mujoco.MjData(m)
        d2.qpos[:], d2.qvel[:], d2.qacc_warmstart[:], d2.ctrl[:], d2.time = (
            d.qpos,
            d.qvel,
            d.qacc_warmstart,
            d.ctrl,
            d.time,
        )
        mujoco.mj_forward(m, d2)
        n, t_env, t_bare, done = 0, 0.0, 0.0, False
        phys[0] = 0.0
        with muted_warnings():
            while not done:
                ctrl, force = [], []
                mujoco.mj_step = timed_step
                try:
                    t0 = time.perf_counter()
                    for _ in range(chunk):
                        _, _, te, tr, _ = env.step(actions[n + len(ctrl)])
                        ctrl.append(d.ctrl.copy())
                        force.append(d.xfrc_applied[sc.obj_body].copy())
                        if te or tr:
                            done = True
                            break
                    t_env += time.perf_counter() - t0
                finally:
                    mujoco.mj_step = step
                t0 = time.perf_counter()
                for c, f in zip(ctrl, force):
                    d2.ctrl[:] = c
                    d2.xfrc_applied[sc.obj_body] = f
                    step(m, d2, nsub)
                t_bare += time.perf_counter() - t0
                n += len(ctrl)
        if not np.array_equal(d2.qpos, d.qpos):
            print(f"   note: repeat {r}: the replay diverged from the episode", flush=True)
        pairs.append((n / t_bare, n / t_env, phys[0] / t_bare))
    return pairs


def avx2_env() -> dict | None:
    """The environment variables that keep numpy's and OpenBLAS's kernels off AVX-512 (numpy's AVX-512 dispatch
    targets disabled, OpenBLAS's Haswell = AVX2 kernels), or None where the CPU has no AVX-512 (or no AVX2)."""
    try:
        from numpy._core import _multiarray_umath as mu
    except ImportError:  # numpy < 2
        from numpy.core import _multiarray_umath as mu
    feats = mu.__cpu_features__
    if not (feats.get("AVX512F") and feats.get("AVX2")):
        return None
    off = [n for n in mu.__cpu_dispatch__ if "AVX512" in n or n == "X86_V4"]
    return {"NPY_DISABLE_CPU_FEATURES": " ".join(off), "OPENBLAS_CORETYPE": "Haswell"}


def env_line(pairs) -> str:
    ratios = sorted(e / b for b, e, _ in pairs)
    bare, env = np.median([b for b, _, _ in pairs]), np.median([e for _, e, _ in pairs])
    slow = np.median([p for _, _, p in pairs])
    return (
        f"env steps/s {env:.0f} vs bare physics+PD {bare:.0f} (medians); per-episode ratios "
        f"{', '.join(f'{r:.2f}' for r in ratios)}: median {np.median(ratios):.2f}x (goal >= 0.85x); "
        f"the env's mj_step takes {slow:.3f}x the replay's (median)"
    )


def workers_scaling(seconds: float = 8.0, per_worker: int = 8, rounds: int = 3) -> tuple[float, float]:
    """(env steps/s with 1 worker, with 2 workers), ``per_worker`` environments each, random actions; both
    vector envs run alternately for ``rounds`` slices of ``seconds / rounds`` (a load that changes over time
    then hits both), the rates are medians over the slices."""
    from eval.rl.env import training_grasps
    from eval.rl.settings import EnvSettings
    from eval.rl.vec import ProcBatchEnv

    settings = EnvSettings()
    grasps = training_grasps(settings)
    venvs = [ProcBatchEnv(settings, w, per_worker, grasps) for w in (1, 2)]
    rng = np.random.default_rng(0)
    rates: list[list[float]] = [[], []]
    try:
        for v in venvs:
            v.reset(seed=0)
            for _ in range(3):  # warm up
                v.step(rng.uniform(-1, 1, (v.num_envs, 16)))
        for _ in range(rounds):
            for i, v in enumerate(venvs):
                n, t0 = 0, time.perf_counter()
                while time.perf_counter() - t0 < seconds / rounds:
                    v.step(rng.uniform(-1, 1, (v.num_envs, 16)))
                    n += v.num_envs
                rates[i].append(n / (time.perf_counter() - t0))
    finally:
        for v in venvs:
            v.close()
    return float(np.median(rates[0])), float(np.median(rates[1]))


def _bare_slice(args) -> int:
    """Worker of :func:`bare_ceiling`: bare ``mj_step(m, d, 25)`` on the training scene, a held grasp, from
    ``start_at`` for ``seconds``; returns the control steps done."""
    seconds, start_at = args
    from eval.rl.env import RotationEnv
    from eval.rl.settings import EnvSettings

    env = RotationEnv(EnvSettings())
    env.reset(seed=0)
    m, d = env.scene.model, env.data
    while time.time() < start_at:
        time.sleep(0.001)
    n = 0
    while time.time() < start_at + seconds:
        mujoco.mj_step(m, d, 25)
        n += 1
    return n


def bare_ceiling(seconds: float = 8.0, rounds: int = 3) -> float:
    """This machine's own 1 -> 2 process ceiling: control steps/s of bare ``mj_step`` loops in 2 processes over
    1 (alternating slices of ``seconds / rounds``, medians), the limit figure 2 is read against."""
    import multiprocessing as mp

    rates: list[list[float]] = [[], []]
    with mp.get_context("spawn").Pool(2) as pool:
        pool.map(_bare_slice, [(0.1, 0.0)] * 2)  # warm the workers up
        for _ in range(rounds):
            for i, k in enumerate((1, 2)):
                sl = seconds / rounds
                start = time.time() + 1.0
                rates[i].append(sum(pool.map(_bare_slice, [(sl, start)] * k, chunksize=1)) / sl)
    return float(np.median(rates[1]) / np.median(rates[0]))


def update_share(steps: int = 8192) -> dict:
    """Run a short training at the default settings; returns its timing record."""
    from eval.rl.train import TrainConfig, read_curves, train

    with tempfile.TemporaryDirectory() as tmp:
        res = train(TrainConfig(steps=steps), Path(tmp) / "run")
        return {**res.timing, "rows": read_curves(Path(tmp) / "run" / "curves.csv")}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--envs-per-worker", type=int, default=8)
    ap.add_argument("--train-steps", type=int, default=4096)
    ap.add_argument("--skip-train", action="store_true")
    ap.add_argument("--env-only", action="store_true", help="figure 1 only (used for the AVX2-kernel child run)")
    args = ap.parse_args(argv)
    print(f"1. {env_line(env_vs_bare(args.repeats))}", flush=True)
    if args.env_only:
        return
    extra = avx2_env()
    if extra is None:
        print("1b. (no AVX-512 on this CPU: nothing to switch off)", flush=True)
    else:  # the same figure in a fresh process whose numpy and OpenBLAS load without their AVX-512 kernels
        out = subprocess.run(
            [sys.executable, __file__, "--env-only", "--repeats", str(args.repeats)],
            env={**os.environ, **extra},
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        line = out.strip().splitlines()[-1].split(". ", 1)[1]
        print(
            f"1b. numpy/OpenBLAS AVX-512 kernels off ({' '.join(f'{k}={v!r}' for k, v in extra.items())}): {line}",
            flush=True,
        )
    print(
        f"1c. plain environment (no residual), uniform random actions: "
        f"{env_line(env_vs_bare(args.repeats, residual=None, random_actions=True))}",
        flush=True,
    )
    print(
        f"1d. plain environment (no residual) holding still, zero actions: "
        f"{env_line(env_vs_bare(args.repeats, residual=None))}",
        flush=True,
    )
    one, two = workers_scaling(args.seconds, args.envs_per_worker)
    ceiling = bare_ceiling(args.seconds)
    print(
        f"2. {args.envs_per_worker} envs/worker: 1 worker {one:.0f} steps/s, 2 workers {two:.0f}: "
        f"{two / one:.2f}x (goal >= 1.7x); this machine's ceiling, bare mj_step loops in 2 processes vs 1: "
        f"{ceiling:.2f}x",
        flush=True,
    )
    if not args.skip_train:
        t = update_share(args.train_steps)
        rows = t["rows"]
        later = rows[1:] if len(rows) > 1 else rows
        share = sum(r["update_s"] for r in later) / sum(r["update_s"] + r["collect_s"] for r in later)
        print(
            f"3. PPO update {t['update_s']:.1f} s of {t['train_s']:.1f} s training wall time: "
            f"{100 * t['update_s'] / t['train_s']:.1f} % including the first update's JIT compile "
            f"({rows[0]['update_s']:.1f} s); {100 * share:.1f} % over updates 2..{len(rows)} (goal <= 20 %); "
            f"{t['env_steps_per_s']:.0f} env steps/s while collecting",
            flush=True,
        )


if __name__ == "__main__":
    main()

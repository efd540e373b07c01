"""Vectorised environments: several :class:`eval.rl.env.RotationEnv` per process, and worker processes of them.

- :class:`BatchEnv`: ``n`` environments stepped in turn in this process.
- :class:`ProcBatchEnv`: ``workers`` processes (spawned) each holding a :class:`BatchEnv` of ``n_per_worker``
  environments; one message per worker per step, so the pipe cost is shared by a worker's environments.

Both are :class:`gymnasium.vector.VectorEnv` with same-step autoreset: a finished environment is reset inside
``step``; the observation returned is the new episode's first one, ``infos["final_obs"]`` holds every
environment's observation before any reset (equal to the returned one where nothing ended; use it to bootstrap
truncated episodes), ``infos["episodes"]`` lists the episodes that ended (their ``info["episode"]`` plus
``env``, the environment index) and ``infos["terms"]`` the weighted reward terms (arrays over environments).
Environment i is seeded ``seed + i`` on the first reset.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ..errors import EvalError
from ..sim.runner import muted_warnings
from .env import RotationEnv, spaces
from .settings import EnvSettings

#: The reward-term keys reported per step (missing ones, e.g. on an unstable step, are 0).
TERM_KEYS = ("task", "gq", "vel", "pose", "tau", "work", "drop", "lambda", "gq_scale", "total")


def _stack(obs: list[dict]) -> dict:
    return {k: np.stack([o[k] for o in obs]) for k in obs[0]}


class BatchEnv(gymnasium.vector.VectorEnv):
    """``n`` RotationEnvs in this process (see the module doc). ``grasps`` are shared by all (default: each env
    reads the training grasp cache)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, settings: EnvSettings, n: int, grasps=None, max_angle_deg: float = 0.0):
        if not (1 <= n <= 1024):
            raise EvalError(f"environments per process = {n}; valid: 1..1024")
        if grasps is None:
            from .env import training_grasps

            grasps = training_grasps(settings)
        self.envs = [RotationEnv(settings, grasps, max_angle_deg) for _ in range(n)]
        for env in self.envs:
            env.mute = False  # muted once around the whole batch step
        self.num_envs = n
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, infos = [], []
        for i, env in enumerate(self.envs):
            o, info = env.reset(seed=None if seed is None else int(seed) + i)
            obs.append(o)
            infos.append(info)
        return _stack(obs), {"reset": infos}

    def step(self, actions):
        actions = np.asarray(actions, float).reshape(self.num_envs, 16)
        obs, final, rew = [], [], np.zeros(self.num_envs)
        term, trunc = np.zeros(self.num_envs, bool), np.zeros(self.num_envs, bool)
        terms = {k: np.zeros(self.num_envs) for k in TERM_KEYS}
        episodes = []
        with muted_warnings():
            for i, env in enumerate(self.envs):
                o, r, te, tr, info = env.step(actions[i])
                rew[i], term[i], trunc[i] = r, te, tr
                for k, v in info["terms"].items():
                    terms[k][i] = v
                final.append(o)
                if te or tr:
                    episodes.append({**info["episode"], "env": i})
                    o, _ = env.reset()
                obs.append(o)
        return _stack(obs), rew, term, trunc, {"final_obs": _stack(final), "episodes": episodes, "terms": terms}

    def set_max_angle(self, deg: float) -> None:
        for env in self.envs:
            env.set_max_angle(deg)

    def close_extras(self, **kwargs) -> None:
        for env in self.envs:
            env.close()


def _worker(conn, settings: EnvSettings, n: int, grasps, max_angle_deg: float) -> None:
    """Worker loop: one BatchEnv; commands (name, argument) over ``conn``; replies ("ok", value) or ("error", text)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver handles Ctrl-C and closes the workers
    try:
        env = BatchEnv(settings, n, grasps, max_angle_deg)
        conn.send(("ok", None))
    except Exception as exc:  # noqa: BLE001 - reported to the driver as one line
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    while True:
        try:
            cmd, arg = conn.recv()
        except EOFError:
            return
        try:
            if cmd == "step":
                conn.send(("ok", env.step(arg)))
            elif cmd == "reset":
                conn.send(("ok", env.reset(seed=arg)))
            elif cmd == "set_max_angle":
                env.set_max_angle(arg)
                conn.send(("ok", None))
            elif cmd == "close":
                env.close()
                conn.send(("ok", None))
                return
        except Exception as exc:  # noqa: BLE001
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


class ProcBatchEnv(gymnasium.vector.VectorEnv):
    """``workers`` spawned processes x ``n_per_worker`` environments (see the module doc)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, settings: EnvSettings, workers: int, n_per_worker: int, grasps=None, max_angle_deg: float = 0.0):
        if not (1 <= workers <= 256):
            raise EvalError(f"⟦workers⟧ = {workers}; valid: 1..256")
        if grasps is None:
            from .env import training_grasps

            grasps = training_grasps(settings)  # built once here, not in every worker
        ctx = mp.get_context("spawn")
        self.workers, self.n_per_worker = workers, n_per_worker
        self.num_envs = workers * n_per_worker
        self._conns, self._procs = [], []
        previous = os.environ.get("OMP_NUM_THREADS")
        os.environ["OMP_NUM_THREADS"] = "1"
        try:
            for _ in range(workers):
                parent, child = ctx.Pipe()
                p = ctx.Process(
                    target=_worker, args=(child, settings, n_per_worker, grasps, max_angle_deg), daemon=True
                )
                p.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(p)
        finally:
            if previous is None:
                os.environ.pop("OMP_NUM_THREADS", None)
            else:
                os.environ["OMP_NUM_THREADS"] = previous
        self._closed = False
        for c in self._conns:
            self._reply(c)
        self.single_observation_space, self.single_action_space = spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def _reply(self, conn):
        status, value = conn.recv()
        if status != "ok":
            self.close()
            raise EvalError(f"environment worker failed: {value}")
        return value

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        for w, c in enumerate(self._conns):
            c.send(("reset", None if seed is None else int(seed) + w * self.n_per_worker))
        parts = [self._reply(c) for c in self._conns]
        obs = {k: np.concatenate([p[0][k] for p in parts]) for k in parts[0][0]}
        return obs, {"reset": [i for p in parts for i in p[1]["reset"]]}

    def step(self, actions):
        actions = np.asarray(actions, float).reshape(self.num_envs, 16)
        k = self.n_per_worker
        for w, c in enumerate(self._conns):
            c.send(("step", actions[w * k : (w + 1) * k]))
        parts = [self._reply(c) for c in self._conns]
        obs = {key: np.concatenate([p[0][key] for p in parts]) for key in parts[0][0]}
        rew = np.concatenate([p[1] for p in parts])
        term = np.concatenate([p[2] for p in parts])
        trunc = np.concatenate([p[3] for p in parts])
        final = {key: np.concatenate([p[4]["final_obs"][key] for p in parts]) for key in parts[0][4]["final_obs"]}
        terms = {key: np.concatenate([p[4]["terms"][key] for p in parts]) for key in TERM_KEYS}
        episodes = [{**e, "env": e["env"] + w * k} for w, p in enumerate(parts) for e in p[4]["episodes"]]
        return obs, rew, term, trunc, {"final_obs": final, "episodes": episodes, "terms": terms}

    def set_max_angle(self, deg: float) -> None:
        for c in self._conns:
            c.send(("set_max_angle", float(deg)))
        for c in self._conns:
            self._reply(c)

    def close_extras(self, **kwargs) -> None:
        if getattr(self, "_closed", True):
            return
        self._closed = True
        for c in self._conns:
            try:
                c.send(("close", None))
                c.recv()
            except (OSError, EOFError, BrokenPipeError):
                pass
        for p in self._procs:
            p.join(timeout=5)
            if p.is_alive():
                p.terminate()


def make_vec_env(
    settings: EnvSettings, workers: int, n_per_worker: int, grasps=None, max_angle_deg: float = 0.0
) -> gymnasium.vector.VectorEnv:
    """``workers`` = 0: one in-process :class:`BatchEnv` of ``n_per_worker`` environments; otherwise a
    :class:`ProcBatchEnv`."""
    if workers == 0:
        return BatchEnv(settings, n_per_worker, grasps, max_angle_deg)
    return ProcBatchEnv(settings, workers, n_per_worker, grasps, max_angle_deg)


__all__ = ["BatchEnv", "ProcBatchEnv", "TERM_KEYS", "make_vec_env"]

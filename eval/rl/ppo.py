"""PPO on the CPU: skrl's JAX PPO agent (asymmetric actor-critic) with tipcast's networks, checkpoints and export.

Library: skrl (JAX backend: jax, flax, optax; CPU wheels from the package index, no GPU libraries). The actor
is a Gaussian policy whose mean is tanh(MLP(proprioception)) with a state-independent log std; the critic is an
MLP on (proprioception, privileged state) standardised by skrl's running scaler (asymmetric actor-critic: the
actor never sees privileged state, so it is deployable as it is). Returns are standardised too. Why skrl/JAX and
the measured install sizes and speeds: docs/rl.md.

Importing this module imports JAX; the environment modules do not (worker processes stay light).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..errors import EvalError, opt


@dataclass(frozen=True)
class PPOSettings:
    """PPO and network settings (paper Table "Training configurations" in brackets where it differs):
    ``workers`` processes x ``envs_per_worker`` environments [8193 GPU envs]; ``rollout`` steps per environment
    per update [8]; ``epochs`` [5] x ``minibatches`` [2 of 32768]; Adam ``learning_rate`` [5e-4], ``gamma``
    [0.99], ``gae_lambda`` [0.95], ``clip`` [0.2], ``entropy`` [0], ``value_coef`` [4], ``max_grad_norm`` [1];
    ELU MLPs ``policy_hidden`` / ``value_hidden`` [512, 256, 128]; ``init_log_std`` (log of the initial action
    noise std, action units)."""

    workers: int = 2
    envs_per_worker: int = 8
    rollout: int = 64
    epochs: int = 5
    minibatches: int = 2
    learning_rate: float = 5e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip: float = 0.2
    entropy: float = 0.0
    value_coef: float = 4.0
    max_grad_norm: float = 1.0
    policy_hidden: tuple[int, ...] = (256, 128)
    value_hidden: tuple[int, ...] = (256, 128)
    init_log_std: float = -1.0

    def __post_init__(self):
        ints = {
            "workers": (0, 64),
            "envs_per_worker": (1, 1024),
            "rollout": (2, 100000),
            "epochs": (1, 1000),
            "minibatches": (1, 4096),
        }
        for key, (lo, hi) in ints.items():
            v = getattr(self, key)
            if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
                raise EvalError(f"{opt(key)} = {v!r}; valid: an integer {lo}..{hi}")
        if (self.rollout * self.num_envs) % self.minibatches:
            raise EvalError(
                f"minibatches = {self.minibatches} does not divide rollout x environments = "
                f"{self.rollout * self.num_envs}"
            )
        for key in ("learning_rate", "gamma", "gae_lambda", "clip", "entropy", "value_coef", "max_grad_norm"):
            v = getattr(self, key)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise EvalError(f"PPO {key} = {v!r}; valid: a finite number >= 0")
        for key in ("policy_hidden", "value_hidden"):
            h = getattr(self, key)
            if not h or any(not isinstance(x, int) or not 1 <= x <= 4096 for x in h):
                raise EvalError(f"PPO {key} = {h!r}; valid: one or more layer widths 1..4096")

    @property
    def num_envs(self) -> int:
        return max(1, self.workers) * self.envs_per_worker

    def to_dict(self) -> dict:
        return {
            f.name: (list(getattr(self, f.name)) if isinstance(getattr(self, f.name), tuple) else getattr(self, f.name))
            for f in fields(self)
        }


def library_versions() -> dict:
    """Versions of the libraries a trained policy depends on (its provenance)."""
    from fingertips.common import tool_versions

    return tool_versions("tipcast", "numpy", "mujoco", "gymnasium", "skrl", "jax", "jaxlib", "flax", "optax")


def _compilation_cache() -> None:
    """JAX's persistent compilation cache in ``$TIPCAST_CACHE/jax`` (else ~/.cache/tipcast/jax): the PPO update
    compiles for tens of seconds on a loaded 2-core machine; later runs with the same shapes reuse it."""
    import jax

    from fingertips.common import cache_root

    try:
        jax.config.update("jax_compilation_cache_dir", str(cache_root() / "jax"))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    except Exception:  # noqa: BLE001 - an older JAX without the option: compile every time
        pass


def build_agent(ppo: PPOSettings, obs_space, state_space, action_space, seed: int):
    """A skrl JAX PPO agent with tipcast's actor and critic, initialised from ``seed``."""
    import flax.linen as nn
    import jax.numpy as jnp
    from skrl import config
    from skrl.agents.jax.ppo import PPO, PPO_CFG
    from skrl.memories.jax import RandomMemory
    from skrl.models.jax import DeterministicMixin, GaussianMixin, Model
    from skrl.resources.preprocessors.jax import RunningStandardScaler

    _compilation_cache()
    config.jax.device = "cpu"
    config.jax.key = int(seed)
    p_hidden, v_hidden, log_std0 = tuple(ppo.policy_hidden), tuple(ppo.value_hidden), float(ppo.init_log_std)

    class Policy(GaussianMixin, Model):
        def __init__(self, **kw):
            Model.__init__(self, **kw)
            GaussianMixin.__init__(self, clip_actions=False, clip_log_std=True, min_log_std=-5.0, max_log_std=1.0)

        @nn.compact
        def __call__(self, inputs, role):
            x = inputs["observations"]
            for h in p_hidden:
                x = nn.elu(nn.Dense(h)(x))
            mean = jnp.tanh(nn.Dense(self.num_actions)(x))
            log_std = self.param("log_std", lambda _: jnp.full(self.num_actions, log_std0))
            return mean, {"log_std": log_std}

    class Value(DeterministicMixin, Model):
        def __init__(self, **kw):
            Model.__init__(self, **kw)
            DeterministicMixin.__init__(self)

        @nn.compact
        def __call__(self, inputs, role):
            x = jnp.concatenate([inputs["observations"], inputs["states"]], axis=-1)
            for h in v_hidden:
                x = nn.elu(nn.Dense(h)(x))
            return nn.Dense(1)(x), {}

    kw = dict(observation_space=obs_space, state_space=state_space, action_space=action_space, device="cpu")
    models = {"policy": Policy(**kw), "value": Value(**kw)}
    for m in models.values():
        m.init_state_dict(role="")
    cfg = PPO_CFG(
        rollouts=ppo.rollout,
        learning_epochs=ppo.epochs,
        mini_batches=ppo.minibatches,
        discount_factor=ppo.gamma,
        gae_lambda=ppo.gae_lambda,
        learning_rate=ppo.learning_rate,
        grad_norm_clip=ppo.max_grad_norm,
        ratio_clip=ppo.clip,
        value_clip=ppo.clip,
        entropy_loss_scale=ppo.entropy,
        value_loss_scale=ppo.value_coef,
        time_limit_bootstrap=True,
        state_preprocessor=RunningStandardScaler,
        state_preprocessor_kwargs={"size": state_space},
        value_preprocessor=RunningStandardScaler,
        value_preprocessor_kwargs={"size": 1},
    )
    cfg.experiment.write_interval = 0
    cfg.experiment.checkpoint_interval = 0
    memory = RandomMemory(memory_size=ppo.rollout, num_envs=ppo.num_envs, device="cpu")
    agent = PPO(
        models=models,
        memory=memory,
        observation_space=obs_space,
        state_space=state_space,
        action_space=action_space,
        device="cpu",
        cfg=cfg,
    )
    agent.init()
    agent.enable_training_mode(True)
    return agent


def _modules(agent) -> dict:
    return {
        "policy": agent.policy.state_dict.params,
        "value": agent.value.state_dict.params,
        "policy_opt": agent.policy_optimizer.state,
        "value_opt": agent.value_optimizer.state,
        "state_scaler": agent._state_preprocessor.state_dict.params,
        "value_scaler": agent._value_preprocessor.state_dict.params,
    }


def agent_state_bytes(agent) -> bytes:
    """Networks, optimiser states, scalers and the sampling counter as msgpack bytes (flax serialisation)."""
    import flax.serialization

    state = {**_modules(agent), "sample_counter": np.array(agent.policy._g_i)}
    return flax.serialization.to_bytes(state)


def load_agent_state(agent, data: bytes) -> None:
    """Inverse of :func:`agent_state_bytes` on an agent built with the same settings (EvalError otherwise)."""
    import flax.serialization

    template = {**_modules(agent), "sample_counter": np.array(0)}
    try:
        state = flax.serialization.from_bytes(template, data)
    except Exception as exc:  # noqa: BLE001 - msgpack / shape errors: a checkpoint of other networks
        raise EvalError(f"checkpoint does not fit these networks ({type(exc).__name__})") from None
    agent.policy.state_dict = agent.policy.state_dict.replace(params=state["policy"])
    agent.value.state_dict = agent.value.state_dict.replace(params=state["value"])
    agent.policy_optimizer = agent.policy_optimizer.replace(state=state["policy_opt"])
    agent.value_optimizer = agent.value_optimizer.replace(state=state["value_opt"])
    agent._state_preprocessor.state_dict = state["state_scaler"]
    agent._value_preprocessor.state_dict = state["value_scaler"]
    agent.policy._g_i = int(state["sample_counter"])


def actor_layers(agent) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The actor's dense layers (W (in, out), b) in order; the last one feeds the tanh mean."""
    params = agent.policy.state_dict.params["params"]
    names = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k.split("_")[1]))
    ws = [np.asarray(params[k]["kernel"], np.float64) for k in names]
    bs = [np.asarray(params[k]["bias"], np.float64) for k in names]
    return ws, bs


def action_std(agent) -> float:
    """Mean action noise std of the actor."""
    return float(np.mean(np.exp(np.asarray(agent.policy.state_dict.params["params"]["log_std"]))))


__all__ = [
    "PPOSettings",
    "action_std",
    "actor_layers",
    "agent_state_bytes",
    "build_agent",
    "library_versions",
    "load_agent_state",
]

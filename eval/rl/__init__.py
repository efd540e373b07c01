"""Training fixed rotation policies with the paper's grasp-quality prior (issue #14; docs/rl.md).

Modules (SI units; hand frame F_h as in :mod:`eval`): :mod:`eval.rl.settings` (every setting: reward weights,
curriculum, pushes, environment), :mod:`eval.rl.reward` (the paper's reward terms), :mod:`eval.rl.curriculum`
(hand orientations), :mod:`eval.rl.env` (the Gymnasium environment over :class:`eval.sim.runner.Episode`),
:mod:`eval.rl.vec` (several environments per process, worker processes), :mod:`eval.rl.ppo` (skrl's JAX PPO,
checkpoints, the actor's layers), :mod:`eval.rl.export` (policy files ``tipcast eval`` loads),
:mod:`eval.rl.train` (``tipcast policy train``), :mod:`eval.rl.study` (vanilla vs GQ x seeds, swap-evaluated).
Errors: :class:`eval.EvalError`. Only :mod:`eval.rl.ppo` (and what imports it) needs JAX.
"""

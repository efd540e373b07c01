"""Stage 4 of tipcast: fixed-policy fingertip-swap evaluation (in-hand rotation; paper Sec. 4.1).

Rooms, bottom-up (a module imports its own room and lower ones only; tests/test_layers.py, docs/images/layers.png;
SI units, hand frame F_h = the ``palm`` body frame, palm normal +x):
:mod:`eval.errors` (EvalError) < :mod:`eval.exec` (the executor: this process, a spawn pool, Ray) <
:mod:`eval.sim` (the physics core: scenes, objects, grasp caches, the policy interface, the episode loop, the
per-episode metrics, q = lambda_min(G G^T)) < :mod:`eval.policies` (loaders, the built-in gait and its tuner) <
:mod:`eval.experiment` (grids, the journal, the statistics) < :mod:`eval.render` (frames, overlay, videos) <
:mod:`eval.report` (tables, plots, strips) < :mod:`eval.api` (the library facade) < :mod:`eval.sweep`,
:mod:`eval.rl` (the (kx, ky) sweep; RL training, docs/rl.md) < :mod:`eval.demo`, :mod:`eval.commands` (one
options object per command, checked before any work). See docs/eval.md.
"""

from .errors import EvalError

__all__ = ["EvalError"]

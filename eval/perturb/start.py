"""A held start: the episode loop (:class:`eval.sim.runner.Episode`) from a start grasp, settled, then held by the
hold policy for ``hold_s`` s, ready for a wrench on the object; and exact copies of it (every ramp and impulse of
a start begins from the same held state, bit for bit, whichever ran before).

The wrench is MuJoCo's ``data.xfrc_applied`` of the object body (world frame, force at the CoM), set before each
control step and kept by MuJoCo through the step's physics substeps; the evaluation's episode loop itself is
untouched (nothing here changes ``tipcast eval``).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, replace

import numpy as np

from ..sim.episode import EpisodeSpec, GraspState
from ..sim.runner import Episode


@dataclass
class Held:
    """A held start: the episode (its data at the end of the hold), its policy (reset, stepped through the hold),
    the object's CoM (m, world) and orientation (3 x 3, world) there, and the object's weight (N)."""

    ep: Episode
    policy: object
    com0: np.ndarray
    R0: np.ndarray
    weight: float
    warnings0: int = 0

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self.ep.dt

    def fork(self) -> Held:
        """An independent copy (its own MjData, episode and policy state; the scene and model shared)."""
        return Held(
            fork_episode(self.ep),
            copy.deepcopy(self.policy),
            self.com0.copy(),
            self.R0.copy(),
            self.weight,
            self.warnings0,
        )

    def ended(self) -> str | None:
        """How the episode ended, for a test: None (running or its cap), ``dropped`` (it fell or left its own
        bound, or it broke free: the episode's instability check fired on the object's speed alone, with no
        MuJoCo warning, a finite state and no deep penetration — the load overpowered the grasp and flung the
        object), or ``unstable`` (a simulator instability)."""
        ep = self.ep
        if not ep.done or ep.termination == "timeout":
            return None
        return end_of(ep, self.warnings0)

    def step(self, wrench: np.ndarray | None) -> bool:
        """One control step of the hold policy with ``wrench`` (6: N, N m; world) on the object (None: none).
        Returns whether the episode ended."""
        ep = self.ep
        ep.data.xfrc_applied[ep.scene.obj_body] = 0.0 if wrench is None else wrench
        return ep.step(self.policy.act(ep.obs))

    def termination(self, outcome: str, running: str) -> str:
        """What ended a test: the episode's termination (``broke_free`` for a drop the instability check saw),
        else ``running`` (the test's own end: ``bound``, ``max_load``, ``window``)."""
        ep = self.ep
        if not ep.done:
            return running
        return "broke_free" if ep.termination == "unstable" and outcome == "dropped" else ep.termination

    def com(self) -> np.ndarray:
        """The object's CoM now (m, world)."""
        return self.ep.data.xipos[self.ep.scene.obj_body].copy()

    def rotation(self) -> np.ndarray:
        """The object's rotation since the hold as a rotation vector (rad, world)."""
        from ..sim.frames import rotvec

        R = self.ep.data.xmat[self.ep.scene.obj_body].reshape(3, 3)
        return rotvec(R @ self.R0.T)


#: Episode attributes a fork shares (read-only during a run) or rebuilds (MuJoCo's views into its data).
_SHARED = ("scene", "model", "pspec", "spec")
_VIEWS = ("data", "contact")


def fork_episode(ep: Episode) -> Episode:
    """An exact, independent copy of a running episode: a copy of its MjData (every state variable MuJoCo
    integrates, warm start included), deep copies of its loop state, the scene and model shared; stepping the
    copy never changes the original, and two copies stepped alike stay equal bit for bit."""
    new = copy.copy(ep)
    for k, v in vars(ep).items():
        if k not in _SHARED and k not in _VIEWS:
            setattr(new, k, copy.deepcopy(v))
    new.data = copy.deepcopy(ep.data)
    new.contact = new.data.contact if new.data.ncon else None
    return new


def end_of(ep: Episode, warnings0: int) -> str:
    """``dropped`` or ``unstable`` for an episode that ended early (see :meth:`Held.ended`); ``warnings0``: MuJoCo's
    warning count when the test began."""
    if ep.termination in ("fell", "displaced"):
        return "dropped"
    sc, d, spec = ep.scene, ep.data, ep.spec
    sound = sc.warnings(d) == warnings0 and bool(np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)))
    return "dropped" if sound and sc.penetration(d) <= spec.max_penetration else "unstable"


def object_weight(scene) -> float:
    """The object's weight (N): mass x |gravity|."""
    m = scene.model
    return float(m.body_mass[scene.obj_body] * np.linalg.norm(m.opt.gravity))


def hold_start(scene, policy, grasp: GraspState, seed: int, episode: EpisodeSpec, hold_s: float, test_s: float) -> Held:
    """Settle ``grasp`` in ``scene`` (the episode's own settle), hold it ``hold_s`` s with ``policy`` (no wrench),
    and return the :class:`Held` start; the episode's cap leaves ``test_s`` s after the hold. MuJoCo's warning
    printer should be muted around it (:func:`eval.sim.runner.muted_warnings`)."""
    spec = replace(episode, cap_s=min(3600.0, hold_s + test_s + 1.0))
    ep = Episode(scene, policy.spec, grasp, seed, spec, record=False)
    policy.reset(ep.policy_seed, ep.policy_grasp)
    d = ep.data
    d.xfrc_applied[scene.obj_body] = 0.0
    for _ in range(int(math.ceil(hold_s / ep.dt - 1e-9))):
        if ep.step(policy.act(ep.obs)):
            break
    ob = scene.obj_body
    return Held(
        ep, policy, d.xipos[ob].copy(), d.xmat[ob].reshape(3, 3).copy(), object_weight(scene), scene.warnings(d)
    )

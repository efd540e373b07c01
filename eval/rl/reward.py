"""The paper's reward terms (Appendix "Reward Details"), as plain functions of simulator quantities (SI units).

- :func:`task_term`: alpha_par * max(0, w . n)^2 - alpha_perp * |w - (w . n) n|^2 (w, n in one frame).
- :class:`GqScale` and :func:`psi`: the grasp-quality shaping term's adaptive scale s_t (an EMA of
  |lambda - eps|) and its clipped map psi = clip(s_t (lambda - eps), -r_max, r_max).
- :func:`grasp_lambda`: lambda_min(G_h G_h^T) from the fingertip contact points relative to the object CoM in
  the hand frame (:func:`eval.sim.quality.grasp_quality_batch`, the evaluation's own metric).
- :func:`regularisers`: the object-velocity, pose, torque and mechanical-work penalties.
- :func:`step_reward`: all of them with the weights of :class:`eval.rl.settings.RewardWeights`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..sim.quality import grasp_quality_batch
from .settings import RewardWeights

#: Bounds of the adaptive scale s_t (paper: clip(m* / (1e-6 + m_t), 0.1, 20)).
S_MIN, S_MAX = 0.1, 20.0
S_EPS = 1e-6


def task_term(omega, n, alpha_par: float, alpha_perp: float) -> float:
    """alpha_par * max(0, omega . n)^2 - alpha_perp * |omega_perp|^2; omega (rad/s) and the unit signed task axis
    n in the same frame."""
    w, n = np.asarray(omega, float), np.asarray(n, float)
    on = float(w @ n)
    perp2 = float(np.sum((w - on * n) ** 2))
    return alpha_par * max(0.0, on) ** 2 - alpha_perp * perp2


def ema_scale(m_bar: float, m_star: float) -> float:
    """s_t = clip(m* / (1e-6 + m_bar), 0.1, 20)."""
    return min(S_MAX, max(S_MIN, m_star / (S_EPS + m_bar)))


def psi(lam: float, s: float, eps: float, r_max: float) -> float:
    """psi = clip(s (lam - eps), -r_max, r_max)."""
    return min(r_max, max(-r_max, s * (lam - eps)))


class GqScale:
    """The EMA m_t = beta m_{t-1} + (1 - beta) |lambda_t - eps| behind s_t; it starts at the first value
    (m_1 = |lambda_1 - eps|, no start-up bias) and is kept across episodes (one per environment)."""

    def __init__(self, beta: float = 0.97, eps: float = 1e-4, m_star: float = 0.1):
        self.beta, self.eps, self.m_star = float(beta), float(eps), float(m_star)
        self.m_bar: float | None = None

    def update(self, lam: float) -> float:
        """Fold in lambda_t and return s_t (computed from m_t, which includes lambda_t)."""
        x = abs(lam - self.eps)
        self.m_bar = x if self.m_bar is None else self.beta * self.m_bar + (1.0 - self.beta) * x
        return ema_scale(self.m_bar, self.m_star)


def grasp_lambda(points_w: np.ndarray, mask: np.ndarray, com_w: np.ndarray, R_wh: np.ndarray) -> float:
    """lambda_min(G_h G_h^T) (m^2) from per-fingertip contact points (4, 3; world, NaN where ``mask`` is False),
    the object CoM (3; world) and R_wh (hand-to-world rotation): contacts relative to the CoM, in F_h."""
    r_h = (np.asarray(points_w, float) - np.asarray(com_w, float)) @ np.asarray(R_wh, float)
    return float(grasp_quality_batch(r_h[None], np.asarray(mask, bool)[None])[0])


def regularisers(v_obj, q, q_cache, tau, qdot, dt: float) -> dict:
    """Unweighted regulariser quantities: |v|^2 ((m/s)^2), |q - q_cache|^2 (rad^2), |tau|^2 ((N m)^2) and the
    mechanical work W = sum_j |tau_j qdot_j| dt (J) over a control step of ``dt`` s."""
    v = np.asarray(v_obj, float)
    dq = np.asarray(q, float) - np.asarray(q_cache, float)
    t = np.asarray(tau, float)
    return {
        "vel": float(v @ v),
        "pose": float(dq @ dq),
        "tau": float(t @ t),
        "work": float(np.sum(np.abs(t * np.asarray(qdot, float)))) * dt,
    }


class RewardTerms(NamedTuple):
    """One step's reward and its weighted terms (each already multiplied by its weight and sign); immutable (a
    named tuple: one is made per environment step)."""

    task: float
    gq: float
    vel: float
    pose: float
    tau: float
    work: float
    drop: float
    lam: float  # lambda_min (m^2), unweighted
    scale: float  # s_t (0 when GQ is off)

    @property
    def total(self) -> float:
        return self.task + self.gq + self.vel + self.pose + self.tau + self.work + self.drop

    def to_dict(self) -> dict:
        return {
            "task": self.task,
            "gq": self.gq,
            "vel": self.vel,
            "pose": self.pose,
            "tau": self.tau,
            "work": self.work,
            "drop": self.drop,
            "lambda": self.lam,
            "gq_scale": self.scale,
            "total": self.total,
        }


def step_reward(
    w: RewardWeights, omega, n, lam: float, gq_scale: GqScale | None, reg: dict, dropped: bool = False
) -> RewardTerms:
    """The composite reward r = r_task + r_gq + r_reg (+ the optional drop penalty) of one control step.
    ``gq_scale`` is updated with ``lam`` when the GQ term is on (``w.gq``)."""
    task = task_term(omega, n, w.alpha_par, w.alpha_perp)
    if w.gq:
        s = gq_scale.update(lam)
        gq = w.beta_gq * psi(lam, s, w.gq_eps, w.gq_r_max)
    else:
        s, gq = 0.0, 0.0
    terms = RewardTerms(
        task=task,
        gq=gq,
        vel=-w.lambda_vel * reg["vel"],
        pose=-w.lambda_pose * reg["pose"],
        tau=-w.lambda_tau * reg["tau"],
        work=-w.lambda_work * reg["work"],
        drop=-w.drop_penalty if dropped else 0.0,
        lam=lam,
        scale=s,
    )
    return terms


__all__ = ["GqScale", "RewardTerms", "ema_scale", "grasp_lambda", "psi", "regularisers", "step_reward", "task_term"]

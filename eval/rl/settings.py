"""Every setting of the RL environment, its reward and its curriculum, as frozen dataclasses (SI units).

Frames: hand frame F_h (the ``palm`` body; palm normal +x, fingers along +z); the training scene keeps the hand
palm up in its world and turns gravity instead (:mod:`eval.rl.curriculum`). Each setting is checked on
construction; a bad value raises :class:`eval.EvalError` naming the setting (the CLI flag where there is one),
the value and the valid range.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from ..errors import EvalError, check_number, check_seed, opt

#: The reward weights that are options of ``tipcast policy train`` (errors name them by :func:`eval.errors.opt`).
WEIGHTS = (
    "alpha_par",
    "alpha_perp",
    "beta_gq",
    "lambda_vel",
    "lambda_pose",
    "lambda_tau",
    "lambda_work",
    "drop_penalty",
)


@dataclass(frozen=True)
class RewardWeights:
    """The paper's reward (Appendix "Reward Details"), r = r_task + r_gq + r_reg, per control step:

    - task: ``alpha_par * max(0, w . n)^2 - alpha_perp * |w_perp|^2`` (w: object angular velocity, rad/s;
      n: the signed task axis s R_wh a; weights in s^2/rad^2);
    - grasp quality: ``beta_gq * psi(lambda_min(M_h))`` with psi = clip(s_t (lambda - gq_eps), -gq_r_max,
      gq_r_max), s_t = clip(gq_m_star / (1e-6 + m_t), 0.1, 20), m_t = gq_beta_ema m_{t-1} + (1 - gq_beta_ema)
      |lambda - gq_eps| (lambda in m^2 from the fingertip contact positions relative to the object CoM in F_h);
      switched off entirely by ``gq = False`` (the vanilla reward);
    - regularisers: ``- lambda_vel |v|^2`` (object linear velocity, m/s; weight s^2/m^2) ``- lambda_pose
      |q - q_cache|^2`` (rad; 1/rad^2) ``- lambda_tau |tau|^2`` (joint torques, N m; 1/(N m)^2) ``- lambda_work W``
      (mechanical work of the joints over the control step, sum_j |tau_j qdot_j| dt, J; 1/J);
    - ``drop_penalty``: subtracted once when an episode ends by a drop (fell, displaced, unstable). Not in the
      paper (0 = the paper's reward).

    The paper gives the form and the GQ constants (eps 1e-4, r_max 0.5, m* 0.1, beta_EMA 0.97), not the
    weights; the defaults here were set from the magnitudes each term takes under the built-in gait on the
    stock tip (docs/rl.md)."""

    alpha_par: float = 1.0
    alpha_perp: float = 0.3
    gq: bool = True
    beta_gq: float = 10.0
    gq_eps: float = 1e-4
    gq_r_max: float = 0.5
    gq_m_star: float = 0.1
    gq_beta_ema: float = 0.97
    lambda_vel: float = 1.0
    lambda_pose: float = 0.3
    lambda_tau: float = 0.1
    lambda_work: float = 1.0
    drop_penalty: float = 0.0

    def __post_init__(self):
        for key in WEIGHTS:
            check_number(getattr(self, key), opt(key))
        check_number(self.gq_eps, "gq_eps")
        check_number(self.gq_r_max, "gq_r_max", low_open=True)
        check_number(self.gq_m_star, "gq_m_star", low_open=True)
        check_number(self.gq_beta_ema, "gq_beta_ema", 0.0, 1.0)
        if not isinstance(self.gq, bool):
            raise EvalError(f"gq = {self.gq!r}; valid: True (⟦gq⟧) or False (⟦no_gq⟧)")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class CurriculumSettings:
    """The hand-orientation curriculum (paper Sec. 3 and its appendix): at stage k every reset turns the
    hand-object system by an angle U[-theta_k, theta_k] about a uniformly random axis, theta_k =
    ``angles_deg[k]``. The stage advances when the EMA of the episode success rate (success = at least one full
    turn about the task axis), smoothed with ``beta`` once per update window, exceeds ``targets[k]`` after at
    least ``min_steps`` env steps in the stage, or when the stage has run ``cap_steps`` env steps. The last stage
    is kept to the end."""

    angles_deg: tuple[float, ...] = (0.0, 45.0, 90.0, 180.0)
    targets: tuple[float, ...] = (0.6, 0.6, 0.6)
    beta: float = 0.9
    min_steps: int = 20_000
    cap_steps: int = 1_000_000

    def __post_init__(self):
        if len(self.angles_deg) < 1 or any(not (0.0 <= a <= 180.0) for a in self.angles_deg):
            raise EvalError(f"curriculum angles_deg = {self.angles_deg}; valid: one or more angles in [0, 180] deg")
        if list(self.angles_deg) != sorted(self.angles_deg):
            raise EvalError(f"curriculum angles_deg = {self.angles_deg}; valid: non-decreasing")
        if len(self.targets) != len(self.angles_deg) - 1 or any(not (0.0 <= t <= 1.0) for t in self.targets):
            raise EvalError(
                f"curriculum targets = {self.targets}; valid: {len(self.angles_deg) - 1} success rates "
                "in [0, 1], one per stage but the last"
            )
        check_number(self.beta, "curriculum beta", 0.0, 1.0)
        for key in ("min_steps", "cap_steps"):
            v = getattr(self, key)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise EvalError(f"curriculum {key} = {v!r}; valid: an integer >= 1 (env steps)")

    def to_dict(self) -> dict:
        return {
            f.name: (list(getattr(self, f.name)) if isinstance(getattr(self, f.name), tuple) else getattr(self, f.name))
            for f in fields(self)
        }


@dataclass(frozen=True)
class PushSettings:
    """Random external forces on the object (paper's DR table: "every 0.05 s, decay 0.9"; HORA's scheme): every
    ``interval_s`` the force is multiplied by ``decay`` and, with probability ``probability``, replaced by a new
    draw ``scale * mass * N(0, I3)`` (N, world frame, at the object's CoM; ``scale`` in N/kg). The paper gives
    the interval and decay; scale 2 N/kg and probability 0.25 are HORA's. ``scale = 0`` disables pushes."""

    interval_s: float = 0.05
    decay: float = 0.9
    probability: float = 0.25
    scale: float = 2.0

    def __post_init__(self):
        check_number(self.interval_s, "push interval_s", 1e-3, 10.0)
        check_number(self.decay, "push decay", 0.0, 1.0)
        check_number(self.probability, "push probability", 0.0, 1.0)
        check_number(self.scale, "push scale", 0.0, 100.0)

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: The privileged (critic-only) observation entries, in order, with their units. Vectors are in the training
#: scene's world frame, in which the hand is fixed palm up (F_h up to the constant rotation R_wh: a constant
#: linear map is nothing to a learned critic, and skipping it keeps the step cheap).
PRIVILEGED_FIELDS = (
    ("obj_pos", 3, "m, object position relative to its position at the start of the episode"),
    ("obj_rot", 6, "object orientation: the first two rows of its rotation matrix"),
    ("obj_vel", 6, "object linear velocity (m/s, world) and angular velocity (rad/s, object frame)"),
    ("gravity", 3, "unit gravity direction (the hand orientation of the curriculum)"),
    ("scale", 1, "object scale factor"),
    ("mass", 1, "kg"),
    ("friction", 1, "object sliding friction"),
    ("com_offset", 3, "m, object frame"),
    ("push_force", 3, "N, external force on the object"),
)
N_PRIVILEGED = sum(n for _, n, _ in PRIVILEGED_FIELDS)


@dataclass(frozen=True)
class EnvSettings:
    """One training environment: ``fingertip`` (preset name), ``object`` (preset or spec string of
    :func:`eval.sim.objects.parse_object`), episode cap ``cap_s`` (s; the paper's 400 steps at 20 Hz = 20 s), the
    action mapping (``action_scale`` rad: targets = cached grasp targets + action_scale * a, a in [-1, 1]^16; with
    ``residual`` = "builtin" or a pad-gait JSON file, targets = the base gait's targets + ``residual_scale`` * a
    instead), domain randomisation (the evaluation's :class:`eval.sim.episode.Randomization` ranges, object scale
    1 +- U(``scale_jitter``)), ``grasp_noise`` (rad, added to the cached grasp), pushes, and the grasp cache
    (``cache_seed``, ``cache_candidates``; grasps stable at every tilt of ``cache_tilts``). Control 20 Hz,
    physics 500 Hz, termination: those of :class:`eval.sim.episode.EpisodeSpec`."""

    fingertip: str = "stock"
    object: str = "cylinder"
    cap_s: float = 20.0
    action_scale: float = 0.4
    residual: str | None = None
    residual_scale: float = 0.1
    randomize: bool = True
    scale_jitter: float = 0.025
    grasp_noise: float = 0.0
    push: PushSettings = field(default_factory=PushSettings)
    reward: RewardWeights = field(default_factory=RewardWeights)
    cache_seed: int = 1
    cache_candidates: int = 48
    cache_tilts: tuple[float, ...] = (0.0, 45.0, 90.0, 180.0)

    def __post_init__(self):
        from ..sim.hands import fingertip_spec
        from ..sim.objects import parse_object

        try:
            fingertip_spec(self.fingertip)
        except EvalError:
            import fingertips as ft

            raise EvalError(f"⟦fingertip⟧ = {self.fingertip!r}; valid: {', '.join(ft.PRESET_NAMES)}") from None
        parse_object(self.object)
        if self.residual is not None:
            from ..policies.residual import load_base

            load_base(self.residual)  # a missing or garbage base gait is refused before any work
        check_number(self.cap_s, opt("cap_s"), 0.05, 3600.0)
        check_number(self.action_scale, opt("action_scale"), 0.0, 3.0, low_open=True)
        check_number(self.residual_scale, opt("residual_scale"), 0.0, 3.0, low_open=True)
        check_number(self.scale_jitter, "scale_jitter", 0.0, 0.5)
        check_number(self.grasp_noise, "grasp_noise", 0.0, 0.5)
        if not isinstance(self.cache_candidates, int) or not (1 <= self.cache_candidates <= 100000):
            raise EvalError(f"cache_candidates = {self.cache_candidates!r}; valid: 1..100000")
        check_seed(self.cache_seed, "cache_seed")

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["push"], d["reward"] = self.push.to_dict(), self.reward.to_dict()
        d["cache_tilts"] = list(self.cache_tilts)
        return d


__all__ = [
    "CurriculumSettings",
    "EnvSettings",
    "N_PRIVILEGED",
    "PRIVILEGED_FIELDS",
    "PushSettings",
    "RewardWeights",
    "WEIGHTS",
]

"""The paper's random pushes (:class:`eval.perturb.spec.PushSpec`) while the gait turns the object.

One episode of the push policy (the built-in gait by default) from the start grasp, ``cap_s`` s, exactly as
``tipcast eval`` runs it, with a random force on the object: every ``interval`` s the force decays by
``decay`` and, with probability ``prob``, is replaced by magnitude M along a direction drawn uniformly on the
sphere (world frame). The draws come from the episode's seed alone, so every magnitude and every fingertip meets
the same push times and directions (common random numbers: a larger M scales the same pushes). The magnitude-0
episode is the unpushed baseline of the same grasp. A push that flings the object (the episode's instability
check fired on its speed alone, the state sound) is a drop (``broke_free``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import EvalError
from ..sim.episode import EpisodeSpec, GraspState
from ..sim.runner import Episode
from .ramp import _g
from .spec import PushSpec
from .start import end_of, object_weight


def push_episode(
    scene,
    policy,
    grasp: GraspState,
    seed: int,
    push_seed: int,
    m: float,
    spec: PushSpec,
    episode: EpisodeSpec = EpisodeSpec(),
) -> dict:
    """One pushed episode of magnitude ``m`` (N); the record's summary (``rot_kept`` is added by the caller,
    which has the baseline)."""
    ep = Episode(scene, policy.spec, grasp, seed, replace(episode, cap_s=spec.cap_s))
    policy.reset(ep.policy_seed, ep.policy_grasp)
    warnings0 = scene.warnings(ep.data)
    every = spec.interval / ep.dt
    n_int = int(round(every))
    if n_int < 1 or abs(every - n_int) > 1e-6:
        raise EvalError(
            f"⟦push_interval_s⟧ = {spec.interval:g} s is not a multiple of the push policy's control period "
            f"({ep.dt:g} s); valid: a multiple of it"
        )
    rng = np.random.default_rng(push_seed)
    force = np.zeros(3)
    ob = scene.obj_body
    k = 0
    n_push = 0
    while not ep.done:
        if k % n_int == 0:
            force = force * spec.decay
            v = rng.normal(size=3)
            if rng.random() < spec.prob:
                force = m * v / max(np.linalg.norm(v), 1e-12)
                n_push += 1 if m > 0 else 0
        ep.data.xfrc_applied[ob, :3] = force
        ep.data.xfrc_applied[ob, 3:] = 0.0
        ep.step(policy.act(ep.obs))
        k += 1
    s = ep.result().summary
    term = s["termination"]
    outcome = "held" if term == "timeout" else end_of(ep, warnings0)
    if term == "unstable" and outcome == "dropped":
        term = "broke_free"
    weight = object_weight(scene)
    return {
        "outcome": outcome,
        "termination": term,
        "magnitude_n": _g(m),
        "magnitude_rel_weight": _g(m / weight) if weight > 0 else None,
        "weight_n": _g(weight),
        "cap_s": spec.cap_s,
        "duration_s": _g(s["duration"]),
        "time_to_drop_s": _g(s["duration"]) if outcome == "dropped" else None,
        "rot_turns": _g(s["rot_turns"]),
        "axial_slide_mm": _g(1e3 * s["axial_slide_m"]),
        "drift_deg": _g(float(np.degrees(s["drift"]))),
        "pushes": n_push,
    }

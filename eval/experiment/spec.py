"""What a grid is: fingertips x objects x tilts (deg) x episodes, its policy, episode and physics settings and
grasp caches (:class:`GridSpec`), and its episodes in table order (:class:`EpisodeTask`, seeded by
:mod:`.seeding`). The configuration (:meth:`GridSpec.config`) is the journal's header; its hash guards
``--resume``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import fingertips as ft
from fingertips.common import sha256_json

from ..errors import SEED_MAX, EvalError, check_seed, opt  # noqa: F401  (SEED_MAX: re-exported)
from ..sim.episode import EpisodeSpec
from ..sim.objects import PRESET_OBJECTS, ObjectSpec
from ..sim.scene import PhysicsSpec
from .keys import episode_key
from .seeding import SEEDING, episode_seed


def _is_int(v) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


@dataclass(frozen=True)
class GridSpec:
    """A full evaluation: which fingertips, objects, tilts (deg), how many episodes each, and how."""

    fingertips: tuple[ft.FingertipSpec, ...]
    objects: tuple[ObjectSpec, ...] = tuple(PRESET_OBJECTS.values())
    tilts: tuple[float, ...] = (0.0, 45.0, 90.0, 180.0)
    episodes: int = 10
    seed: int = 0
    policy: str = "builtin"
    episode: EpisodeSpec = EpisodeSpec()
    physics: PhysicsSpec = PhysicsSpec()
    grasp_cache: bool = True
    cache_candidates: int = 1000
    cache_dir: str | None = None
    cache_seed: int = 0
    #: independent samples per cell: replicate r plays episodes r * episodes .. (r + 1) * episodes - 1, each
    #: from a distinct grasp (no grasp in two replicates)
    replicates: int = 1
    #: fingertip entries evaluated on a hand variant folder as written (:class:`eval.sim.variants.HandRef`; the
    #: others on the embedded hand)
    hands: tuple = ()

    def __post_init__(self):
        if not self.fingertips or not self.objects or not self.tilts:
            raise EvalError("the grid needs at least one fingertip, one object and one tilt")
        if not _is_int(self.episodes) or not (1 <= self.episodes <= 100000):
            raise EvalError(f"{opt('episodes')} = {self.episodes}; valid: 1..100000")
        check_seed(self.seed)
        check_seed(self.cache_seed, "cache_seed")
        if not _is_int(self.cache_candidates) or not (1 <= self.cache_candidates <= 100000):
            raise EvalError(f"{opt('cache_candidates')} = {self.cache_candidates}; valid: 1..100000")
        if not _is_int(self.replicates) or not (1 <= self.replicates <= 100):
            raise EvalError(f"{opt('replicates')} = {self.replicates}; valid: 1..100")
        for t in self.tilts:
            if not (-360.0 <= t <= 360.0):
                raise EvalError(f"{opt('tilts')}: tilt = {t:g} deg; valid: each tilt in [-360, 360] deg")
        for group, names in (
            ("fingertip", [s.name for s in self.fingertips]),
            ("object", [o.name for o in self.objects]),
            ("tilt", [f"{t:g}" for t in self.tilts]),
        ):
            if len(set(names)) != len(names):
                raise EvalError(f"duplicate {group} in the grid: {', '.join(names)}")
        tips = {s.name for s in self.fingertips}
        for h in self.hands:
            if h.tip not in tips:
                raise EvalError(f"hand {h.folder!r} serves fingertip {h.tip!r}, which is not in the grid")
        if len({h.tip for h in self.hands}) != len(self.hands):
            raise EvalError(f"duplicate ⟦hand⟧ in the grid: {', '.join(h.tip for h in self.hands)}")

    def hand(self, tip: str):
        """The :class:`eval.sim.variants.HandRef` fingertip ``tip`` is evaluated on (None: the embedded hand)."""
        return next((h for h in self.hands if h.tip == tip), None)

    def config(self) -> dict:
        """JSON-able description (the journal header; its hash guards --resume). ``policy_sha256``: the
        policy file's digest (a re-tuned builtin or another ONNX file is another run)."""
        from ..policies import policy_digest

        return {
            "fingertips": [s.to_dict() for s in self.fingertips],
            "objects": [o.to_dict() for o in self.objects],
            "tilts": list(self.tilts),
            "episodes": self.episodes,
            "seed": self.seed,
            "policy": self.policy,
            "policy_sha256": policy_digest(self.policy),
            "episode": self.episode.to_dict(),
            "physics": self.physics.to_dict(),
            "grasp_cache": self.grasp_cache,
            "cache_candidates": self.cache_candidates,
            "cache_seed": self.cache_seed,
            "replicates": self.replicates,
            "seeding": SEEDING,
            **({"hands": [h.to_dict() for h in self.hands]} if self.hands else {}),
        }

    def config_hash(self) -> str:
        return sha256_json(self.config())

    def tasks(self) -> list[EpisodeTask]:
        """All episodes, in table order (fingertip, object, tilt, index; replicate = index // episodes)."""
        return [
            self.task(s.name, o.name, t, i)
            for s in self.fingertips
            for o in self.objects
            for t in self.tilts
            for i in range(self.episodes * self.replicates)
        ]

    def task(self, tip: str, obj: str, tilt: float, index: int) -> EpisodeTask:
        """Episode ``index`` of cell (``tip``, ``obj``, ``tilt`` in deg), with its seed (:mod:`.seeding`)."""
        return EpisodeTask(tip, obj, float(tilt), index, episode_seed(self.seed, obj, tilt, index))


@dataclass(frozen=True)
class EpisodeTask:
    """One episode of a grid: its cell (fingertip, object, tilt in deg), index and seed."""

    tip: str
    obj: str
    tilt: float
    index: int
    seed: int

    @property
    def key(self) -> str:
        return episode_key(self.tip, self.obj, self.tilt, self.index)


def grid_from_config(cfg: dict, cache_dir: str | None = None) -> GridSpec:
    """Inverse of :meth:`GridSpec.config`."""
    from ..sim.variants import HandRef

    ep = EpisodeSpec.from_dict(cfg["episode"])

    return GridSpec(
        fingertips=tuple(ft.FingertipSpec.from_dict(d) for d in cfg["fingertips"]),
        objects=tuple(ObjectSpec(**{**o, "size": tuple(o["size"])}) for o in cfg["objects"]),
        tilts=tuple(cfg["tilts"]),
        episodes=cfg["episodes"],
        seed=cfg["seed"],
        policy=cfg["policy"],
        episode=ep,
        physics=PhysicsSpec.from_dict(cfg["physics"]),
        grasp_cache=cfg["grasp_cache"],
        cache_candidates=cfg["cache_candidates"],
        cache_dir=cache_dir,
        cache_seed=cfg.get("cache_seed", 0),
        replicates=cfg.get("replicates", 1),
        hands=tuple(HandRef.from_dict(h) for h in cfg.get("hands", [])),
    )

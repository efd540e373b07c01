"""How a grid deals start grasps and seeds its episodes: from (base seed, object, tilt) and the candidate index.

Each cell (object, tilt) orders the candidates 0 .. n-1 (:mod:`eval.sim.candidates`: the same starts on every
fingertip) by a permutation seeded by the cell (:func:`candidate_order`); fingertip T's episode i starts from
the i-th candidate in that order that is stable on T (:func:`dealt`), so every episode of a cell starts from
a distinct grasp, another ``--seed`` draws another sample, and two tips meet the same candidate in the same
place of the order. An episode's seed comes from the cell and its candidate (:func:`episode_seed`): the same
candidate gets the same randomisation on every fingertip (common random numbers, paired episodes). Never from
worker order, so one process and many give identical numbers.
"""

from __future__ import annotations

import zlib

import numpy as np

#: How episodes are dealt and seeded (in the journal configuration, so --resume never mixes schemes).
SEEDING = (
    "cell order of the shared candidates from (seed, object, tilt); episode seed from (seed, object, tilt, candidate)"
)


def episode_seed(base: int, obj: str, tilt: float, index: int) -> int:
    """Seed of one episode from (base seed, object, tilt, candidate index) only: stable across processes and
    the same for every fingertip (common random numbers across the tips of a swap)."""
    cell = zlib.crc32(f"{obj}|{float(tilt):g}".encode())
    return int(np.random.SeedSequence([int(base) & 0xFFFFFFFF, cell, int(index)]).generate_state(1)[0])


def candidate_order(base: int, obj: str, tilt: float, n_candidates: int) -> np.ndarray:
    """The order in which cell (``obj``, ``tilt`` in deg) deals the candidates 0 .. n_candidates-1 (a permutation
    seeded by the cell only, the same for every fingertip and worker)."""
    return np.random.default_rng(episode_seed(base, obj, tilt, 2**31)).permutation(n_candidates)


def dealt(order, stable) -> list[int]:
    """The candidates of ``order`` that are in ``stable`` (a fingertip's stable candidate indices), in order:
    episode i of that fingertip starts from element i."""
    keep = set(int(c) for c in stable)
    return [int(c) for c in order if int(c) in keep]

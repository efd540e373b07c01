"""How a grid seeds its episodes and deals its grasps: from (base seed, object, tilt, episode index) only.

Never from worker order, so one process and many processes give identical numbers per episode, and never from
the fingertip, so every fingertip meets the same randomisation and the same grasp-dealing order in a cell
(common random numbers: a swap changes the tip and nothing else, and a preset and its ``KX:KY`` twin give
identical episodes).
"""

from __future__ import annotations

import zlib

import numpy as np

#: How episode seeds are derived (in the journal configuration, so --resume never mixes schemes).
SEEDING = "object|tilt|index (common to every fingertip)"


def episode_seed(base: int, obj: str, tilt: float, index: int) -> int:
    """Seed of one episode from (base seed, object, tilt, index) only: stable across processes and the same for
    every fingertip (common random numbers across the tips of a swap)."""
    cell = zlib.crc32(f"{obj}|{float(tilt):g}".encode())
    return int(np.random.SeedSequence([int(base) & 0xFFFFFFFF, cell, int(index)]).generate_state(1)[0])


def grasp_order(base: int, obj: str, tilt: float, n_grasps: int) -> np.ndarray:
    """The order in which a cell deals its ``n_grasps`` stable grasps to episodes 0, 1, ... (a permutation
    seeded by the cell only, the same for every fingertip and worker)."""
    return np.random.default_rng(episode_seed(base, obj, tilt, 2**31)).permutation(n_grasps)

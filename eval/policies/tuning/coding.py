"""The built-in gait's search space: a CMA-ES vector of O(1) numbers decoded into a :class:`PadGait`.

Zeros decode to the hand-designed starting gait: 1 Hz, finger phases ff 0, mf pi, rf pi/2, th 3 pi/2 (one
finger at a time), 6 mm tangential sweeps, 3 mm press strokes and a 4 mm static squeeze along each pad normal.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..pad_gait import PadGait

#: Length of the CMA-ES search vector.
N_CODE = 17
BASE_PHASE = (0.0, math.pi, 0.5 * math.pi, 1.5 * math.pi)


def decode(z: Sequence[float]) -> PadGait:
    """PadGait from a CMA-ES vector of N_CODE values: frequency (Hz), 4 phases (rad), then per finger the sweep
    a_t, press a_r and squeeze d_r amplitudes (m), each an affine map of its code clipped to a safe range."""
    z = np.asarray(z, dtype=float)
    if z.shape != (N_CODE,):
        raise ValueError(f"code vector has shape {z.shape}; expected ({N_CODE},)")
    c = lambda v, lo, hi: tuple(float(x) for x in np.clip(v, lo, hi))  # noqa: E731
    return PadGait(
        frequency_hz=float(np.clip(1.0 + 0.3 * z[0], 0.2, 2.5)),
        phase=tuple(float(b + x * math.pi / 4) for b, x in zip(BASE_PHASE, z[1:5])),
        a_t=c(0.006 + 0.003 * z[5:9], 0.0, 0.02),
        a_r=c(0.003 + 0.002 * z[9:13], -0.005, 0.01),
        d_r=c(0.004 + 0.002 * z[13:17], -0.004, 0.012),
    )

"""Sliding at the fingertip contacts, measured between two states of an episode (the ramps' slip load).

At one state, every fingertip-object contact's point p (world) is expressed in the object's body frame and in its
fingertip body's frame (the two material points that touch there) with its unit normal n and normal force f_n
(N, :func:`mujoco.mj_contactForce`). At the next state both material points are carried along with their bodies;
their separation r projected off the normal, r - (r . n) n, divided by the time between the states, is that
contact's slip speed (m/s; rolling separates touching points only to second order in the rotation, sliding to
first). The grip's slip speed is the mean over the contacts weighted by f_n (0 without a loaded contact).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np


class SlipMeter:
    """Tracks the fingertip-object contacts of a :class:`eval.sim.scene.Scene` between states of ``data``."""

    def __init__(self, scene, data: mujoco.MjData):
        self.scene, self.data = scene, data
        self._f6 = np.zeros(6)
        self._prev = self._snapshot()

    def _snapshot(self) -> list:
        sc, m, d = self.scene, self.scene.model, self.data
        if d.ncon == 0:
            return []
        keep, _tips, normals = sc.tip_object_rows(d.contact.geom, d.contact.frame)
        ob = sc.obj_body
        Ro, xo = d.xmat[ob].reshape(3, 3), d.xpos[ob]
        out = []
        for i, n in zip(keep.tolist(), normals):
            mujoco.mj_contactForce(m, d, i, self._f6)
            fn = float(self._f6[0])
            if fn <= 0.0:
                continue
            g0, g1 = d.contact.geom[i]
            body = int(m.geom_bodyid[g1 if g0 == sc.obj_geom else g0])
            p = d.contact.pos[i]
            Rb, xb = d.xmat[body].reshape(3, 3), d.xpos[body]
            out.append((body, Ro.T @ (p - xo), Rb.T @ (p - xb), np.array(n), fn))
        return out

    def update(self, dt: float) -> float:
        """The grip's slip speed (m/s) since the previous call (or construction), ``dt`` s ago; then track the
        current contacts."""
        d, ob = self.data, self.scene.obj_body
        num = den = 0.0
        if self._prev:
            Ro, xo = d.xmat[ob].reshape(3, 3), d.xpos[ob]
            for body, po, pb, n, fn in self._prev:
                r = (xo + Ro @ po) - (d.xpos[body] + d.xmat[body].reshape(3, 3) @ pb)
                r = r - float(r @ n) * n
                num += fn * math.sqrt(float(r @ r))
                den += fn
        self._prev = self._snapshot()
        return num / den / dt if den > 0.0 else 0.0

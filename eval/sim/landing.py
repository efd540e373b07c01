"""Contact landing: where on each fingertip the object is touched (tip frame), per episode.

Every control step, each fingertip-object contact point and its normal are expressed in the tip frame of the
fingertip that makes it and classified into the regions of :mod:`fingertips.patch` (designed patch, distal
end, sides, back). A step in which a fingertip touches counts as one unit of that fingertip's contact time,
split evenly over its contacts; fractions are of contact time. The mean contact normal (unit, pointing from
the fingertip into the object, tip frame) says which way the fingertip faces the object.
"""

from __future__ import annotations

import numpy as np

from fingertips.patch import REGIONS, DesignedPatch, classify

#: Contact points kept per episode for contact-density pictures (evenly strided, tip frame, mm, 0.1 mm).
SAMPLES_PER_EPISODE = 48


def landing_summary(
    patch: DesignedPatch,
    steps: np.ndarray,
    tips: np.ndarray,
    points_tip: np.ndarray,
    normals_tip: np.ndarray,
    dt: float,
) -> dict:
    """Landing of one episode from its individual contacts: control-step index ``steps`` (n,), fingertip index
    ``tips`` (n,), contact points (n, 3, m) and normals (n, 3, unit) in that fingertip's tip frame; ``dt`` is
    the control period (s). Returns ``fractions`` (4 fingertips x 4 regions, of each tip's contact time),
    ``contact_time`` (4, s), ``normal`` (4 x 3, mean unit normal, tip frame), ``patch_fraction`` (all tips
    pooled, of all contact time; None without contact) and ``samples`` (k x 4: tip index, x, y, z in mm)."""
    frac = np.zeros((4, len(REGIONS)))
    time = np.zeros(4)
    normal = np.full((4, 3), np.nan)
    if len(tips):
        codes = classify(patch, points_tip)
        key = steps.astype(np.int64) * 4 + tips
        _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
        w = 1.0 / counts[inverse]  # each (step, tip) is one unit of contact time, split over its contacts
        np.add.at(frac, (tips, codes), w)
        time = frac.sum(axis=1)
        frac = np.divide(frac, time[:, None], out=np.zeros_like(frac), where=time[:, None] > 0)
        for k in range(4):
            sel = tips == k
            if sel.any():
                v = (normals_tip[sel] * w[sel, None]).sum(axis=0)
                normal[k] = v / max(np.linalg.norm(v), 1e-12)
    total = float(time.sum())
    pooled = float((frac[:, 0] * time).sum() / total) if total > 0 else None
    idx = np.linspace(0, len(tips) - 1, min(SAMPLES_PER_EPISODE, len(tips))).astype(int) if len(tips) else []
    samples = [[int(tips[i]), *(round(float(v) * 1e3, 1) for v in points_tip[i])] for i in idx]
    return {
        "regions": list(REGIONS),
        "fractions": frac.round(6).tolist(),
        "contact_time": (time * dt).round(6).tolist(),
        "normal": [[None if not np.isfinite(v) else round(float(v), 6) for v in row] for row in normal],
        "patch_fraction": None if pooled is None else round(pooled, 6),
        "samples": samples,
    }


def pooled_landing(summaries: list[dict]) -> dict:
    """Landing over several episodes (their ``landing`` dicts): per-tip region fractions weighted by contact
    time, pooled patch fraction, and total contact time per tip (s)."""
    frac = np.zeros((4, len(REGIONS)))
    time = np.zeros(4)
    for s in summaries:
        if not s:
            continue
        t = np.asarray(s["contact_time"], float)
        frac += np.asarray(s["fractions"], float) * t[:, None]
        time += t
    per_tip = np.divide(frac, time[:, None], out=np.zeros_like(frac), where=time[:, None] > 0)
    total = time.sum()
    return {
        "fractions": per_tip.tolist(),
        "contact_time": time.tolist(),
        "region_fractions": (frac.sum(axis=0) / total).tolist() if total > 0 else [float("nan")] * len(REGIONS),
        "patch_fraction": float(frac[:, 0].sum() / total) if total > 0 else float("nan"),
    }

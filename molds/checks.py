"""Checks run on every mold set (tip frame, m); each failing check raises :class:`MoldError`.

- every part: valid manifold, watertight and consistently wound, one body, fits the print bed;
- minimum wall thickness: rays cast inward from every triangle of every part;
- assembly: parts do not overlap; parts + silicone void + designed openings fill the block;
  the void (the connected empty space around the fingertip, less the sprue and vents) has the
  fingertip skin volume (shrink-scaled) within 0.5 %;
- demolding: undercut-free parting plane (projection test) and cavity face normals vs. pull;
  the parting line stays off the nominal contact patch;
- pour: no trapped air in the pour orientation (voxel flood test from the sprue and vents).
"""

from __future__ import annotations

import manifold3d as m3d
import numpy as np

from fingertips.solid import to_trimesh

from .air import trapped_air
from .assembly import PULL, MoldSet
from .errors import MoldError
from .geometry import box
from .parting import NORMAL_TOL, UNDERCUT_TOL, contact_patch_clearance, face_normal_check, undercut_areas

OVERLAP_TOL = 1e-12  # m^3 (1e-3 mm^3)
VOID_REL_TOL = 0.005
#: Two walls count as opposite (a thin wall) when their normals are more than 145 deg apart.
OPPOSITE_COS = -0.82
#: Print orientation of each part: which tip-frame axis points up on the bed.
PRINT_UP = {"base": 2, "core": 2, "cavity_a": 0, "cavity_b": 0}


class TrappedAirError(MoldError):
    """Air would be trapped; ``pockets`` holds the top point (x, y, z) of each pocket (m)."""

    def __init__(self, msg: str, pockets):
        super().__init__(msg)
        self.pockets = tuple(pockets)


def _tri_normals(verts: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = verts[tris]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    a = np.linalg.norm(n, axis=1)
    return v.mean(axis=1), n / np.maximum(a, 1e-30)[:, None], 0.5 * a


def min_wall_thickness(part: m3d.Manifold, limit: float) -> tuple[float, np.ndarray | None]:
    """Thinnest wall (m) found by casting a ray inward from each triangle's centroid along its
    normal to the first opposite-facing wall (only walls thinner than 2 * limit are resolved).
    Returns (thickness, location of the thinnest spot) — thickness 2 * limit when none is thinner."""
    mesh = part.to_mesh()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    tris = np.asarray(mesh.tri_verts, dtype=np.int64)
    cen, nrm, area = _tri_normals(verts, tris)
    reach = 2.0 * limit
    best, where = reach, None
    keep = area > 1e-13
    for c, n in zip(cen[keep], nrm[keep]):
        o = c - n * 1e-7
        for h in part.ray_cast(list(o), list(o - n * reach)):
            hn = np.asarray(h.normal)
            if float(hn @ n) <= OPPOSITE_COS:
                d = float(np.linalg.norm(np.asarray(h.position) - c))
                if d < best:
                    best, where = d, c
                break
    return best, where


def _mesh_checks(name: str, part: m3d.Manifold) -> dict:
    if part.status() != m3d.Error.NoError or part.is_empty():
        raise MoldError(f"{name} failed to build ({part.status()})")
    tm = to_trimesh(part)
    bodies = len(part.decompose())
    rec = {
        "watertight": bool(tm.is_watertight),
        "winding_consistent": bool(tm.is_winding_consistent),
        "bodies": bodies,
        "volume": float(part.volume()),
        "genus": int(part.genus()),
    }
    if not (rec["watertight"] and rec["winding_consistent"]):
        raise MoldError(f"{name} is not watertight (open or inconsistent edges)")
    if bodies != 1:
        raise MoldError(f"{name} has {bodies} separate bodies; valid: one body")
    return rec


def bed_fit(name: str, part: m3d.Manifold, bed: tuple[float, float, float]) -> dict:
    """Part size on the bed in its print orientation (footprint may turn 90 deg); MoldError if too big."""
    b = part.bounding_box()
    ext = np.array(b[3:]) - np.array(b[:3])
    up = PRINT_UP[name]
    height = float(ext[up])
    foot = sorted(float(e) for i, e in enumerate(ext) if i != up)
    bed_foot = sorted(bed[:2])
    if height > bed[2] or foot[0] > bed_foot[0] or foot[1] > bed_foot[1]:
        size = " x ".join(f"{v * 1e3:.1f}" for v in (*foot[::-1], height))
        raise MoldError(
            f"bed = {' x '.join(f'{v * 1e3:g}' for v in bed)} mm is too small for {name} "
            f"({size} mm as printed); valid: a bed at least that size (--bed-mm)"
        )
    return {"footprint": foot[::-1], "height": height, "up_axis": "xyz"[up]}


def _vol(m: m3d.Manifold) -> float:
    return 0.0 if m.is_empty() else float(m.volume())


def run_checks(ms: MoldSet, air: bool = True) -> dict:
    """Run every check on ``ms`` (raises MoldError on the first failure); returns the results."""
    p, L = ms.params, ms.layout
    out: dict = {"parts": {}}
    for name, part in ms.parts.items():
        rec = _mesh_checks(name, part)
        rec["bed"] = bed_fit(name, part, p.bed)
        t, where = min_wall_thickness(part, p.min_wall)
        rec["min_wall"] = t
        if t < p.min_wall:
            at = ", ".join(f"{v * 1e3:.2f}" for v in where)
            raise MoldError(
                f"{name} of {ms.spec.name!r} has a {t * 1e3:.2f} mm wall at ({at}) mm; "
                f"valid: min wall {p.min_wall * 1e3:g} mm or more (--min-wall-mm, --wall-mm)"
            )
        out["parts"][name] = rec

    # ---- assembly: overlaps (sum of volumes vs. union), fill, void
    solids = m3d.Manifold.batch_boolean(list(ms.parts.values()), m3d.OpType.Add)
    sum_parts = sum(_vol(x) for x in ms.parts.values())
    overlap = sum_parts - _vol(solids)
    out["overlaps"] = {"parts": overlap}
    if overlap > OVERLAP_TOL:
        names = list(ms.parts)
        pairs = [(a, b, _vol(ms.parts[a] ^ ms.parts[b])) for i, a in enumerate(names) for b in names[i + 1 :]]
        a, b, v = max(pairs, key=lambda t: t[2])
        raise MoldError(f"{a} and {b} of {ms.spec.name!r} overlap by {v * 1e9:.3f} mm^3; valid: 0")
    # The silicone void is the component of (block - parts) around the fingertip (with the sprue
    # and vents that open into it); every other component must be a designed opening.
    full = box(L.full_lo, L.full_hi)
    empty = full - solids
    comps = sorted((c for c in empty.decompose() if c.volume() > OVERLAP_TOL), key=lambda c: -c.volume())
    if not comps:
        raise MoldError(f"the mold of {ms.spec.name!r} has no cavity")
    cavity = comps[0]
    v_void = _vol(cavity) - ms.channel_volume
    sol_outer = ms.cavity_shape
    expected = _vol(sol_outer) - _vol(ms.core_blank)
    rel = v_void / expected - 1.0
    cb, sb = np.array(cavity.bounding_box()), np.array(sol_outer.bounding_box())
    around = bool(np.all(cb[:3] <= sb[:3] + 1e-6) and np.all(cb[3:5] >= sb[3:5] - 1e-6))
    out["void"] = {
        "volume": v_void,
        "expected_skin_volume": expected,
        "relative_error": rel,
        "bodies": 1,
        "designed_openings": ms.designed_volume,
        "block_volume": _vol(full),
        "parts_volume": sum_parts,
        "sprue_and_vents": ms.channel_volume,
    }
    out["void"]["fill_residual"] = out["void"]["block_volume"] - sum_parts - v_void - ms.designed_volume
    if not around or abs(rel) > VOID_REL_TOL:
        raise MoldError(
            f"silicone void of {ms.spec.name!r} is {v_void * 1e9:.1f} mm^3 but the skin is "
            f"{expected * 1e9:.1f} mm^3 ({rel * 100:+.2f} %); valid: one void within 0.5 %"
        )
    # With the parts disjoint, block - parts - void - openings = 0 unless an opening is filled
    # (negative) or an undesigned gap is left (positive).
    if abs(out["void"]["fill_residual"]) > OVERLAP_TOL:
        raise MoldError(
            f"parts, silicone and designed openings of {ms.spec.name!r} miss the block volume by "
            f"{out['void']['fill_residual'] * 1e9:+.3f} mm^3; valid: 0"
        )

    # ---- demolding
    x_p = ms.parting_x
    under = float(undercut_areas(sol_outer, np.array([x_p]))[0])
    normals = {}
    for name in ("cavity_a", "cavity_b"):
        normals[name] = _cavity_normal_excess(ms, name)
        if normals[name] > NORMAL_TOL:
            raise MoldError(
                f"{name} of {ms.spec.name!r} has an undercut: a cavity face leans {normals[name]:.3f} "
                f"against its pull direction; valid: <= {NORMAL_TOL}"
            )
    if under > UNDERCUT_TOL:
        raise MoldError(f"parting plane of {ms.spec.name!r} leaves {under * 1e6:.3f} mm^2 of undercut; valid: 0")
    cverts = np.asarray(sol_outer.to_mesh().vert_properties, dtype=np.float64)[:, :3]
    patch = contact_patch_clearance(cverts, ms.spec.contact_point(), p.contact_patch_radius, x_p)
    if patch <= 0:
        raise MoldError(
            f"the parting line of {ms.spec.name!r} crosses the contact patch (by {-patch * 1e3:.2f} mm); "
            f"valid: parting plane dorsal of the patch"
        )
    out["demold"] = {
        "parting_x": x_p,
        "undercut_free_range": list(ms.parting_range),
        "undercut_area": under,
        "max_normal_against_pull": normals,
        "contact_patch_clearance": patch,
        "pull": {k: list(v) for k, v in PULL.items()},
    }

    # ---- pour: trapped air
    if air:
        res = trapped_air(cavity, [(c.x, c.y, c.radius) for c in ms.channels], p.voxel)
        out["air"] = res.to_dict()
        if not res.ok:
            x, y, z = res.pockets[0]
            raise TrappedAirError(
                f"air would be trapped in {ms.spec.name!r} ({res.trapped_voxels} voxels, highest "
                f"at ({x * 1e3:.1f}, {y * 1e3:.1f}, {z * 1e3:.1f}) mm); valid: every pocket vented",
                res.pockets,
            )
    ms.checks = out
    return out


def _cavity_normal_excess(ms: MoldSet, name: str) -> float:
    """Largest normal component along the pull direction over the cavity faces of a half (the
    triangles that came from the fingertip's outer shape)."""
    part = ms.parts[name]
    mesh = part.to_mesh()
    verts = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    tris = np.asarray(mesh.tri_verts, dtype=np.int64)
    cen, nrm, area = _tri_normals(verts, tris)
    # Only triangles leaning against the pull can fail; of those, the cavity faces are the ones
    # lying on the fingertip's outer shape (a short ray across the centroid hits it, normal opposite).
    pull = np.array(PULL[name])
    cand = np.flatnonzero((nrm @ pull > NORMAL_TOL) & (area > 1e-13))
    sel = np.zeros(len(tris), dtype=bool)
    shape = ms.cavity_shape
    d = 1e-6
    for i in cand:
        c, n = cen[i], nrm[i]
        for h in shape.ray_cast(list(c - n * d), list(c + n * d)):
            if float(np.asarray(h.normal) @ n) < -0.999:
                sel[i] = True
                break
    if not sel.any():
        on_shape = (nrm @ pull <= NORMAL_TOL) & (area > 1e-13)
        return float((nrm[on_shape] @ pull).max()) if on_shape.any() else -1.0
    return face_normal_check(verts, tris[sel], np.array(PULL[name]))

"""Structural comparison of a variant with its base, on compiled MuJoCo models: everything except the
tip bodies' geoms and inertials must be equal (joints, ranges, actuators, body poses, other geoms)."""

from __future__ import annotations

import mujoco
import numpy as np

from . import kinematics as kin

_BODY = ("body_parentid", "body_pos", "body_quat", "body_jntnum", "body_dofnum")
_BODY_INERTIAL = ("body_mass", "body_inertia", "body_ipos", "body_iquat")
_JOINT = ("jnt_type", "jnt_bodyid", "jnt_axis", "jnt_pos", "jnt_range", "jnt_limited", "jnt_stiffness")
_DOF = ("dof_damping", "dof_armature", "dof_frictionloss")
_ACT = (
    "actuator_trntype",
    "actuator_trnid",
    "actuator_gear",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_gaintype",
    "actuator_biastype",
    "actuator_dyntype",
    "actuator_ctrlrange",
    "actuator_forcerange",
    "actuator_ctrllimited",
    "actuator_forcelimited",
)
_GEOM = (
    "geom_type",
    "geom_size",
    "geom_pos",
    "geom_quat",
    "geom_contype",
    "geom_conaffinity",
    "geom_condim",
    "geom_friction",
    "geom_solref",
    "geom_solimp",
    "geom_group",
    "geom_dataid",
)


def _names(m: mujoco.MjModel, obj: mujoco.mjtObj, n: int) -> list[str]:
    return [mujoco.mj_id2name(m, obj, i) or "" for i in range(n)]


def _close(a, b, tol: float) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.allclose(a, b, rtol=0.0, atol=tol)


def diff_models(base: mujoco.MjModel, variant: mujoco.MjModel, tol: float = 1e-9) -> list[str]:
    """Differences between ``base`` and ``variant`` outside the tip bodies' geoms/inertials (empty = none)."""
    out: list[str] = []
    for obj, n, what in (
        (mujoco.mjtObj.mjOBJ_BODY, "nbody", "bodies"),
        (mujoco.mjtObj.mjOBJ_JOINT, "njnt", "joints"),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu", "actuators"),
    ):
        nb, nv = _names(base, obj, getattr(base, n)), _names(variant, obj, getattr(variant, n))
        if nb != nv:
            out.append(f"{what} differ: {sorted(set(nb) ^ set(nv)) or 'order'}")
    if out:
        return out
    tips = {base.body(t).id for t in kin.TIP_BODIES}
    keep = np.array([i not in tips for i in range(base.nbody)])
    for attr in _BODY:
        if not _close(getattr(base, attr), getattr(variant, attr), tol):
            out.append(f"{attr} differs")
    for attr in _BODY_INERTIAL:
        if not _close(getattr(base, attr)[keep], getattr(variant, attr)[keep], tol):
            out.append(f"{attr} differs outside the tip bodies")
    for attr in _JOINT + _DOF + _ACT:
        if not _close(getattr(base, attr), getattr(variant, attr), tol):
            out.append(f"{attr} differs")
    gb = [i for i in range(base.ngeom) if base.geom_bodyid[i] not in tips]
    gv = [i for i in range(variant.ngeom) if variant.geom_bodyid[i] not in tips]
    if len(gb) != len(gv) or not np.array_equal(base.geom_bodyid[gb], variant.geom_bodyid[gv]):
        out.append("geoms outside the tip bodies differ in number or placement")
    else:
        for attr in _GEOM:
            if not _close(getattr(base, attr)[gb], getattr(variant, attr)[gv], tol):
                out.append(f"{attr} differs outside the tip bodies")
    return out

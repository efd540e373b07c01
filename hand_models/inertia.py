"""Mass properties of a fingertip from its geometry and materials (tip frame, SI)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import trimesh

import fingertips as ft

from . import kinematics as kin


@dataclass(frozen=True)
class Inertial:
    """Mass (kg), centre of mass (m) and inertia tensor about the centre of mass (kg m^2),
    all in the tip frame."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    def full(self) -> list[float]:
        """MuJoCo ``fullinertia`` order: ixx, iyy, izz, ixy, ixz, iyz (kg m^2, about the com)."""
        i = np.asarray(self.inertia)
        return [float(i[0, 0]), float(i[1, 1]), float(i[2, 2]), float(i[0, 1]), float(i[0, 2]), float(i[1, 2])]

    def to_dict(self) -> dict:
        return {"mass": self.mass, "com": list(self.com), "inertia": [list(r) for r in self.inertia]}


def combine(parts: list[tuple[trimesh.Trimesh, float]]) -> Inertial:
    """Mass properties of solids (mesh in m, density in kg/m^3) combined about their joint com (tip frame)."""
    mass, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for mesh, density in parts:
        m = float(mesh.volume) * density
        c = np.asarray(mesh.center_mass, dtype=float)
        i_c = np.asarray(mesh.moment_inertia, dtype=float) * density  # about c, per unit density -> kg m^2
        mass += m
        first += m * c
        second += i_c + m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))  # about the tip-frame origin
    com = first / mass
    inertia = second - mass * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
    inertia = 0.5 * (inertia + inertia.T)
    return Inertial(mass, tuple(float(v) for v in com), tuple(tuple(float(v) for v in r) for r in inertia))


@functools.lru_cache(maxsize=64)
def tip_inertial(spec: ft.FingertipSpec) -> Inertial:
    """Mass properties of the fingertip ``spec`` in its tip frame: skin (``spec.skin_density``) plus
    core (``spec.core_density``) for cast tips; the outer shape at ``kinematics.STOCK_TIP_DENSITY``
    (the density that gives the stock tip the URDF's 16.8 g) for the stock tip."""
    meshes = ft.build(spec).meshes()
    if spec.kind == "stock":
        return combine([(meshes["outer"], kin.STOCK_TIP_DENSITY)])
    return combine([(meshes["skin"], spec.skin_density), (meshes["core"], spec.core_density)])

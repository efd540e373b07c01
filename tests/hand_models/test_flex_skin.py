"""The flex skin's structured volume mesh of the pad (hand_models.flex_skin)."""

import numpy as np
import pytest
import trimesh

import fingertips as ft
from fingertips.solid import to_trimesh
from hand_models.errors import HandModelError
from hand_models.flex_skin import FlexSkinSpec, graded, skin_mesh


def test_graded_spacing_is_fine_at_the_centre_and_exact_at_the_ends():
    x = graded(-0.011, 0.0095, 0.0, 0.0007, 0.003, 1.5)
    assert x[0] == -0.011 and x[-1] == 0.0095 and 0.0 in x
    d = np.diff(x)
    assert (d > 0).all()
    assert np.allclose(d[np.abs(x[:-1] + d / 2) < 0.0025], 0.0007)
    assert d.max() < 0.005


@pytest.mark.parametrize("name", ["aligned", "sphere"])
def test_pad_mesh_fills_core_face_to_designed_surface(name):
    tip = ft.preset(name)
    mesh = skin_mesh(tip)
    ny, nz, nl = mesh.shape
    v = mesh.vertices.reshape(ny, nz, nl, 3)
    a, b, c, d = (mesh.vertices[mesh.tets[:, k]] for k in range(4))
    vol = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0
    assert (vol > 0).all()  # every tet positively oriented
    # pinned: exactly the layer on the core's palmar face
    assert np.allclose(v[:, :, 0, 0], tip.core.x_max) and mesh.pinned.reshape(ny, nz, nl)[:, :, 0].all()
    assert not mesh.pinned.reshape(ny, nz, nl)[:, :, 1:].any()
    # the top layer lies on the design's outer surface (the built solid, not the formula)
    outer = to_trimesh(ft.build(tip).outer)
    _, dist, _ = trimesh.proximity.closest_point(outer, v[:, :, -1].reshape(-1, 3))
    assert dist.max() < 5e-5
    # the volume: the slab between the core face and that surface (trapezoid rule on the grid)
    ys, zs = v[:, 0, 0, 1], v[0, :, 0, 2]
    assert abs(mesh.volume() - np.trapezoid(np.trapezoid(v[:, :, -1, 0] - tip.core.x_max, zs, axis=1), ys)) < (
        0.01 * mesh.volume()
    )
    assert mesh.mass.sum() == pytest.approx(tip.skin_density * mesh.volume())


def test_bad_material_and_stock_are_refused():
    with pytest.raises(HandModelError, match="poisson = 0.5"):
        FlexSkinSpec(poisson=0.5)
    with pytest.raises(HandModelError, match="stock"):
        skin_mesh(ft.preset("stock"))

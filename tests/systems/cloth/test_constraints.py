"""Constraint construction and the bending gradient."""

import numpy as np
import pytest

from systems.cloth.constraints import SHEAR, STRETCH, dihedral_angles
from systems.cloth.folding import fold_layout
from systems.cloth.garments import GARMENTS
from systems.cloth.kernels import dihedral_and_gradient
from systems.cloth.mesh import grid_mesh
from systems.cloth.model import build_model


def _full_gradient(x):
    th, gcx, gcy, gcz, gdx, gdy, gdz, sc, sd = dihedral_and_gradient(x, 0, 1, 2, 3)
    gc, gd = np.array([gcx, gcy, gcz]), np.array([gdx, gdy, gdz])
    return th, np.array([-(1 - sc) * gc - (1 - sd) * gd, -sc * gc - sd * gd, gc, gd])


def test_bending_gradient_matches_finite_differences():
    rng = np.random.default_rng(1)
    for _ in range(10):
        x = rng.normal(size=(4, 3))
        th, g = _full_gradient(x)
        assert th == pytest.approx(dihedral_angles(x, np.array([[0, 1, 2, 3]]))[0])
        num = np.zeros((4, 3))
        for k in range(4):
            for q in range(3):
                e = np.zeros((4, 3))
                e[k, q] = 1e-6
                num[k, q] = (_full_gradient(x + e)[0] - _full_gradient(x - e)[0]) / 2e-6
        assert np.allclose(num, g, atol=1e-6)


def test_flat_quad_has_zero_angle_and_sign_follows_the_fold():
    x = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0]], dtype=float)
    assert _full_gradient(x)[0] == pytest.approx(0.0)
    up, down = x.copy(), x.copy()
    up[3, 2], down[3, 2] = 0.5, -0.5
    assert _full_gradient(up)[0] * _full_gradient(down)[0] < 0


def test_grid_constraints_cover_every_edge_and_interior_hinge():
    model = build_model([GARMENTS["osawa_rectangle"]])
    mesh = model.mesh
    assert len(model.distance.i) == len(mesh.edges())
    assert set(np.unique(model.distance.kind)) == {STRETCH, SHEAR}
    t = mesh.triangles
    half = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    interior_edges = np.count_nonzero(np.unique(half, axis=0, return_counts=True)[1] == 2)
    assert len(model.bending.quads) == interior_edges
    assert np.allclose(model.bending.rest_angle, 0.0)
    assert np.all(model.distance.compliance > 0) and np.all(model.bending.compliance > 0)


def test_compliance_is_resolution_independent_for_a_grid():
    coarse = build_model([GARMENTS["towel"]])
    from dataclasses import replace

    fine = build_model([replace(GARMENTS["towel"], spacing_m=0.5 / 47)])
    # interior stretch edges: α = c · 3 L² / (A1 + A2) = 3 c for a square grid
    for m in (coarse, fine):
        d = m.distance
        interior = d.compliance[d.kind == STRETCH]
        assert np.median(interior) == pytest.approx(3 * 2.5e-4, rel=1e-6)


def test_fold_layout_keeps_edge_lengths():
    mesh = grid_mesh(0.4, 0.3, 21, 16)
    xy, z = mesh.uv.copy(), np.zeros(mesh.n_particles)
    xy, z, _ = fold_layout(xy, z, np.array([0.05, 0.0]), np.array([1.0, 0.0]), 0.005)
    xy, z, _ = fold_layout(xy, z, np.array([0.0, 0.02]), np.array([0.0, -1.0]), 0.005)
    e = mesh.edges()
    p = np.column_stack([xy, z])
    before = np.linalg.norm(mesh.rest_positions[e[:, 0]] - mesh.rest_positions[e[:, 1]], axis=1)
    after = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    strain = np.abs(after / before - 1)
    # each layer is folded isometrically; only edges that span a hinge (whose radius is
    # below the particle spacing) become chords of it, and the first fold's hinge is
    # sheared where the second fold wraps its two layers around different radii
    assert np.mean(strain < 1e-6) > 0.8
    assert strain.max() < 1.0
    assert z.max() == pytest.approx(0.03, abs=1e-3)  # 4 layers: 0, 2r, 4r, 6r

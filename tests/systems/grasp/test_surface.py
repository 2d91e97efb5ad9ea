"""MLS smoothing, normals, spherical angles and the convexity map on known surfaces."""

import math

import numpy as np
import pytest

from systems.grasp import surface as mut
from systems.grasp.cloud import depth_to_points
from tests.systems.grasp import scenes

D = 0.8
UP_C = np.array([0.0, 0.0, -1.0])


def _grid(h, spacing=0.004, noise=0.0, seed=0, half=0.1):
    return scenes.grid_from_heights(h, half_x=half, half_y=half, spacing=spacing, distance_m=D,
                                    noise_m=noise, seed=seed)


def test_tilted_plane_normals_exact():
    slope = 0.3
    grid = _grid(lambda x, y: slope * x)
    for order in (1, 2):
        surf = mut.mls_smooth(grid, UP_C, radius_m=0.015, order=order)
        n_true_W = np.array([-slope, 0.0, 1.0]) / math.hypot(slope, 1.0)
        n_true_C = n_true_W * np.array([1.0, -1.0, -1.0])  # R_WCᵀ n
        inner = surf.normals[5:-5, 5:-5].reshape(-1, 3)
        assert np.allclose(inner, n_true_C, atol=1e-9)
        assert np.allclose(surf.points[5:-5, 5:-5], grid[5:-5, 5:-5], atol=1e-9)


def test_mls_reduces_noise_and_quadric_fits_curvature():
    noise = 0.002
    grid = _grid(lambda x, y: 0 * x, noise=noise, seed=1)
    for order, factor in ((1, 0.4), (2, 0.6)):
        surf = mut.mls_smooth(grid, UP_C, radius_m=0.02, order=order)
        residual = surf.points[..., 2] - D
        assert np.nanstd(residual) < factor * noise
    # A paraboloid: the order-2 projection stays on it, order 1 cuts under the curvature.
    k = 4.0

    def bowl(x, y):
        return -k * (x**2 + y**2)

    g = _grid(bowl)
    err = {}
    for order in (1, 2):
        s = mut.mls_smooth(g, UP_C, radius_m=0.02, order=order)
        p_W = s.points * np.array([1.0, -1.0, -1.0]) + np.array([0, 0, D])
        err[order] = np.nanmax(np.abs(p_W[5:-5, 5:-5, 2] - bowl(p_W[5:-5, 5:-5, 0],
                                                               p_W[5:-5, 5:-5, 1])))
    assert err[2] < 1e-5 < err[1]


def test_grid_and_kdtree_neighbourhoods_agree():
    grid = _grid(scenes.ridge_fn(0.02, 0.02, 0.4), spacing=0.005, half=0.06)
    a = mut.mls_smooth(grid, UP_C, radius_m=0.012, order=2, window_px=7)
    b = mut.mls_smooth(grid, UP_C, radius_m=0.012, order=2, neighbors="kdtree")
    inner = (slice(4, -4), slice(4, -4))
    assert np.allclose(a.normals[inner], b.normals[inner], atol=1e-6)
    assert np.allclose(a.points[inner], b.points[inner], atol=1e-8)


def test_spherical_angles():
    n = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    phi, theta = mut.spherical_angles(n)
    assert np.allclose(phi, [-math.pi / 2, 0.0, 0.0, math.pi / 2])
    assert np.allclose(theta, [math.pi / 2, 0.0, math.pi / 2, math.pi / 2])
    # Half-bin offset: the camera-facing normal's angles fall mid-bin, so tiny noise does not
    # split a plane over bins.
    eps = 1e-3
    nn = np.array([[eps, eps, -1.0], [-eps, -eps, -1.0]])
    nn /= np.linalg.norm(nn, axis=1, keepdims=True)
    p, t = mut.spherical_angles(nn)
    lab = mut.angle_bin_labels(p, t, (64, 64), ((-math.pi, math.pi), (0, math.pi)))
    assert lab[0] == lab[1]
    lab0 = mut.angle_bin_labels(p, t, (64, 64), ((-math.pi, math.pi), (0, math.pi)),
                                offset_half_bin=False)
    assert lab0[0] != lab0[1]


def test_convexity_of_plane_ridge_and_valley():
    flat = mut.mls_smooth(_grid(lambda x, y: 0.2 * x + 0.1 * y), UP_C, radius_m=0.012)
    assert not mut.convexity_map(flat.points, flat.normals).any()
    ridge_h = scenes.ridge_fn(0.03, 0.01, 0.0)
    ridge = mut.mls_smooth(_grid(ridge_h), UP_C, radius_m=0.012)
    convex = mut.convexity_map(ridge.points, ridge.normals)
    p_W = ridge.points * np.array([1, -1, -1]) + np.array([0, 0, D])
    crest = np.abs(p_W[..., 1]) < 0.003
    assert convex[5:-5][crest[5:-5]].mean() > 0.9
    assert not convex[np.abs(p_W[..., 1]) > 0.05].any()  # the flat part
    valley = mut.mls_smooth(_grid(lambda x, y: -ridge_h(x, y)), UP_C, radius_m=0.012)
    vconv = mut.convexity_map(valley.points, valley.normals)
    assert not vconv[5:-5][crest[5:-5]].any()


def test_pinhole_grid_normals_face_up():
    depth = np.full((40, 50), 0.9, dtype=np.float32)
    grid = depth_to_points(depth, scenes.PICO.__class__(50, 40, 100.0, 100.0, 24.5, 19.5))
    surf = mut.mls_smooth(grid, UP_C, radius_m=0.02)
    assert np.allclose(surf.normals[surf.valid], [0, 0, -1], atol=1e-9)


def test_bad_inputs():
    g = _grid(lambda x, y: 0 * x)
    with pytest.raises(ValueError, match="radius_m"):
        mut.mls_smooth(g, UP_C, radius_m=-1)
    with pytest.raises(ValueError, match="order"):
        mut.mls_smooth(g, UP_C, radius_m=0.01, order=3)
    with pytest.raises(ValueError, match="window_px"):
        mut.mls_smooth(g, UP_C, radius_m=0.01, window_px=4)
    with pytest.raises(ValueError, match="grid"):
        mut.mls_smooth(g[..., :2], UP_C, radius_m=0.01)
    with pytest.raises(ValueError, match="points and normals"):
        mut.convexity_map(g, g[:-1])

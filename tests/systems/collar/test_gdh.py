"""Geodesic distances by fast marching and the Geodesic-Depth Histogram (Ramisa §II-A) on
constructed depth patches whose answer is known: a flat patch, a step, a ridge, holes."""

import math

import numpy as np
import pytest

from systems.collar import gdh as mut
from systems.collar.geodesic import geodesic_distances, smooth_depth, surface_step_cost
from systems.collar.grid import dense_grid
from systems.collar.params import FeatureParams

P = FeatureParams()  # 33 × 33 patches, f = 525 px, 5 mm depth bins
R = P.patch_radius_px
Z = 1.0  # patch depth [m]
YY, XX = np.mgrid[-R : R + 1, -R : R + 1]
EUCLID = np.hypot(YY, XX)


def gdh_of(depth_patch):
    return mut.patch_gdh(depth_patch, surface_step_cost(depth_patch, P.focal_px), P)


def test_flat_patch_one_depth_bin_spread_by_geodesic_distance():
    h = gdh_of(np.full((2 * R + 1, 2 * R + 1), Z)).reshape(P.gdh_geodesic_bins,
                                                             P.gdh_depth_bins)
    assert h.shape == (11, 8) and h.sum() == pytest.approx(1.0)
    zero_bin = (P.gdh_depth_bins - 1) // 2
    depth_marginal = h.sum(axis=0)
    assert depth_marginal[zero_bin] == pytest.approx(1.0)  # all mass in the d_i − d_p = 0 bin
    # on a flat patch geodesic = Euclidean pixel distance: the geodesic marginal is the
    # histogram of the pixels' distances from the centre
    expected = np.histogram(np.minimum(EUCLID, mut.geodesic_bin_edges(P)[-1] - 1e-9),
                            bins=mut.geodesic_bin_edges(P))[0] / EUCLID.size
    assert np.abs(h.sum(axis=1) - expected).max() < 0.02
    assert (h.sum(axis=1) > 0.01).sum() == 11  # spread over every geodesic bin


def test_flat_geodesic_distances_are_euclidean():
    g = geodesic_distances(np.ones((2 * R + 1, 2 * R + 1)), (R, R))
    assert g[R, R] == 0.0
    assert np.abs(g - EUCLID).max() < 0.5  # fast marching's first-order error near the source
    assert g[R, R + 10] == pytest.approx(10.0, abs=0.1)


def test_step_raises_geodesic_distance_across_it_only():
    step_m = 0.02
    patch = np.full((2 * R + 1, 2 * R + 1), Z)
    patch[:, R + 4 :] = Z - step_m  # a fold edge 4 px right of the centre, 2 cm higher
    g = geodesic_distances(surface_step_cost(patch, P.focal_px), (R, R))
    same_side = XX <= 2
    assert np.abs(g[same_side] - EUCLID[same_side]).max() < 0.6
    across = XX >= 6
    rise_px = step_m * P.focal_px / Z  # 10.5 px of surface
    assert (g[across] - EUCLID[across]).min() > 0.7 * rise_px
    assert (g[across] - EUCLID[across]).max() < 1.3 * rise_px
    # in the histogram: the raised side sits 4 bins (2 cm / 5 mm) nearer than the centre and
    # the mass moves to longer geodesic distances than on the flat patch
    h = gdh_of(patch).reshape(11, 8)
    flat = gdh_of(np.full_like(patch, Z)).reshape(11, 8)
    zero_bin = (P.gdh_depth_bins - 1) // 2
    assert h.sum(axis=0)[0] == pytest.approx((XX >= 4).mean(), abs=1e-9)  # clipped: −4 → 0
    assert h.sum(axis=0)[zero_bin] == pytest.approx((XX < 4).mean(), abs=1e-9)
    centers = 0.5 * (mut.geodesic_bin_edges(P)[1:] + mut.geodesic_bin_edges(P)[:-1])
    assert (h.sum(axis=1) @ centers) > (flat.sum(axis=1) @ centers) + 2.0


def test_ridge_fold_raises_geodesic_over_euclidean():
    patch = Z - 0.015 * np.exp(-((XX - 6) ** 2) / (2 * 2.0**2))  # a fold 6 px right
    g = geodesic_distances(surface_step_cost(patch, P.focal_px), (R, R))
    beyond = XX >= 12
    assert (g[beyond] / EUCLID[beyond]).min() > 1.2
    before = XX <= -2  # the fold's flank is 8 px away: nearly flat there
    assert (g[before] - EUCLID[before]).max() < 0.6


def test_holes_are_impassable():
    cost = np.ones((2 * R + 1, 2 * R + 1))
    cost[:, R + 3] = np.nan  # a wall of missing depth ...
    cost[0, R + 3] = 1.0  # ... with a gap in the top row
    g = geodesic_distances(cost, (R, R))
    assert np.isnan(g[5, R + 3])
    # the pixel right behind the wall is reached around it, through the gap
    assert g[R, R + 5] > R + math.hypot(R, 2) - 1.0
    walled = cost.copy()
    walled[0, R + 3] = np.nan
    g2 = geodesic_distances(walled, (R, R))
    assert np.isnan(g2[:, R + 4 :]).all() and np.isfinite(g2[:, : R + 3]).all()


def test_patch_gdh_none_without_depth_and_dense_validity():
    patch = np.full((2 * R + 1, 2 * R + 1), Z)
    patch[R, R] = np.nan
    assert gdh_of(patch) is None
    half = np.full_like(patch, Z)
    half[:, : R + 3] = np.nan
    half[R, R] = Z
    assert gdh_of(half) is None  # less than half the patch has depth
    depth = np.full((80, 90), Z)
    depth[:, :40] = np.nan
    grid = dense_grid(depth.shape, P)
    desc, valid = mut.dense_gdh(depth, grid, P)
    assert desc.shape == (grid.size, 88)
    cols = grid.points_rc()[:, 1]
    assert not valid[cols < 40].any() and valid[cols >= 40 + R].all()
    assert np.allclose(desc[valid].sum(axis=1), 1.0) and (desc[~valid] == 0).all()


def test_smooth_depth_keeps_holes_and_planes():
    yy, xx = np.mgrid[0:30, 0:40]
    plane = 1.0 + 0.001 * xx + 0.002 * yy
    plane[10, 10] = np.nan
    out = smooth_depth(plane, 1.0)
    assert np.isnan(out[10, 10]) and np.isfinite(np.delete(out.ravel(), 10 * 40 + 10)).all()
    far = np.hypot(yy - 10, xx - 10) > 5  # normalised convolution is exact on a plane,
    interior = far & (yy >= 4) & (yy < 26) & (xx >= 4) & (xx < 36)  # away from holes
    assert np.abs(out - plane)[interior].max() < 1e-9
    assert np.nanmax(np.abs(out - plane)[4:26, 4:36]) < 1e-3  # the hole biases a little

"""Ramisa's wrinkledness (§II-D, eq. 5–7) on constructed depth images."""

import math

import numpy as np
import pytest

from systems.grasp import wrinkledness as mut
from systems.grasp.cloud import CameraIntrinsics
from systems.grasp.types import STATUS_EMPTY_INPUT, STATUS_FLAT, STATUS_OK
from tests.systems.grasp import scenes

K = CameraIntrinsics(120, 90, 150.0, 150.0, 59.5, 44.5)
D = 0.7


def depth_of(h):
    return scenes.render_depth(h, K, D, z_min=D - 0.1, z_max=D + 0.01, step=0.0005)


def test_spherical_angles_eq5():
    n = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -1.0]])
    phi, theta = mut.normal_spherical_angles(n)
    assert np.allclose(phi, [0.0, math.pi / 2, math.pi / 2, math.pi])
    assert np.allclose(theta[1:3], [0.0, math.pi / 2])


def test_flat_plane_zero_and_ridge_high():
    flat = mut.wrinkledness_map(depth_of(lambda x, y: 0 * x), K)
    assert np.nanmax(flat) == pytest.approx(0.0, abs=1e-12)
    w = mut.wrinkledness_map(depth_of(scenes.ridge_fn(0.03, 0.01, 0.0, length=0.12)), K)
    # The ridge runs along the image's rows through its centre.
    on = w[40:50, 40:80]
    off = w[:8, :]
    assert np.nanmean(on) > 1.0 and np.nanmax(off) < 1e-9
    assert np.nanmax(w) <= math.log(64) + 1e-9
    peak = mut.highest_wrinkledness_point(w)
    assert abs(peak.row - 44.5) < 10 and 20 < peak.col < 100
    inside = mut.highest_wrinkledness_point(w, (0, 20, 0, 120))
    assert inside.row < 20 and inside.value <= peak.value


def test_window_edge_cases():
    w = np.full((10, 10), np.nan)
    assert mut.highest_wrinkledness_point(w) is None
    w[3, 7] = 2.0
    assert mut.highest_wrinkledness_point(w) == mut.WrinklednessPeak(3, 7, 2.0)
    with pytest.raises(ValueError, match="window"):
        mut.highest_wrinkledness_point(w, (5, 5, 0, 10))
    with pytest.raises(ValueError, match="wrinkledness"):
        mut.highest_wrinkledness_point(np.zeros(5))


def test_mask_limits_the_histograms():
    depth = depth_of(scenes.ridge_fn(0.03, 0.01, 0.0, length=0.12))
    mask = np.zeros(depth.shape, bool)
    mask[:, :30] = True  # the ridge's far-left end only
    w = mut.wrinkledness_map(depth, K, mask=mask)
    assert np.isnan(w[:, 30:]).all() and np.isfinite(w[:, :30]).any()


def test_grasp_candidates():
    depth = depth_of(scenes.ridge_fn(0.03, 0.01, 0.0, length=0.12))
    r = mut.select_grasps_wrinkledness(depth, K, X_WC=scenes.X_WC(D))
    assert r.status == STATUS_OK
    best = r.candidates[0]
    assert abs(best.position_m[1]) < 0.02  # on the ridge (world y ≈ 0)
    assert np.allclose(best.rotation_matrix[:, 2], [0, 0, -1])
    scores = [c.score for c in r.candidates]
    assert scores == sorted(scores, reverse=True) and 0 < scores[0] <= 1
    r = mut.select_grasps_wrinkledness(depth_of(lambda x, y: 0 * x), K)
    assert r.status == STATUS_FLAT
    r = mut.select_grasps_wrinkledness(np.full(depth.shape, np.nan), K)
    assert r.status == STATUS_EMPTY_INPUT
    with pytest.raises(ValueError, match="depth"):
        mut.select_grasps_wrinkledness(depth[:10], K)
    with pytest.raises(ValueError, match="window_px"):
        mut.WrinklednessParams(window_px=30)

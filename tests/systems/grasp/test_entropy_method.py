"""The whole point-cloud method on constructed bins and garments, and on a real capture."""

import math
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.grasp import entropy_method as mut
from systems.grasp.cloud import depth_to_points, read_organized_pcd
from systems.grasp.types import STATUS_EMPTY_INPUT, STATUS_FLAT, STATUS_NO_BIN, STATUS_OK
from tests.systems.grasp import scenes

D = 0.8
X_WC = scenes.X_WC(D)
BOX = scenes.Box()
REAL = Path(__file__).resolve().parents[4] / "shared" / "data" / "real" / "textiles"


def bin_scene(cloth=None, spacing=0.004, noise=0.0, seed=0):
    return scenes.grid_from_heights(BOX.height_fn(cloth), half_x=0.3, half_y=0.22,
                                    spacing=spacing, distance_m=D, noise_m=noise, seed=seed)


def to_world(p_C):
    return p_C @ X_WC[:3, :3].T + X_WC[:3, 3]


def ridge_distance(p_W, angle, through):
    d = np.array([math.cos(angle), math.sin(angle)])
    q = np.asarray(p_W)[..., :2] - np.asarray(through)
    return np.abs(q @ np.array([-d[1], d[0]])), q @ d


def x_angle_deg(R, angle):
    x = R[:2, 0] / np.linalg.norm(R[:2, 0])
    return math.degrees(math.acos(min(1.0, abs(x @ np.array([math.cos(angle), math.sin(angle)])))))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_ridge_is_found_as_one_wrinkle(seed):
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, math.pi)
    through = rng.uniform(-0.05, 0.05, 2)
    ridge = scenes.ridge_fn(0.05, 0.015, angle, through=through, length=0.2)
    pl = mut.entropy_pipeline(bin_scene(ridge), X_WC=X_WC)
    r = pl.result
    assert r.status == STATUS_OK, r.reason
    assert len(r.candidates) == 1 and len(pl.curves) == 1
    best = r.candidates[0]
    # The frame: x along the ridge within 5°, z = x × y pointing down, orthonormal.
    assert x_angle_deg(best.rotation_matrix, angle) < 5.0
    R = best.rotation_matrix
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9)
    assert np.allclose(R[:, 2], [0, 0, -1], atol=1e-9)
    assert np.allclose(np.cross(R[:, 0], R[:, 1]), R[:, 2], atol=1e-9)
    # On the ridge: near its crest line, within its length, at cloth height.
    across, along = ridge_distance(best.position_m, angle, through)
    assert across < 0.01 and abs(along) < 0.1
    assert BOX.bottom + 0.03 < best.position_m[2] < BOX.bottom + 0.055
    # The curve follows the ridge.
    curve_W = to_world(pl.curves[0].points)
    c_across, c_along = ridge_distance(curve_W, angle, through)
    assert c_across.max() < 0.012 and np.ptp(c_along) > 0.1
    # High entropy along the ridge, none on the flat floor far from it.
    p_W = to_world(pl.surface.points)
    pix_across, pix_along = ridge_distance(p_W, angle, through)
    crest = (pix_across < 0.005) & (np.abs(pix_along) < 0.08)
    far = pix_across > 0.08
    e = pl.normalized_entropy
    assert np.nanmean(e[crest]) > 0.6
    assert np.nanmax(e[far & np.isfinite(e)]) < 0.05
    assert best.pixel_rc is not None and pl.graspable[best.pixel_rc]


def test_unweighted_entropy_is_also_highest_on_the_ridge():
    ridge = scenes.ridge_fn(0.05, 0.015, 0.7, length=0.2)
    params = mut.EntropyGraspParams(weighted=False)
    pl = mut.entropy_pipeline(bin_scene(ridge), X_WC=X_WC, params=params)
    assert pl.result.status == STATUS_OK
    pix_across, pix_along = ridge_distance(to_world(pl.surface.points), 0.7, (0, 0))
    e = pl.normalized_entropy
    near = (pix_across < 0.02) & (np.abs(pix_along) < 0.08)
    far = pix_across > 0.1
    assert np.nanmean(e[near]) > 3 * np.nanmean(e[far])
    assert x_angle_deg(pl.result.candidates[0].rotation_matrix, 0.7) < 5.0


def test_convexity_restricted_entropy_fewer_points_same_maximum():
    ridge = scenes.ridge_fn(0.05, 0.015, 2.1, through=(0.03, 0.02), length=0.2)
    grid = bin_scene(ridge)
    full = mut.entropy_pipeline(grid, X_WC=X_WC)
    conv = mut.entropy_pipeline(grid, X_WC=X_WC,
                                params=mut.EntropyGraspParams(convex_only=True))
    assert conv.result.status == STATUS_OK
    assert 0 < conv.evaluated_points < 0.25 * full.evaluated_points
    assert conv.evaluated_points == int(full.convex.sum())
    argmax = [np.unravel_index(np.nanargmax(p.normalized_entropy), p.grid.shape[:2])
              for p in (full, conv)]
    p_max = [to_world(p.surface.points[a]) for p, a in zip((full, conv), argmax, strict=True)]
    assert np.linalg.norm(p_max[0] - p_max[1]) < 0.015
    a, b = full.result.candidates[0], conv.result.candidates[0]
    assert np.linalg.norm(a.position_m - b.position_m) < 0.015
    assert x_angle_deg(b.rotation_matrix, 2.1) < 5.0


def test_grasps_ordered_by_distance_from_the_bin_border():
    # A tall wrinkle near a wall (higher entropy score) and a lower one in the middle.
    near_wall = scenes.ridge_fn(0.06, 0.015, 0.0, through=(0.0, 0.13), length=0.2)
    central = scenes.ridge_fn(0.045, 0.015, math.pi / 2, through=(0.05, 0.0), length=0.16)

    def cloth(x, y):
        return np.maximum(near_wall(x, y), central(x, y))

    params = mut.EntropyGraspParams(entropy_threshold=0.3)
    r = mut.select_grasps_entropy(bin_scene(cloth), X_WC=X_WC, params=params)
    assert r.status == STATUS_OK and len(r.candidates) == 2
    first, second = r.candidates
    assert abs(first.position_m[1]) < 0.05  # the central one first
    assert second.position_m[1] > 0.1
    assert first.border_distance_m > second.border_distance_m
    assert second.score >= first.score  # so the order is not the score's
    assert r.maps.labels[first.pixel_rc] == 1 and r.maps.labels[second.pixel_rc] == 2
    # Distances from the rim (centre line) as constructed.
    rim_y = BOX.size_y / 2 - BOX.wall / 2
    assert second.border_distance_m == pytest.approx(rim_y - second.position_m[1], abs=0.01)


def test_flat_garment_empty_bin_and_table_give_flat():
    slab = scenes.ridge_fn(0.0, 1.0, 0.0)  # no cloth

    def garment(x, y):  # a 4 mm thick flat garment on part of the floor
        return np.where((np.abs(x) < 0.12) & (np.abs(y) < 0.08), 0.004, 0.0)

    for cloth in (slab, garment):
        r = mut.select_grasps_entropy(bin_scene(cloth, noise=0.002), X_WC=X_WC)
        assert r.is_empty and r.status == STATUS_FLAT
        assert "flat" in r.reason and r.maps is not None
    table = scenes.grid_from_heights(garment, half_x=0.3, half_y=0.2, spacing=0.004,
                                     distance_m=D)
    r = mut.select_grasps_entropy(table, X_WC=X_WC)
    assert r.status == STATUS_FLAT


def test_empty_and_nan_inputs_give_empty_results():
    r = mut.select_grasps_entropy(np.zeros((0, 3)))
    assert r.status == STATUS_EMPTY_INPUT and "empty cloud" in r.reason
    r = mut.select_grasps_entropy(o3d.geometry.PointCloud())
    assert r.status == STATUS_EMPTY_INPUT
    depth = np.full((171, 224), np.nan, np.float32)
    r = mut.select_grasps_entropy(depth_to_points(depth, scenes.PICO), X_WC=X_WC)
    assert r.status == STATUS_EMPTY_INPUT and "NaN" in r.reason
    assert r.candidates == () and r.best is None


def test_required_bin_missing():
    ridge = scenes.ridge_fn(0.05, 0.015, 0.3, length=0.2)
    table = scenes.grid_from_heights(ridge, half_x=0.3, half_y=0.2, spacing=0.004, distance_m=D)
    r = mut.select_grasps_entropy(table, X_WC=X_WC,
                                  params=mut.EntropyGraspParams(require_bin=True))
    assert r.status == STATUS_NO_BIN and r.reason.startswith("no bin")
    r = mut.select_grasps_entropy(table, X_WC=X_WC)  # the scene fallback still finds it
    assert r.status == STATUS_OK
    assert x_angle_deg(r.candidates[0].rotation_matrix, 0.3) < 5.0


def test_unorganized_and_open3d_inputs():
    ridge = scenes.ridge_fn(0.05, 0.015, 1.0, length=0.2)
    grid = bin_scene(ridge)
    organized = mut.select_grasps_entropy(grid, X_WC=X_WC)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(grid.reshape(-1, 3)))
    same = mut.select_grasps_entropy(cloud, X_WC=X_WC, shape=grid.shape[:2])
    assert np.allclose(same.candidates[0].position_m, organized.candidates[0].position_m)
    raster = mut.select_grasps_entropy(grid.reshape(-1, 3), X_WC=X_WC)
    assert raster.status == STATUS_OK
    best = raster.candidates[0]
    assert best.pixel_rc is None
    assert x_angle_deg(best.rotation_matrix, 1.0) < 5.0
    assert np.linalg.norm(best.position_m - organized.candidates[0].position_m) < 0.03


def test_pinhole_frame_timing_and_steps():
    ridge = scenes.ridge_fn(0.05, 0.015, 0.5, length=0.2)
    depth = scenes.render_depth(BOX.height_fn(ridge), scenes.PICO, D, z_min=0.45,
                                z_max=D + 0.02, step=0.002)
    rng = np.random.default_rng(0)
    depth = depth + 0.01 * depth * rng.standard_normal(depth.shape)  # Pico Flexx: 1 %
    grid = depth_to_points(depth, scenes.PICO)
    results = [mut.select_grasps_entropy(grid, X_WC=X_WC) for _ in range(3)]
    r = results[-1]
    assert r.status == STATUS_OK
    assert x_angle_deg(r.candidates[0].rotation_matrix, 0.5) < 5.0
    steps = {"downsample", "segmentation", "mls", "convexity", "depth_map", "entropy",
             "curves", "poses", "total"}
    assert steps <= set(r.timings_s)
    # A loose bound (the benchmark measures the 100 ms aim); catches a per-point Python loop.
    assert min(x.timings_s["total"] for x in results) < 0.5


def test_real_textile_capture():
    path = REAL / "towel01_1_fold.pcd"
    assert path.exists(), f"{path} not present (shared/ must lie beside the checkout)"
    grid, _ = read_organized_pcd(path)
    assert grid.shape == (480, 640, 3)
    pl = mut.entropy_pipeline(grid)
    r = pl.result
    if r.is_empty:
        assert r.reason and r.status != STATUS_OK
        return
    pts = grid[np.all(np.isfinite(grid), axis=-1)]
    for c in r.candidates:
        assert np.all(np.isfinite(c.position_m)) and np.all(np.isfinite(c.rotation_matrix))
        assert np.linalg.norm(pts - c.position_m, axis=1).min() < 0.02  # on the cloud
        row, col = c.pixel_rc
        assert np.all(np.isfinite(grid[row, col]))


def test_bad_inputs_name_the_argument():
    grid = bin_scene()
    with pytest.raises(ValueError, match="cloud"):
        mut.select_grasps_entropy(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="params"):
        mut.select_grasps_entropy(grid, params=object())
    with pytest.raises(ValueError, match="up_C"):
        mut.select_grasps_entropy(grid, up_C=[0, 0, 0])
    with pytest.raises(ValueError, match="X_WC"):
        mut.select_grasps_entropy(grid, X_WC=np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        mut.select_grasps_entropy(grid.reshape(-1, 3), shape=(7, 7))
    with pytest.raises(ValueError, match="entropy_threshold"):
        mut.EntropyGraspParams(entropy_threshold=1.5)
    with pytest.raises(ValueError, match="histogram_bins"):
        mut.EntropyGraspParams(histogram_bins=(64, 0))


def test_flat_plane_has_zero_entropy_and_no_convex_point():
    tilted = scenes.grid_from_heights(lambda x, y: 0.1 * x - 0.05 * y, half_x=0.15, half_y=0.1,
                                      spacing=0.004, distance_m=D)
    up = np.array([0.0, 0.0, -1.0])
    surf = mut.mls_smooth(tilted, up, radius_m=0.02)
    phi, theta = mut.spherical_angles(surf.normals)
    labels = mut.angle_bin_labels(phi, theta, (64, 64), (mut.PHI_RANGE, mut.THETA_RANGE))
    ent = mut.entropy_map(labels, half_window=11, n_bins=64 * 64)
    assert np.nanmax(ent) == 0.0
    assert not mut.convexity_map(surf.points, surf.normals).any()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), holes=st.floats(0.0, 0.9), scale=st.floats(0.0, 0.1))
def test_random_clouds_give_a_result_never_an_error(seed, holes, scale):
    rng = np.random.default_rng(seed)
    h, w = 40, 50
    grid = scenes.grid_from_heights(lambda x, y: scale * rng.random(x.shape), half_x=0.1,
                                    half_y=0.08, spacing=0.004, distance_m=D)[:h, :w]
    grid[rng.random(grid.shape[:2]) < holes] = np.nan
    r = mut.select_grasps_entropy(grid, X_WC=X_WC)
    if r.is_empty:
        assert r.status != STATUS_OK and r.reason
    for c in r.candidates:
        assert np.all(np.isfinite(c.position_m)) and np.all(np.isfinite(c.rotation_matrix))

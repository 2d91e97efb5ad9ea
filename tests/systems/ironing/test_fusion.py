"""Depth images to clouds and TSDF fusion of several views."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from systems.ironing import fusion as mut

K = mut.CameraIntrinsics(160, 120, 150.0, 150.0, 79.5, 59.5)


def looking_down(position, tilt_x: float = 0.0, tilt_y: float = 0.0) -> np.ndarray:
    """X_WC of a camera at ``position`` whose +Z (optical axis) points down, tilted."""
    R = RollPitchYaw(np.pi + tilt_x, tilt_y, 0.0).ToRotationMatrix()
    return RigidTransform(R, np.asarray(position, float)).GetAsMatrix4()


def render_height_field(X_WC: np.ndarray, height, intr=K, iterations: int = 30
                        ) -> np.ndarray:
    """Depth image (metres) of the surface z = height(x, y) seen by a camera at X_WC:
    the ray of each pixel is intersected with the surface by fixed-point iteration."""
    v, u = np.mgrid[0:intr.height, 0:intr.width]
    rays_C = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy,
                       np.ones(u.shape)], axis=-1)
    rays_W = rays_C @ X_WC[:3, :3].T
    o = X_WC[:3, 3]
    depth = np.full(u.shape, (o[2] - height(np.zeros((1, 2)))[0]) / -rays_W[..., 2].mean())
    for _ in range(iterations):
        p = o + depth[..., None] * rays_W
        z = height(p[..., :2].reshape(-1, 2)).reshape(u.shape)
        depth = (z - o[2]) / rays_W[..., 2]
    return depth


def test_depth_to_cloud_back_projects_pixels_and_drops_invalid_depths():
    X = looking_down([0.1, -0.2, 1.0], 0.1, -0.05)
    depth = render_height_field(X, lambda xy: np.full(len(xy), 0.2))
    depth[0, 0] = np.nan
    depth[1, 1] = 0.0
    depth[2, 2] = np.inf
    depth[3, 3] = -np.inf
    cloud = mut.depth_to_cloud(depth, K, X)
    pts = np.asarray(cloud.points)
    assert len(pts) == K.width * K.height - 4
    np.testing.assert_allclose(pts[:, 2], 0.2, atol=1e-9)
    # One pixel by hand: (u, v) = (100, 30).
    z = depth[30, 100]
    p_C = np.array([z * (100 - K.cx) / K.fx, z * (30 - K.cy) / K.fy, z, 1.0])
    assert np.min(np.linalg.norm(pts - (X @ p_C)[:3], axis=1)) < 1e-12
    organized = np.asarray(mut.depth_to_cloud(depth, K, X, organized=True).points)
    assert organized.shape == (K.width * K.height, 3)
    assert np.isnan(organized[[0, K.width + 1, 2 * K.width + 2, 3 * K.width + 3]]).all()
    np.testing.assert_allclose(organized[30 * K.width + 100], (X @ p_C)[:3], atol=1e-12)
    rgb = np.zeros((K.height, K.width, 4), np.uint8)
    rgb[..., 0] = 255
    colored = mut.depth_to_cloud(depth, K, RigidTransform(X), colors=rgb)
    np.testing.assert_allclose(np.asarray(colored.colors), [[1.0, 0, 0]] * len(pts))


def test_two_views_of_a_plane_fuse_into_points_on_the_plane():
    plane_z = 0.3
    Xs = [looking_down([0.0, 0.0, 1.2]), looking_down([0.15, 0.2, 1.1], 0.25, -0.2)]
    depths = [render_height_field(X, lambda xy: np.full(len(xy), plane_z)) for X in Xs]
    one = mut.fuse_depth_views(depths[:1], K, Xs[:1], 0.004)
    two = mut.fuse_depth_views(depths, [K, K], Xs, 0.004)
    for cloud in (one, two):
        pts = np.asarray(cloud.points)
        assert len(pts) > 1000
        assert np.max(np.abs(pts[:, 2] - plane_z)) < 0.003
        normals = np.asarray(cloud.normals)
        assert np.median(np.abs(normals[:, 2])) > 0.99
    # The second view adds the ground it sees beyond the first one's footprint.
    ext_one = np.ptp(np.asarray(one.points)[:, :2], axis=0)
    ext_two = np.ptp(np.asarray(two.points)[:, :2], axis=0)
    assert np.all(ext_two > ext_one + 0.05)
    single = mut.depth_to_cloud(depths[0], K, Xs[0])
    lo, hi = np.asarray(single.points)[:, :2].min(0), np.asarray(single.points)[:, :2].max(0)
    inside = np.all((np.asarray(one.points)[:, :2] >= lo - 0.01)
                    & (np.asarray(one.points)[:, :2] <= hi + 0.01), axis=1)
    assert inside.all()


def test_fusion_keeps_a_ridge_and_colours():
    def ridge(xy):
        return 0.3 + 0.02 * np.exp(-0.5 * (xy[:, 0] / 0.02) ** 2)

    Xs = [looking_down([0.0, 0.0, 1.0]), looking_down([0.0, 0.15, 1.0], 0.15)]
    depths = [render_height_field(X, ridge) for X in Xs]
    colors = [np.full((K.height, K.width, 3), (40, 80, 200), np.uint8)] * 2
    cloud = mut.fuse_depth_views(depths, K, Xs, 0.003, colors=colors)
    pts = np.asarray(cloud.points)
    x = pts[:, 0]
    slope = -0.02 * x / 0.02**2 * np.exp(-0.5 * (x / 0.02) ** 2)
    err = np.abs(pts[:, 2] - ridge(pts[:, :2])) / np.sqrt(1 + slope**2)  # along the normal
    assert np.percentile(err, 99) < 0.002 and err.max() < 0.003
    assert pts[:, 2].max() > 0.317  # the crest survives
    np.testing.assert_allclose(np.asarray(cloud.colors).mean(axis=0),
                               np.array([40, 80, 200]) / 255, atol=0.02)


def test_fusion_input_checks():
    d = np.ones((K.height, K.width))
    with pytest.raises(ValueError, match="at least one"):
        mut.fuse_depth_views([], K, [])
    with pytest.raises(ValueError, match="poses"):
        mut.fuse_depth_views([d, d], K, [np.eye(4)])
    with pytest.raises(ValueError, match="match"):
        mut.fuse_depth_views([np.ones((10, 10))], K, [np.eye(4)])
    with pytest.raises(ValueError, match="rigid"):
        mut.fuse_depth_views([d], K, [2 * np.eye(4)])
    with pytest.raises(ValueError):
        mut.CameraIntrinsics(0, 10, 1, 1, 0, 0)
    empty = mut.fuse_depth_views([np.zeros((K.height, K.width))], K, [np.eye(4)])
    assert len(empty.points) == 0


def ridge_height(xy):
    return 0.3 + 0.02 * np.exp(-0.5 * (xy[:, 0] / 0.02) ** 2)


def normal_distance_to_ridge(pts: np.ndarray) -> np.ndarray:
    x = pts[:, 0]
    slope = -0.02 * x / 0.02**2 * np.exp(-0.5 * (x / 0.02) ** 2)
    return np.abs(pts[:, 2] - ridge_height(pts[:, :2])) / np.sqrt(1 + slope**2)


def test_two_views_of_a_ridge_fuse_denser_than_either_view_and_on_the_surface():
    Xs = [looking_down([0.0, 0.0, 1.0]), looking_down([0.12, 0.1, 0.95], 0.2, -0.15)]
    depths = [render_height_field(X, ridge_height) for X in Xs]
    bounds = ((-0.3, -0.3, 0.25), (0.3, 0.3, 0.4))
    fused = np.asarray(mut.fuse_depth_views(depths, K, Xs, 0.003, bounds_W=bounds).points)
    err = normal_distance_to_ridge(fused)
    assert np.percentile(err, 99) < 0.002 and err.max() < 0.003
    assert fused[:, 2].max() > 0.317  # the crest survives

    def in_patch(p):  # a 0.1 m square over the ridge that both views see
        return int(np.sum(np.all(np.abs(p[:, :2]) < 0.05, axis=1)))

    views = [np.asarray(mut.depth_to_cloud(d, K, X).points) for d, X in zip(depths, Xs,
                                                                          strict=True)]
    assert in_patch(fused) > 1.5 * max(in_patch(v) for v in views)
    # And it covers what either view sees.
    for v in views:
        v = v[np.all((v >= bounds[0]) & (v <= bounds[1]), axis=1)]
        assert np.all(fused[:, :2].min(0) < v[:, :2].min(0) + 0.01)
        assert np.all(fused[:, :2].max(0) > v[:, :2].max(0) - 0.01)


def test_the_fusion_volume_crops_the_views():
    Xs = [looking_down([0.0, 0.0, 1.0]), looking_down([0.1, 0.0, 1.0], 0.1)]
    depths = [render_height_field(X, ridge_height) for X in Xs]
    bounds = ((-0.1, -0.05, 0.2), (0.1, 0.05, 0.35))
    pts = np.asarray(mut.fuse_with_params(depths, K, Xs, mut.FusionParams(
        voxel_m=0.003, bounds_W=bounds)).points)
    assert len(pts) > 500
    assert np.all(pts >= bounds[0]) and np.all(pts <= bounds[1])
    assert np.ptp(pts[:, 0]) > 0.18 and np.ptp(pts[:, 1]) > 0.08
    nothing = ((1.0, 1.0, 0.0), (1.1, 1.1, 0.1))  # a volume that no view sees
    assert len(mut.fuse_depth_views(depths, K, Xs, bounds_W=nothing).points) == 0


def test_fusion_errors_name_the_view():
    d = np.ones((K.height, K.width))
    X = looking_down([0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"cam_b: depth image .* does not match"):
        mut.fuse_depth_views([d, np.ones((5, 5))], K, [X, X], view_names=["cam_a", "cam_b"])
    with pytest.raises(ValueError, match="view 1: a camera pose must be a rigid"):
        mut.fuse_depth_views([d, d], K, [X, np.diag([1.0, 1.0, 2.0, 1.0])])
    with pytest.raises(ValueError, match="view 0: a camera pose must be a finite 4×4"):
        mut.fuse_depth_views([d], K, [np.eye(3)])
    with pytest.raises(ValueError, match="colour image"):
        mut.fuse_depth_views([d], K, [X], colors=[np.zeros((4, 4, 3), np.uint8)])
    with pytest.raises(ValueError, match="2 depth views but 1 intrinsics"):
        mut.fuse_depth_views([d, d], [K], [X, X])
    with pytest.raises(ValueError, match="view names"):
        mut.fuse_depth_views([d], K, [X], view_names=["a", "b"])
    with pytest.raises(ValueError, match="intrinsics must be a CameraIntrinsics"):
        mut.fuse_depth_views([d], [(160, 120)], [X])
    for bounds in (((0, 0, 0), (1, 1)), ((0, 0, 1), (1, 1, 0)), ((0, 0, np.nan), (1, 1, 1))):
        with pytest.raises(ValueError, match="bounds_W"):
            mut.fuse_depth_views([d], K, [X], bounds_W=bounds)
    for bad in (dict(voxel_m=0.0), dict(trunc_voxels=0.5), dict(max_depth_m=-1.0),
                dict(bounds_W=((0, 0, 0), (0, 1, 1)))):
        with pytest.raises(ValueError):
            mut.FusionParams(**bad)

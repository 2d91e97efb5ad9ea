"""Depth images to clouds, and fusion of several depth views (§4.1's 3-D reconstruction).

The paper reconstructs the board with Kinect Fusion (several views integrated into one
denser cloud). Here the views are fused in a TSDF volume (Curless & Levoy 1996, the
volumetric integration Kinect Fusion uses) with Open3D's sparse voxel-block grid, and the
zero-level surface is extracted as a point cloud.
Camera poses are known (the camera is moved by the arm, or several station cameras are
used), so no ICP tracking is needed.

Depth images are in metres, the camera frame C is Drake's / OpenCV's (+X right, +Y down,
+Z forward); 0, NaN and ±inf depths (no return, too near, too far) are invalid.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import open3d as o3d
import open3d.core as o3c

from systems.camera import CameraIntrinsics


def as_pose_matrix(X_WC) -> np.ndarray:
    """A 4 × 4 homogeneous matrix from a pydrake ``RigidTransform`` or a 4 × 4 array."""
    if hasattr(X_WC, "GetAsMatrix4"):
        X_WC = X_WC.GetAsMatrix4()
    X = np.asarray(X_WC, dtype=np.float64)
    if X.shape != (4, 4) or not np.all(np.isfinite(X)):
        raise ValueError(f"a camera pose must be a finite 4×4 transform, got shape {X.shape}")
    if not np.allclose(X[3], [0, 0, 0, 1]) or not np.allclose(X[:3, :3] @ X[:3, :3].T,
                                                               np.eye(3), atol=1e-6):
        raise ValueError("a camera pose must be a rigid transform (orthonormal rotation)")
    return X


def _check_depth(depth: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    d = np.asarray(depth, dtype=np.float64)
    if d.ndim == 3 and d.shape[2] == 1:
        d = d[:, :, 0]
    if d.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth image {d.shape} does not match the intrinsics' "
                         f"{intrinsics.height}×{intrinsics.width}")
    return d


def depth_to_cloud(depth: np.ndarray, intrinsics: CameraIntrinsics, X_WC=None,
                   colors: np.ndarray | None = None, max_depth_m: float = np.inf, *,
                   organized: bool = False) -> o3d.geometry.PointCloud:
    """The world-frame cloud of a depth image (metres, H × W): pixel (u, v) with depth z is
    p_C = (z (u − cx) / fx, z (v − cy) / fy, z), p_W = X_WC p_C (X_WC None: the camera
    frame). Pixels with depth 0, NaN,
    ±inf or beyond ``max_depth_m`` are dropped (with ``organized``, kept as NaN points, so
    that point k is pixel divmod(k, W)); ``colors`` (H, W, 3) uint8 or [0, 1] floats (an RGBA
    image's alpha is ignored) colour the points. The points keep raster order."""
    d = _check_depth(depth, intrinsics)
    X = np.eye(4) if X_WC is None else as_pose_matrix(X_WC)
    valid = np.isfinite(d) & (d > 0) & (d <= max_depth_m)
    if organized:
        d = np.where(valid, d, np.nan)
        valid = np.ones_like(valid)
    v, u = np.nonzero(valid)
    z = d[v, u]
    p_C = np.stack([z * (u - intrinsics.cx) / intrinsics.fx,
                    z * (v - intrinsics.cy) / intrinsics.fy, z], axis=1)
    p_W = p_C @ X[:3, :3].T + X[:3, 3]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p_W))
    if colors is not None:
        rgb = _rgb01(colors, intrinsics)
        cloud.colors = o3d.utility.Vector3dVector(rgb[v, u])
    return cloud


def _rgb01(colors: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    c = np.asarray(colors)
    if c.ndim != 3 or c.shape[:2] != (intrinsics.height, intrinsics.width) or c.shape[2] < 3:
        raise ValueError(f"colour image {c.shape} must be {intrinsics.height}×"
                         f"{intrinsics.width}×3 (or ×4)")
    c = c[:, :, :3]
    return c.astype(np.float64) / 255.0 if c.dtype == np.uint8 else np.clip(
        c.astype(np.float64), 0.0, 1.0)


def fuse_depth_views(
    depths: Sequence[np.ndarray],
    intrinsics: CameraIntrinsics | Sequence[CameraIntrinsics],
    X_WCs: Sequence,
    voxel_m: float = 0.004,
    *,
    colors: Sequence[np.ndarray] | None = None,
    trunc_voxels: float = 4.0,
    max_depth_m: float = 3.0,
) -> o3d.geometry.PointCloud:
    """Fuses depth views (metres) taken from known camera poses X_WC into one world-frame
    cloud: TSDF integration in ``voxel_m`` voxels (the paper's Kinect Fusion gave ~4 mm
    resolution) with a truncation of ``trunc_voxels`` voxels, and the zero-level surface
    extracted (marching cubes) as points with normals, coloured when ``colors`` (one H × W
    × 3 image per view, uint8 or [0, 1]) are given.

    One view works too: the TSDF then resamples it on the voxel grid. Depths of 0, NaN,
    ±inf or beyond ``max_depth_m`` are ignored. Uses Open3D's ``VoxelBlockGrid`` (the
    tensor successor of ``ScalableTSDFVolume``): in the installed Open3D 0.20 wheel the legacy
    ``ScalableTSDFVolume`` extracts no points or triangles at all, even from a flat wall.
    """
    depths = list(depths)
    X_WCs = list(X_WCs)
    if len(depths) == 0:
        raise ValueError("fuse_depth_views needs at least one depth view")
    if len(X_WCs) != len(depths):
        raise ValueError(f"{len(depths)} depth views but {len(X_WCs)} camera poses")
    intr = list(intrinsics) if isinstance(intrinsics, Sequence) else [intrinsics] * len(depths)
    if len(intr) != len(depths):
        raise ValueError(f"{len(depths)} depth views but {len(intr)} intrinsics")
    if colors is not None and len(colors) != len(depths):
        raise ValueError(f"{len(depths)} depth views but {len(colors)} colour images")
    if not voxel_m > 0:
        raise ValueError(f"voxel_m must be positive, got {voxel_m}")
    if not trunc_voxels >= 1:
        raise ValueError(f"trunc_voxels must be ≥ 1, got {trunc_voxels}")
    names, dtypes, channels = ["tsdf", "weight"], [o3c.float32, o3c.float32], [1, 1]
    if colors is not None:
        names.append("color")
        dtypes.append(o3c.float32)
        channels.append(3)
    n_px = sum(K.width * K.height for K in intr)
    grid = o3d.t.geometry.VoxelBlockGrid(
        attr_names=tuple(names), attr_dtypes=tuple(dtypes), attr_channels=tuple(channels),
        voxel_size=float(voxel_m), block_resolution=16,
        block_count=int(max(1000, n_px // 8)), device=o3c.Device("CPU:0"))
    for k, (depth, K, X_WC) in enumerate(zip(depths, intr, X_WCs, strict=True)):
        d = _check_depth(depth, K)
        d = np.where(np.isfinite(d) & (d > 0) & (d <= max_depth_m), d, 0.0).astype(np.float32)
        if not d.any():  # a view without any valid depth adds nothing
            continue
        depth_t = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(d)))
        K_t = o3c.Tensor(np.array([[K.fx, 0.0, K.cx], [0.0, K.fy, K.cy], [0.0, 0.0, 1.0]]),
                         o3c.float64)
        X_CW = o3c.Tensor(np.linalg.inv(as_pose_matrix(X_WC)), o3c.float64)
        blocks = grid.compute_unique_block_coordinates(
            depth_t, K_t, X_CW, depth_scale=1.0, depth_max=float(max_depth_m),
            trunc_voxel_multiplier=float(trunc_voxels))
        if colors is not None:
            rgb = np.ascontiguousarray(_rgb01(colors[k], K).astype(np.float32))
            grid.integrate(blocks, depth_t, o3d.t.geometry.Image(o3c.Tensor(rgb)), K_t, K_t,
                           X_CW, depth_scale=1.0, depth_max=float(max_depth_m),
                           trunc_voxel_multiplier=float(trunc_voxels))
        else:
            grid.integrate(blocks, depth_t, K_t, X_CW, depth_scale=1.0,
                           depth_max=float(max_depth_m),
                           trunc_voxel_multiplier=float(trunc_voxels))
    if grid.hashmap().size() == 0:
        return o3d.geometry.PointCloud()
    mesh = grid.extract_triangle_mesh(weight_threshold=0.5)
    if "positions" not in mesh.vertex or mesh.vertex.positions.shape[0] == 0:
        return o3d.geometry.PointCloud()
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
        mesh.vertex.positions.numpy().astype(np.float64)))
    if "normals" in mesh.vertex:
        cloud.normals = o3d.utility.Vector3dVector(
            mesh.vertex.normals.numpy().astype(np.float64))
    if colors is not None and "colors" in mesh.vertex:
        cloud.colors = o3d.utility.Vector3dVector(
            np.clip(mesh.vertex.colors.numpy().astype(np.float64), 0.0, 1.0))
    return cloud

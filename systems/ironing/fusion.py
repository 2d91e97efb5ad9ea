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

import math
from collections.abc import Sequence
from dataclasses import dataclass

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


@dataclass(frozen=True)
class FusionParams:
    """Parameters of the TSDF fusion (``fuse_depth_views``)."""

    # TSDF voxel edge. Ours: the paper's Kinect Fusion gave ~4 mm; on the station's first
    # two benchmark captures 3 mm gave a higher WiLD JSI than 4 mm or 2 mm (a Kinect v2
    # pixel covers ~2.9 mm of the board at 1.05 m).
    voxel_m: float = 0.003
    trunc_voxels: float = 4.0  # truncation distance of the TSDF, in voxels
    max_depth_m: float = 3.0  # depths beyond this are ignored
    # The fusion volume (a world-frame axis-aligned box (min_xyz, max_xyz), Kinect Fusion's
    # fixed volume): pixels whose point falls outside are ignored. None: unbounded.
    bounds_W: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    weight_threshold: float = 0.5  # voxels seen with less integration weight are dropped

    def __post_init__(self) -> None:
        if not (math.isfinite(self.voxel_m) and self.voxel_m > 0):
            raise ValueError(f"voxel_m must be positive, got {self.voxel_m}")
        if not (math.isfinite(self.trunc_voxels) and self.trunc_voxels >= 1):
            raise ValueError(f"trunc_voxels must be ≥ 1, got {self.trunc_voxels}")
        if not self.max_depth_m > 0:
            raise ValueError(f"max_depth_m must be positive, got {self.max_depth_m}")
        if self.bounds_W is not None:
            check_bounds(self.bounds_W)


def check_bounds(bounds_W) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` of a world-frame box as two finite 3-vectors with lo < hi."""
    try:
        lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds_W)
    except (TypeError, ValueError):
        raise ValueError(f"bounds_W must be (min_xyz, max_xyz), got {bounds_W!r}") from None
    if lo.shape != (3,) or hi.shape != (3,) or not (np.all(np.isfinite(lo))
                                                   and np.all(np.isfinite(hi))):
        raise ValueError(f"bounds_W must be two finite 3-vectors, got {bounds_W!r}")
    if not np.all(lo < hi):
        raise ValueError(f"bounds_W: min {lo.tolist()} must be below max {hi.tolist()}")
    return lo, hi


def fuse_depth_views(
    depths: Sequence[np.ndarray],
    intrinsics: CameraIntrinsics | Sequence[CameraIntrinsics],
    X_WCs: Sequence,
    voxel_m: float = 0.004,
    *,
    colors: Sequence[np.ndarray] | None = None,
    trunc_voxels: float = 4.0,
    max_depth_m: float = 3.0,
    bounds_W=None,
    weight_threshold: float = 0.5,
    view_names: Sequence[str] | None = None,
) -> o3d.geometry.PointCloud:
    """Fuses depth views (metres) taken from known camera poses X_WC into one world-frame
    cloud: TSDF integration in ``voxel_m`` voxels (the paper's Kinect Fusion gave ~4 mm
    resolution) with a truncation of ``trunc_voxels`` voxels, and the zero-level surface
    extracted (marching cubes) as points with normals, coloured when ``colors`` (one H × W
    × 3 image per view, uint8 or [0, 1]) are given; the points come sorted (by z, then y,
    then x), so that the same views always give the same cloud.

    One view works too: the TSDF then resamples it on the voxel grid. Depths of 0, NaN,
    ±inf or beyond ``max_depth_m`` are ignored, and so are the pixels whose point falls
    outside ``bounds_W`` (a world box (min_xyz, max_xyz): the fusion volume; None:
    unbounded); the extracted points are cropped to it. ``intrinsics`` is one for all
    views or one per view. ValueError, naming the view (``view_names``, default "view k"),
    on mismatched counts, image shapes or non-rigid poses. Uses Open3D's ``VoxelBlockGrid``
    (the tensor successor of ``ScalableTSDFVolume``): in the installed Open3D 0.20 wheel the legacy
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
    if not (math.isfinite(voxel_m) and voxel_m > 0):
        raise ValueError(f"voxel_m must be positive, got {voxel_m}")
    if not (math.isfinite(trunc_voxels) and trunc_voxels >= 1):
        raise ValueError(f"trunc_voxels must be ≥ 1, got {trunc_voxels}")
    box = None if bounds_W is None else check_bounds(bounds_W)
    names = [f"view {k}" for k in range(len(depths))] if view_names is None else list(
        view_names)
    if len(names) != len(depths):
        raise ValueError(f"{len(depths)} depth views but {len(names)} view names")
    # Check every view before integrating any; keep each view's valid depth and points.
    views = []
    for k, (depth, K, X_WC) in enumerate(zip(depths, intr, X_WCs, strict=True)):
        if not isinstance(K, CameraIntrinsics):
            raise ValueError(f"{names[k]}: intrinsics must be a CameraIntrinsics, got "
                             f"{type(K).__name__}")
        try:
            d = _check_depth(depth, K)
            X = as_pose_matrix(X_WC)
            rgb = None if colors is None else _rgb01(colors[k], K).astype(np.float32)
        except ValueError as err:
            raise ValueError(f"{names[k]}: {err}") from None
        valid = np.isfinite(d) & (d > 0) & (d <= max_depth_m)
        v, u = np.nonzero(valid)
        z = d[v, u]
        p_W = np.stack([z * (u - K.cx) / K.fx, z * (v - K.cy) / K.fy, z], axis=1
                       ) @ X[:3, :3].T + X[:3, 3]
        if box is not None:
            inside = np.all((p_W >= box[0]) & (p_W <= box[1]), axis=1)
            valid[v[~inside], u[~inside]] = False
            p_W = p_W[inside]
        views.append((np.where(valid, d, 0.0).astype(np.float32), K, X, rgb, p_W))
    block_resolution = 16
    block_m = voxel_m * block_resolution
    occupied = np.concatenate([p for *_, p in views])
    if len(occupied) == 0:
        return o3d.geometry.PointCloud()
    # The hash map's capacity: the blocks that the points fall in, times 8 (a point within
    # the truncation of a block corner touches up to 8 blocks).
    n_blocks = len(np.unique(np.floor(occupied / block_m).astype(np.int64), axis=0))
    names, dtypes, channels = ["tsdf", "weight"], [o3c.float32, o3c.float32], [1, 1]
    if colors is not None:
        names.append("color")
        dtypes.append(o3c.float32)
        channels.append(3)
    grid = o3d.t.geometry.VoxelBlockGrid(
        attr_names=tuple(names), attr_dtypes=tuple(dtypes), attr_channels=tuple(channels),
        voxel_size=float(voxel_m), block_resolution=block_resolution,
        block_count=int(8 * n_blocks + 64), device=o3c.Device("CPU:0"))
    for d, K, X, rgb, p_W in views:
        if len(p_W) == 0:  # a view without any valid depth adds nothing
            continue
        depth_t = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(d)))
        K_t = o3c.Tensor(np.array([[K.fx, 0.0, K.cx], [0.0, K.fy, K.cy], [0.0, 0.0, 1.0]]),
                         o3c.float64)
        X_CW = o3c.Tensor(np.linalg.inv(X), o3c.float64)
        blocks = grid.compute_unique_block_coordinates(
            depth_t, K_t, X_CW, depth_scale=1.0, depth_max=float(max_depth_m),
            trunc_voxel_multiplier=float(trunc_voxels))
        if rgb is not None:
            grid.integrate(blocks, depth_t, o3d.t.geometry.Image(o3c.Tensor(
                np.ascontiguousarray(rgb))), K_t, K_t, X_CW, depth_scale=1.0,
                depth_max=float(max_depth_m), trunc_voxel_multiplier=float(trunc_voxels))
        else:
            grid.integrate(blocks, depth_t, K_t, X_CW, depth_scale=1.0,
                           depth_max=float(max_depth_m),
                           trunc_voxel_multiplier=float(trunc_voxels))
    if grid.hashmap().size() == 0:
        return o3d.geometry.PointCloud()
    mesh = grid.extract_triangle_mesh(weight_threshold=float(weight_threshold))
    if "positions" not in mesh.vertex or mesh.vertex.positions.shape[0] == 0:
        return o3d.geometry.PointCloud()
    points = mesh.vertex.positions.numpy().astype(np.float64)
    keep = (np.ones(len(points), bool) if box is None
            else np.all((points >= box[0]) & (points <= box[1]), axis=1))
    # The hash map's (multi-threaded) order varies from run to run: sort the points by
    # (z, y, x), so that the same views always give the same cloud.
    keep = np.flatnonzero(keep)
    keep = keep[np.lexsort(points[keep].T)]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points[keep]))
    if "normals" in mesh.vertex:
        cloud.normals = o3d.utility.Vector3dVector(
            mesh.vertex.normals.numpy().astype(np.float64)[keep])
    if colors is not None and "colors" in mesh.vertex:
        cloud.colors = o3d.utility.Vector3dVector(
            np.clip(mesh.vertex.colors.numpy().astype(np.float64)[keep], 0.0, 1.0))
    return cloud


def fuse_with_params(depths, intrinsics, X_WCs, params: FusionParams = FusionParams(), *,
                     colors=None, view_names=None) -> o3d.geometry.PointCloud:
    """``fuse_depth_views`` with the parameters of a ``FusionParams``."""
    return fuse_depth_views(depths, intrinsics, X_WCs, params.voxel_m, colors=colors,
                            trunc_voxels=params.trunc_voxels, max_depth_m=params.max_depth_m,
                            bounds_W=params.bounds_W,
                            weight_threshold=params.weight_threshold, view_names=view_names)

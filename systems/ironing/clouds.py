"""Point-cloud inputs as arrays: Open3D clouds, numpy arrays and pydrake ``PointCloud``s."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d


@dataclass(frozen=True)
class CloudArrays:
    """The finite points of a cloud, ``points`` (N, 3) in metres, their colours (N, 3) in
    [0, 1] or None, and ``index`` (N,): each point's index in the input (whose NaN/inf
    points were dropped), so that results map back onto an organized cloud's pixels."""

    points: np.ndarray
    colors: np.ndarray | None
    index: np.ndarray
    input_size: int


def cloud_arrays(cloud: o3d.geometry.PointCloud | np.ndarray,
                 colors: np.ndarray | None = None) -> CloudArrays:
    """Finite points (and colours) of an Open3D cloud or an (N, 3) array, with their input
    indices. NaN or infinite points (no return) are dropped; ValueError on a bad shape or
    colours that do not match the points."""
    if isinstance(cloud, o3d.geometry.PointCloud):
        pts = np.asarray(cloud.points, dtype=np.float64)
        if colors is None and cloud.has_colors():
            colors = np.asarray(cloud.colors, dtype=np.float64)
    else:
        pts = np.asarray(cloud, dtype=np.float64)
        if pts.ndim == 2 and pts.shape[0] == 3 and pts.shape[1] != 3:
            raise ValueError(f"points must be (N, 3), got {pts.shape} (transposed?)")
    if pts.size == 0:
        pts = pts.reshape(0, 3)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {pts.shape}")
    if colors is not None:
        colors = np.asarray(colors, dtype=np.float64)
        if colors.shape != pts.shape:
            raise ValueError(f"colors {colors.shape} must match points {pts.shape}")
        if colors.size and (np.nanmax(colors) > 1.0 or np.nanmin(colors) < 0.0):
            raise ValueError("colors must lie in [0, 1] (divide 8-bit colours by 255)")
    ok = np.all(np.isfinite(pts), axis=1)
    if colors is not None:
        colors = np.nan_to_num(colors[ok])
    index = np.flatnonzero(ok)
    return CloudArrays(np.ascontiguousarray(pts[ok]), colors, index, len(pts))


def to_open3d(points: np.ndarray, colors: np.ndarray | None = None) -> o3d.geometry.PointCloud:
    """An Open3D cloud of (N, 3) points and optional (N, 3) colours in [0, 1]."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
        np.ascontiguousarray(points, dtype=np.float64)))
    if colors is not None:
        cloud.colors = o3d.utility.Vector3dVector(np.ascontiguousarray(colors, np.float64))
    return cloud


def from_drake_point_cloud(cloud) -> o3d.geometry.PointCloud:
    """An Open3D cloud from a ``pydrake.perception.PointCloud`` (xyzs (3, N); rgbs (3, N)
    uint8 when the cloud has them)."""
    pts = np.asarray(cloud.xyzs(), dtype=np.float64).T
    colors = None
    if cloud.has_rgbs():
        colors = np.asarray(cloud.rgbs(), dtype=np.float64).T / 255.0
    out = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.ascontiguousarray(pts)))
    if colors is not None:
        out.colors = o3d.utility.Vector3dVector(np.ascontiguousarray(colors))
    return out

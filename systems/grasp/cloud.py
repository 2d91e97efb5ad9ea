"""Point-cloud plumbing shared by the grasp methods: organized grids, depth back-projection,
PCD reading, downsampling, neighbour matrices and rigid transforms.

An *organized grid* is an (H, W, 3) float64 array of points in one frame (the camera frame C
for a depth image or an organized PCD), NaN where the sensor gave no return. Everything the
methods do on neighbourhoods (edges, 3 × 3 convexity patches, entropy windows, MLS) runs on
such grids; an unorganized cloud is first resampled onto one (:func:`rasterize_top_down`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import open3d as o3d
from numpy.typing import ArrayLike, NDArray

from systems.camera import CameraIntrinsics

FloatArray = NDArray[np.float64]


def depth_to_points(depth: ArrayLike, intrinsics: CameraIntrinsics) -> FloatArray:
    """Back-projects a depth image [m] to an organized grid in the camera frame.

    ``P(v, u) = ((u − cx) z / fx, (v − cy) z / fy, z)``. Pixels that are NaN, ±inf, 0 or
    negative (Drake's "too close"/"too far", a sensor's "no return") become NaN points.

    Raises:
        ValueError: ``depth`` is not a 2-D real array of the intrinsics' size.
    """
    z = np.asarray(depth)
    if z.ndim == 3 and z.shape[2] == 1:
        z = z[:, :, 0]
    if z.ndim != 2 or not np.issubdtype(z.dtype, np.number):
        raise ValueError(f"depth must be a 2-D numeric image, got shape {z.shape} {z.dtype}")
    if z.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"depth has shape {z.shape} but the intrinsics are {intrinsics.height}×"
            f"{intrinsics.width} (height×width)"
        )
    z = z.astype(np.float64)
    with np.errstate(invalid="ignore"):
        z = np.where(np.isfinite(z) & (z > 0), z, np.nan)
    v, u = np.mgrid[0 : z.shape[0], 0 : z.shape[1]]
    x = (u - intrinsics.cx) * z / intrinsics.fx
    y = (v - intrinsics.cy) * z / intrinsics.fy
    return np.stack([x, y, z], axis=-1)


def read_organized_pcd(path: str | Path) -> tuple[FloatArray, NDArray[np.uint8] | None]:
    """Reads a PCD file as an organized grid (H, W, 3) [its units] and its colours (H, W, 3)
    uint8 or None; an unorganized PCD (HEIGHT 1) comes back as (1, N, 3).

    The header's WIDTH/HEIGHT give the organization (Open3D keeps the point order when NaN
    points are kept, but drops the grid shape).

    Raises:
        ValueError: the file does not exist or is not a PCD with WIDTH × HEIGHT points.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path: no such PCD file {str(path)!r}")
    width = height = None
    with path.open("rb") as f:
        for _ in range(32):
            line = f.readline().decode("ascii", errors="replace").strip()
            if line.startswith("WIDTH"):
                width = int(line.split()[1])
            elif line.startswith("HEIGHT"):
                height = int(line.split()[1])
            elif line.startswith("DATA"):
                break
    if width is None or height is None:
        raise ValueError(f"path: {str(path)!r} has no PCD WIDTH/HEIGHT header")
    cloud = o3d.io.read_point_cloud(
        str(path), remove_nan_points=False, remove_infinite_points=False
    )
    pts = np.asarray(cloud.points, dtype=np.float64)
    if pts.shape[0] != width * height:
        raise ValueError(
            f"path: {str(path)!r} holds {pts.shape[0]} points, header says {width}×{height}"
        )
    rgb = None
    if cloud.has_colors():
        rgb = (np.asarray(cloud.colors) * 255.0 + 0.5).astype(np.uint8).reshape(height, width, 3)
    return pts.reshape(height, width, 3), rgb


def as_points_array(cloud: o3d.geometry.PointCloud | ArrayLike, name: str = "cloud") -> FloatArray:
    """An Open3D cloud, an (N, 3) or an (H, W, 3) array as a float64 array of that shape.

    Raises:
        ValueError: the shape is not (N, 3) or (H, W, 3), or the values are not real.
    """
    if isinstance(cloud, o3d.geometry.PointCloud):
        arr = np.asarray(cloud.points, dtype=np.float64)
    else:
        arr = np.asarray(cloud)
        if not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
            raise ValueError(f"{name} must hold real numbers, got dtype {arr.dtype}")
        arr = arr.astype(np.float64)
    if arr.ndim == 2 and arr.shape[1] == 3:
        return arr
    if arr.ndim == 3 and arr.shape[2] == 3:
        return arr
    raise ValueError(f"{name} must have shape (N, 3) or (H, W, 3), got {arr.shape}")


def valid_mask(grid: FloatArray) -> NDArray[np.bool_]:
    """True where the grid holds a finite point."""
    return np.all(np.isfinite(grid), axis=-1)


def pixel_footprint(grid: FloatArray, up: FloatArray | None = None) -> float:
    """Median lateral distance between horizontally adjacent valid points [m] (NaN if none).

    Lateral: the component ⟂ ``up`` (default: ⟂ the mean viewing direction, i.e. the mean
    point direction), so that depth noise, which lies along the view, does not inflate it.
    """
    if grid.shape[1] < 2:
        return float("nan")
    grid = grid[:: max(1, grid.shape[0] // 32)]  # a few dozen rows are plenty for a median
    d = grid[:, 1:] - grid[:, :-1]
    ok = np.all(np.isfinite(d), axis=-1)
    if not ok.any():
        return float("nan")
    d = d[ok]
    if up is None:
        pts = grid[np.all(np.isfinite(grid), axis=-1)]
        axis = pts.mean(axis=0)
    else:
        axis = np.asarray(up, dtype=float)
    norm = np.linalg.norm(axis)
    if norm > 0:
        axis = axis / norm
        d = d - np.outer(d @ axis, axis)
    return float(np.median(np.linalg.norm(d, axis=1)))


def downsample_stride(grid: FloatArray, leaf_size_m: float, up: FloatArray | None = None) -> int:
    """The pixel stride whose lateral footprint is nearest the leaf size (≥ 1)."""
    fp = pixel_footprint(grid, up)
    if not (math.isfinite(fp) and fp > 0):
        return 1
    return max(1, round(leaf_size_m / fp))


def rasterize_top_down(
    points: FloatArray, up: FloatArray, leaf_size_m: float, max_cells: int = 4_000_000
) -> FloatArray:
    """Resamples an unorganized cloud onto an organized grid seen from above.

    Cells are ``leaf_size_m`` squares of the plane ⟂ ``up`` (the voxel-grid downsampling of
    the paper, Table I "downsampling leaf-size", kept 2.5-D): each cell holds the highest
    point (along ``up``) that falls into it, NaN if none. Rows run along ``e2``, columns along
    ``e1`` of a fixed basis (e1, e2, up).

    Raises:
        ValueError: the grid would exceed ``max_cells`` cells.
    """
    pts = points[np.all(np.isfinite(points), axis=1)]
    if pts.shape[0] == 0:
        return np.full((1, 1, 3), np.nan)
    e1, e2 = plane_basis(up)
    a = pts @ e1
    b = pts @ e2
    h = pts @ up
    ia = np.floor((a - a.min()) / leaf_size_m).astype(np.int64)
    ib = np.floor((b - b.min()) / leaf_size_m).astype(np.int64)
    rows, cols = int(ib.max()) + 1, int(ia.max()) + 1
    if rows * cols > max_cells:
        raise ValueError(
            f"cloud: a {leaf_size_m} m raster of this cloud needs {rows}×{cols} cells; "
            "is it in metres?"
        )
    cell = ib * cols + ia
    order = np.lexsort((-h, cell))  # by cell, highest first
    first = order[np.r_[True, cell[order][1:] != cell[order][:-1]]]
    grid = np.full((rows * cols, 3), np.nan)
    grid[cell[first]] = pts[first]
    return grid.reshape(rows, cols, 3)


def plane_basis(normal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors (e1, e2) with (e1, e2, normal) right-handed and orthonormal."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = helper - (helper @ n) * n
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return e1, e2


def kdtree_neighbors(points: FloatArray, radius_m: float, max_neighbors: int) -> NDArray:
    """Neighbour-index matrix (N, K) of an (N, 3) cloud from Open3D's KD-tree hybrid search
    (at most ``max_neighbors`` points within ``radius_m``, −1 padded)."""
    import open3d.core as o3c

    pts = o3c.Tensor(np.ascontiguousarray(points, dtype=np.float64))
    nns = o3c.nns.NearestNeighborSearch(pts)
    nns.hybrid_index(radius_m)
    idx, _, _ = nns.hybrid_search(pts, radius_m, max_neighbors)
    return idx.numpy().astype(np.int64)


def as_transform(X: object | None, name: str = "X_WC") -> FloatArray:
    """A 4 × 4 homogeneous matrix from a Drake ``RigidTransform`` (duck-typed), a 4 × 4 array
    or None (identity).

    Raises:
        ValueError: not a rigid transform (shape, non-finite, rotation not orthonormal).
    """
    if X is None:
        return np.eye(4)
    M = np.asarray(X.GetAsMatrix4() if hasattr(X, "GetAsMatrix4") else X, dtype=float)
    if M.shape != (4, 4) or not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be a RigidTransform or a finite 4×4 matrix, got {M.shape}")
    R = M[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError(f"{name}: the rotation block is not a proper rotation")
    return M


def up_in_frame(X_WC: FloatArray) -> FloatArray:
    """World +z expressed in frame C: ``R_WCᵀ e_z``."""
    return X_WC[:3, :3].T @ np.array([0.0, 0.0, 1.0])


def check_unit_vector(v: ArrayLike, name: str) -> FloatArray:
    """A unit copy of a finite, non-zero 3-vector.

    Raises:
        ValueError: wrong shape, non-finite, or zero.
    """
    arr = np.asarray(v, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.linalg.norm(arr) < 1e-9:
        raise ValueError(f"{name} must be a finite non-zero 3-vector, got {v!r}")
    return arr / np.linalg.norm(arr)

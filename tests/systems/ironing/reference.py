"""Independent reference implementations for the ironing tests (scipy / Open3D, no numba)."""

from __future__ import annotations

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree


def open3d_normals(points: np.ndarray, radius: float = 0.02,
                   up: np.ndarray = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Open3D's PCA normals over a radius search, oriented towards ``up``."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamRadius(radius))
    n = np.asarray(cloud.normals).copy()
    n[n @ np.asarray(up, float) < 0] *= -1
    return n


def reference_wild(points: np.ndarray, normals: np.ndarray, radius: float = 0.03
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7 by brute force over all pairs within ``radius`` (cKDTree.query_pairs): the
    mean of n_i · n_j over the other points j, and the neighbour counts."""
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dots = np.einsum("ij,ij->i", normals[i], normals[j])
    n = len(points)
    sums = np.bincount(i, dots, n) + np.bincount(j, dots, n)
    counts = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / counts, counts


def reference_wild_at(points: np.ndarray, normals: np.ndarray, query: np.ndarray,
                      radius: float = 0.03) -> np.ndarray:
    """Eq. 7 at the points ``query`` (indices) only, by brute force over their neighbours
    within ``radius`` (excluding themselves)."""
    tree = cKDTree(points)
    out = np.empty(len(query))
    for k, i in enumerate(query):
        nb = np.asarray(tree.query_ball_point(points[i], radius), dtype=np.int64)
        nb = nb[nb != i]
        out[k] = np.mean(normals[nb] @ normals[i]) if len(nb) else np.nan
    return out

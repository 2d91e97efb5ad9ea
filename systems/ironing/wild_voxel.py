"""Voxel WiLD: eq. 7 evaluated at voxel resolution, for clouds of millions of points.

The exact ``wild.wild_descriptor`` visits every neighbour of every point: on a fused
reconstruction (≈ 0.5 mm spacing) a 3 cm ball holds ~10⁴ points, so 3 M points cost
~10¹⁰ dot products. The planner projects WiLD onto 5 mm cells anyway (§4.1), so here both
sums run over voxels of side h (default 5 mm, the projection cell) with their point counts
as weights:

* **normals**: the PCA normal of voxel a from the points within ``normal_radius_m`` is
  approximated from the voxel moments (count c_b, Σp, Σppᵀ) of the voxels b whose centroids
  lie within the radius: the covariance of the union is exact for those voxels' points,
  so only points near the radius's boundary are in or out by up to half a voxel;
* **eq. 7**: WiLD(a) = n_a · (Σ_b c_b n_b − n_a) / (Σ_b c_b − 1), b over the voxels whose
  centroids are within r of a's (a's own points other than i count, as in Φ, i itself
  not), and every point takes its voxel's value.

Cost O(N) to bin the points plus O(M · K) over the M occupied voxels and their K
neighbours (K ≈ π (r/h)² on a surface). Neighbour pairs come from a SciPy KD-tree over the
voxel centroids (``cKDTree.sparse_distance_matrix``). An approximation of eq. 7 at the
projection's resolution, not a replacement of the per-point descriptor: the benchmark
reports both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from systems.ironing.wild import WildResult, as_points, unit_vector


@dataclass(frozen=True)
class VoxelWildParams:
    """Radii of §5.2 and the voxel size (ours)."""

    normal_radius_m: float = 0.02  # normal estimation radius (§5.2)
    wild_radius_m: float = 0.03  # r in eq. 7 (§5.2)
    voxel_m: float = 0.005  # ours: h, the projection cell of §4.1
    min_normal_points: int = 3  # ours: fewer points within the radius → no normal

    def __post_init__(self) -> None:
        if not (self.normal_radius_m > 0 and self.wild_radius_m > 0 and self.voxel_m > 0):
            raise ValueError(f"VoxelWildParams radii and voxel must be positive: {self}")
        if self.voxel_m > 0.5 * min(self.normal_radius_m, self.wild_radius_m):
            raise ValueError(f"voxel_m {self.voxel_m} must be at most half the radii")
        if self.min_normal_points < 3:
            raise ValueError("min_normal_points must be ≥ 3 (a plane needs 3 points)")


def _voxelize(points: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Voxel index per point (N,) and the number of voxels."""
    keys = np.floor((points - points.min(axis=0)) / h).astype(np.int64)
    dims = keys.max(axis=0) + 1
    flat = (keys[:, 2] * dims[1] + keys[:, 1]) * dims[0] + keys[:, 0]
    _, inverse = np.unique(flat, return_inverse=True)
    return inverse.reshape(-1), int(inverse.max()) + 1


def voxel_wild(points: np.ndarray, params: VoxelWildParams = VoxelWildParams(),
               up: np.ndarray = (0.0, 0.0, 1.0)) -> WildResult:
    """Eq. 7 at voxel resolution (module docstring): WiLD per point (N,) (NaN without a
    normal or a neighbour), φ per point (points in Φ), and the voxel normals per point."""
    points = as_points(points)
    up = unit_vector(up, "up")
    n = len(points)
    if n == 0:
        return WildResult(np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3)))
    vox, m = _voxelize(points, params.voxel_m)
    count = np.bincount(vox, minlength=m).astype(np.float64)
    s1 = np.stack([np.bincount(vox, points[:, k], minlength=m) for k in range(3)], axis=1)
    centroid = s1 / count[:, None]
    # Second moments about the voxel centroid (numerically safe), per voxel.
    d = points - centroid[vox]
    s2 = np.stack([np.bincount(vox, d[:, a] * d[:, b], minlength=m)
                   for a in range(3) for b in range(3)], axis=1).reshape(m, 3, 3)
    tree = cKDTree(centroid)
    big = max(params.normal_radius_m, params.wild_radius_m)
    pairs = tree.sparse_distance_matrix(tree, big, output_type="coo_matrix")
    # Pairs of distinct voxels (a zero distance is not stored: no self pairs), then each
    # voxel with itself.
    keep = pairs.row != pairs.col
    self_pairs = np.arange(m)
    rows = np.concatenate([pairs.row[keep], self_pairs])
    cols = np.concatenate([pairs.col[keep], self_pairs])
    dist = np.concatenate([pairs.data[keep], np.zeros(m)])

    def neighbour_sum(radius: float, values: np.ndarray) -> np.ndarray:
        sel = dist <= radius
        A = sparse.csr_matrix((np.ones(int(sel.sum())), (rows[sel], cols[sel])), shape=(m, m))
        return A @ values.reshape(m, -1)

    # Normals: PCA of the union of the voxels within the normal radius.
    c_n = neighbour_sum(params.normal_radius_m, count)[:, 0]
    S1 = neighbour_sum(params.normal_radius_m, s1)
    # Σ (p pᵀ) over the union = Σ_b (S2_b + c_b μ_b μ_bᵀ).
    raw2 = (s2 + count[:, None, None] * centroid[:, :, None] * centroid[:, None, :]
            ).reshape(m, 9)
    S2 = neighbour_sum(params.normal_radius_m, raw2).reshape(m, 3, 3)
    mu = S1 / c_n[:, None]
    cov = S2 / c_n[:, None, None] - mu[:, :, None] * mu[:, None, :]
    _, vecs = np.linalg.eigh(cov)
    normals = vecs[:, :, 0]
    normals[normals @ up < 0] *= -1.0
    ok = c_n >= params.min_normal_points
    normals[~ok] = np.nan
    # Eq. 7 over the voxels within r, weighted by their point counts; i itself excluded.
    w = np.where(ok, count, 0.0)
    sum_n = neighbour_sum(params.wild_radius_m, np.nan_to_num(normals) * w[:, None])
    phi = neighbour_sum(params.wild_radius_m, w)[:, 0] - 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        wild = (np.einsum("ij,ij->i", normals, sum_n) - 1.0) / phi
    wild[~ok | (phi < 1)] = np.nan
    return WildResult(wild[vox], np.maximum(phi, 0).astype(np.int64)[vox], normals[vox])

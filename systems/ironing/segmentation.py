"""Garment segmentation on the ironing board (Estévez et al. §4.1, eqs. 5–6).

1. **Board plane.** Planes are extracted from the cloud by successive RANSAC (distance
   threshold 0.02 m; our vectorised numpy RANSAC, deterministic for a seed, where Open3D's
   ``segment_plane`` is multi-threaded and gave different planes from run to run). The
   board is, of the planes whose normal is aligned with the world Z axis, the one with the
   highest Z, except that a thick folded garment forms a horizontal plane of its own on the
   board: a horizontal plane less than ``garment_max_height_m`` above another one is taken
   as garment, and the board is the lowest plane of such a stack. The board plane is refit
   by least squares to its inliers and oriented with its normal up.
2. **Candidates.** The points from just below the plane (−threshold) to
   ``garment_max_height_m`` above it. The paper takes the RANSAC inliers only, which lose
   the crest of any wrinkle taller than the 0.02 m threshold; we keep those points too.
3. **Colour clusters** (eqs. 5–6). Garment and board are assumed linearly separable in
   colour; k-means with k = k_G + k_B = 1 + 1 = 2 on the feature vector (x, y, z, h, s, v)
   (RGB converted to HSV), each feature scaled by ``feature_weights``, minimises the
   within-cluster sum of squares (eq. 6).
4. **Labelling.** The clusters are labelled from their centroids and the board's
   orientation: in the board frame (its principal in-plane axes), the board cluster spreads
   over the board's extent while the garment, lying on it, is compact, so the garment is
   the cluster with the smaller spread about its centroid, each axis normalised by the
   board's extent along it. Two clusters that do not differ in colour (HSV-cone distance
   below ``min_color_distance``) mean that there is no garment, only board.
5. **Outliers.** Euclidean clustering of the garment cluster (Open3D ``cluster_dbscan`` with
   ``min_points`` = 1, i.e. connected components at distance ``cluster_eps_m``, run on
   4 mm voxel centroids for speed); the largest cluster is the garment.

A cloud without colours cannot be split by eq. 5; its board-plane candidates (after step 5)
stand in for the garment (``method = "board-plane (no colour)"``): wrinkles are still found,
as the bare board is flat, but wrinkleness is then relative to the board area.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from skimage.color import rgb2hsv

from systems.ironing.clouds import CloudArrays, cloud_arrays, to_open3d

COLOR_METHOD = "color k-means"
NO_COLOR_METHOD = "board-plane (no colour)"


@dataclass(frozen=True)
class SegmentationParams:
    """Parameters of the segmentation of §4.1 (paper values from §5.2)."""

    ransac_threshold_m: float = 0.02  # RANSAC distance threshold (§5.2)
    ransac_iterations: int = 1000  # ours
    max_planes: int = 4  # ours: planes extracted by successive RANSAC
    min_plane_fraction: float = 0.05  # ours: a plane holds at least this fraction of points
    min_plane_points: int = 50  # ours
    max_board_tilt_deg: float = 15.0  # ours: "normal aligned with the global Z axis"
    up_W: tuple[float, float, float] = (0.0, 0.0, 1.0)  # the global Z axis
    garment_max_height_m: float = 0.10  # ours: candidates up to this height above the board
    kmeans_k: int = 2  # k = k_G + k_B = 1 + 1 (§4.1)
    kmeans_iterations: int = 100  # ours: Lloyd iterations at most
    # ours (eq. 6 gives none): weights of the feature vector x = (x, y, z, h, s, v). With
    # equal weights the ~1 m spatial spread outweighs colour differences of ~0.3 and
    # k-means splits the board by position; hue is noise on unsaturated (white, grey)
    # colours. Tuned on the real textiles/ captures.
    feature_weights: tuple[float, ...] = (0.3, 0.3, 0.3, 0.3, 1.0, 1.0)
    min_color_distance: float = 0.15  # ours: cluster colours closer than this → no garment
    cluster_eps_m: float = 0.01  # ours: Euclidean clustering distance
    cluster_min_points: int = 1  # DBSCAN core size; 1 = Euclidean clustering
    cluster_voxel_m: float = 0.004  # ours: cluster voxel centroids of this size (speed)
    min_garment_points: int = 200  # ours: a smaller garment is "no garment"
    seed: int = 0  # ours: RANSAC and k-means seed (deterministic results)

    def __post_init__(self) -> None:
        if not self.ransac_threshold_m > 0:
            raise ValueError(f"ransac_threshold_m must be positive: {self.ransac_threshold_m}")
        if self.kmeans_k != 2:
            raise ValueError("§4.1 labels exactly two colour clusters (k = 2)")
        if len(self.feature_weights) != 6:
            raise ValueError("feature_weights has one weight per (x, y, z, h, s, v)")
        if not 0 <= self.max_board_tilt_deg < 90:
            raise ValueError("max_board_tilt_deg must be in [0, 90)")
        if not self.garment_max_height_m > 0:
            raise ValueError("garment_max_height_m must be positive")


@dataclass(frozen=True)
class BoardPlane:
    """The board plane: unit ``normal`` (up), a point ``point`` on it (the inliers'
    centroid), its in-plane principal axes ``axes`` (2, 3) and half-extents (2,), its
    inliers' indices (into the finite points) and the candidate planes considered."""

    normal: np.ndarray
    point: np.ndarray
    axes: np.ndarray
    half_extents: np.ndarray
    inliers: np.ndarray
    n_planes: int


@dataclass(frozen=True)
class GarmentSegmentation:
    """The garment's points in the world frame and the board plane they lie on.

    ``garment_index`` (G,) indexes the input cloud (NaN points included, so an organized
    cloud's pixel is ``divmod(index, width)``); ``points_W`` (G, 3), ``colors`` (G, 3) or
    None; ``board_normal_W`` and ``board_point_W`` define the board plane. Empty (G = 0)
    with a ``reason`` when there is no garment.
    """

    garment_index: np.ndarray
    points_W: np.ndarray
    colors: np.ndarray | None
    board_normal_W: np.ndarray
    board_point_W: np.ndarray
    method: str = COLOR_METHOD
    reason: str = ""
    info: dict = field(default_factory=dict)

    @property
    def is_empty(self) -> bool:
        return len(self.points_W) == 0

    @classmethod
    def empty(cls, reason: str, board: BoardPlane | None = None, **info
              ) -> GarmentSegmentation:
        nan3 = np.full(3, np.nan)
        return cls(np.zeros(0, np.int64), np.zeros((0, 3)), None,
                   nan3 if board is None else board.normal,
                   nan3 if board is None else board.point, "", reason, dict(info))


def _fit_plane(points: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                              np.ndarray, np.ndarray]:
    """Least-squares plane of points: normal (towards ``up``), centroid, principal in-plane
    axes (2, 3) (largest spread first) and half-extents along them (2nd–98th percentile)."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    n = vt[2] if vt[2] @ up >= 0 else -vt[2]
    axes = vt[:2]
    coords = (points - c) @ axes.T
    lo, hi = np.percentile(coords, [2, 98], axis=0)
    half = np.maximum((hi - lo) / 2, 1e-6)
    return n, c, axes, half


def ransac_plane(points: np.ndarray, threshold_m: float, iterations: int,
                 rng: np.random.Generator, score_sample: int = 5_000
                 ) -> tuple[np.ndarray, float, np.ndarray]:
    """RANSAC plane (Fischler & Bolles 1981): ``iterations`` planes through random point
    triples, scored by their inliers (distance < ``threshold_m``) on a random sample of
    ``score_sample`` points, the best refit by least squares to all its inliers. Vectorised
    over the hypotheses and deterministic for a given ``rng``. Returns the unit normal n,
    the offset d (n·p + d = 0 on the plane) and the inlier indices."""
    n_pts = len(points)
    sample = points if n_pts <= score_sample else points[rng.choice(n_pts, score_sample,
                                                                    replace=False)]
    tri = points[rng.integers(0, n_pts, size=(iterations, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-12
    normals = normals[ok] / norm[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, tri[ok, 0])
    if len(normals) == 0:
        return np.array([0.0, 0.0, 1.0]), 0.0, np.zeros(0, np.int64)
    scores = np.zeros(len(normals), np.int64)
    for k in range(0, len(normals), 64):
        dist = np.abs(sample @ normals[k:k + 64].T + offsets[k:k + 64])
        scores[k:k + 64] = (dist < threshold_m).sum(axis=0)
    best = int(np.argmax(scores))
    n, d = normals[best], offsets[best]
    for _ in range(2):  # least-squares refinement on the inliers
        inl = np.flatnonzero(np.abs(points @ n + d) < threshold_m)
        if len(inl) < 3:
            break
        c = points[inl].mean(axis=0)
        n_new = np.linalg.svd(points[inl] - c, full_matrices=False)[2][2]
        n = n_new if n_new @ n >= 0 else -n_new
        d = -float(n @ c)
    inl = np.flatnonzero(np.abs(points @ n + d) < threshold_m)
    return n, float(d), inl


def find_board_plane(points: np.ndarray, params: SegmentationParams = SegmentationParams()
                     ) -> BoardPlane | str:
    """The board plane of §4.1 among planes found by successive RANSAC, or the reason
    why there is none.

    The board is the highest plane whose normal is within ``max_board_tilt_deg`` of world
    Z. A horizontal plane less than ``garment_max_height_m`` above another one is taken to
    be a layer of garment lying on it (a thick folded garment forms its own plane above the
    board's): the board is the lowest plane of such a stack.
    """
    up = np.asarray(params.up_W, dtype=np.float64)
    up = up / np.linalg.norm(up)
    n_all = len(points)
    min_inliers = max(params.min_plane_points, int(params.min_plane_fraction * n_all), 3)
    remaining = np.arange(n_all)
    cos_tilt = np.cos(np.radians(params.max_board_tilt_deg))
    rng = np.random.default_rng(params.seed)
    horizontal: list[tuple[float, np.ndarray]] = []
    n_planes = 0
    for _ in range(params.max_planes):
        if len(remaining) < min_inliers:
            break
        normal, _, inl = ransac_plane(points[remaining], params.ransac_threshold_m,
                                      params.ransac_iterations, rng)
        if len(inl) < min_inliers:
            break
        n_planes += 1
        idx = remaining[inl]
        if abs(normal @ up) >= cos_tilt:
            horizontal.append((float(np.median(points[idx] @ up)), idx))
        remaining = np.delete(remaining, inl)
    if not horizontal:
        return (f"no plane with its normal within {params.max_board_tilt_deg}° of world Z "
                f"among the {n_planes} RANSAC planes (no ironing board)")
    horizontal.sort(key=lambda hp: -hp[0])
    k = 0
    while (k + 1 < len(horizontal)
           and horizontal[k][0] - horizontal[k + 1][0] < params.garment_max_height_m):
        k += 1
    idx = horizontal[k][1]
    n, c, axes, half = _fit_plane(points[idx], up)
    return BoardPlane(n, c, axes, half, idx, n_planes)


def kmeans(features: np.ndarray, k: int, iterations: int, rng: np.random.Generator,
           tol: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """Lloyd's k-means (eq. 6: arg min_S Σ_i Σ_{x∈S_i} ‖x − μ_i‖²) with k-means++ seeding
    (Arthur & Vassilvitskii 2007), vectorised in numpy. Returns (centroids (k, D), labels
    (N,)); stops when at most a fraction ``tol`` of the labels changes in an iteration."""
    x = np.asarray(features, dtype=np.float64)
    n = len(x)
    centroids = np.empty((k, x.shape[1]))
    centroids[0] = x[rng.integers(n)]
    d2 = np.sum((x - centroids[0]) ** 2, axis=1)
    for i in range(1, k):
        total = d2.sum()
        j = rng.integers(n) if total <= 0 else rng.choice(n, p=d2 / total)
        centroids[i] = x[j]
        d2 = np.minimum(d2, np.sum((x - centroids[i]) ** 2, axis=1))
    labels = np.full(n, -1, dtype=np.int64)
    for _ in range(iterations):
        # ‖x − μ‖² up to the per-point constant ‖x‖², which does not change the arg min.
        dist = np.sum(centroids**2, axis=1)[None, :] - 2.0 * (x @ centroids.T)
        new = np.argmin(dist, axis=1)
        changed = np.count_nonzero(new != labels)
        labels = new
        counts = np.bincount(labels, minlength=k)
        filled = counts > 0
        sums = np.stack([np.bincount(labels, weights=x[:, d], minlength=k)
                         for d in range(x.shape[1])], axis=1)
        centroids[filled] = sums[filled] / counts[filled, None]
        if changed <= tol * n:
            break
    return centroids, labels


def _hsv_cone(hsv: np.ndarray) -> np.ndarray:
    """HSV as a point of the HSV cone (s·cos 2πh, s·sin 2πh, v): hue is circular and
    undefined at zero saturation, so colour distances are measured here."""
    ang = 2 * np.pi * hsv[:, 0]
    return np.stack([hsv[:, 1] * np.cos(ang), hsv[:, 1] * np.sin(ang), hsv[:, 2]], axis=1)


def largest_euclidean_cluster(points: np.ndarray, eps: float, min_points: int,
                              voxel_m: float) -> np.ndarray:
    """Indices of the largest Euclidean cluster (Open3D DBSCAN at distance ``eps``).

    With ``voxel_m`` > 0 the clustering runs on the centroids of the occupied voxels (each
    weighted by its point count in the cluster sizes) and every point takes its voxel's
    label: the same clusters up to ~voxel_m at their gaps, far faster on dense clouds.
    """
    if voxel_m > 0:
        keys = np.floor((points - points.min(axis=0)) / voxel_m).astype(np.int64)
        _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
        centres = np.stack([np.bincount(inverse, weights=points[:, d]) for d in range(3)],
                           axis=1) / counts[:, None]
    else:
        inverse = np.arange(len(points))
        counts = np.ones(len(points), np.int64)
        centres = points
    labels = np.asarray(to_open3d(centres).cluster_dbscan(eps, min_points), dtype=np.int64)
    if labels.size == 0 or labels.max() < 0:
        return np.zeros(0, np.int64)
    sizes = np.bincount(labels[labels >= 0], weights=counts[labels >= 0])
    return np.flatnonzero(labels[inverse] == int(np.argmax(sizes)))


def segment_garment(cloud_W: o3d.geometry.PointCloud | np.ndarray | CloudArrays,
                    params: SegmentationParams = SegmentationParams()) -> GarmentSegmentation:
    """The garment on the ironing board (§4.1) in a world-frame cloud (Z up).

    Returns an empty result with a reason for an empty cloud, no board, or no garment.
    """
    arrays = cloud_W if isinstance(cloud_W, CloudArrays) else cloud_arrays(cloud_W)
    pts = arrays.points
    n_in = arrays.input_size
    if len(pts) < max(params.min_plane_points, 3):
        return GarmentSegmentation.empty(
            f"empty cloud: {len(pts)} finite points of {n_in}", n_input=n_in)
    board = find_board_plane(pts, params)
    if isinstance(board, str):
        return GarmentSegmentation.empty(board, n_input=n_in)
    h = (pts - board.point) @ board.normal
    cand = np.flatnonzero((h >= -params.ransac_threshold_m)
                          & (h <= params.garment_max_height_m))
    info = {"n_input": n_in, "n_finite": len(pts), "n_board_plane": len(board.inliers),
            "n_candidates": len(cand), "n_planes": board.n_planes}
    colors = arrays.colors
    if colors is None or len(cand) < 2:
        method = NO_COLOR_METHOD
        garment = cand
    else:
        method = COLOR_METHOD
        hsv = rgb2hsv(colors[cand])
        feats = np.concatenate([pts[cand], hsv], axis=1) * np.asarray(params.feature_weights)
        rng = np.random.default_rng(params.seed)
        _, labels = kmeans(feats, params.kmeans_k, params.kmeans_iterations, rng)
        sizes = np.bincount(labels, minlength=2)
        if sizes.min() == 0:
            return GarmentSegmentation.empty(
                "no garment: the board plane holds a single colour cluster", board, **info)
        cone = _hsv_cone(hsv)
        cone_means = np.stack([cone[labels == k].mean(axis=0) for k in range(2)])
        color_dist = float(np.linalg.norm(cone_means[0] - cone_means[1]))
        info["color_distance"] = color_dist
        if color_dist < params.min_color_distance:
            return GarmentSegmentation.empty(
                f"no garment: the two colour clusters on the board differ by {color_dist:.3f}"
                f" < min_color_distance = {params.min_color_distance} (bare board)",
                board, **info)
        coords = (pts[cand] - board.point) @ board.axes.T / board.half_extents
        spread = np.array([np.sum(np.var(coords[labels == k], axis=0)) for k in range(2)])
        info["cluster_spread"] = spread.tolist()
        garment = cand[labels == int(np.argmin(spread))]
    if len(garment) < params.min_garment_points:
        return GarmentSegmentation.empty(
            f"no garment: {len(garment)} garment points < min_garment_points = "
            f"{params.min_garment_points}", board, **info)
    keep = largest_euclidean_cluster(pts[garment], params.cluster_eps_m,
                                     params.cluster_min_points, params.cluster_voxel_m)
    garment = garment[keep]
    info["n_garment"] = len(garment)
    if len(garment) < params.min_garment_points:
        return GarmentSegmentation.empty(
            f"no garment: the largest Euclidean cluster has {len(garment)} points < "
            f"min_garment_points = {params.min_garment_points}", board, **info)
    return GarmentSegmentation(
        arrays.index[garment], pts[garment],
        None if colors is None else colors[garment], board.normal, board.point, method, "",
        info)

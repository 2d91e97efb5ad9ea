"""§3.1, first half: the working plane and the garment's points.

"RANSAC [26] is used to find the working plane, which is then removed from the point cloud.
The remaining points are grouped using Euclidean Clustering [27], and the largest cluster is
labeled as the garment."

* **Working plane.** RANSAC (``systems.ironing.segmentation.ransac_plane``) on the finite
  points; its normal is turned towards ``up_W`` and must lie within ``max_plane_tilt_deg`` of
  it, else the next RANSAC plane of the remaining points is tried.
* **Garment, "geometry"** (the paper): the points more than ``plane_threshold_m`` above the
  plane (its RANSAC inliers and whatever lies below it are removed) and less than
  ``max_garment_height_m``; the largest Euclidean cluster of them is the garment.
* **Garment, "color"** (ours): on a single Kinect-class frame a towel's single layer lies
  inside the table's depth noise (on ``towel01_1_fold`` the bare table spans −5…+6 mm about
  its best plane, 5–95 %, the towel's single layer ≈ +3 mm), which the paper avoided with a
  Kinect Fusion reconstruction. When the cloud has colours, the garment is then the ironing
  segmentation's (§4.1: colour k-means with k = 2 on the plane's candidates, eqs. 5–6, and
  the same largest Euclidean cluster), and the working plane is refit by RANSAC to the
  *other* points, so that a thick garment cannot tilt it. "auto" uses colour when it finds a
  garment and falls back to geometry when it does not (a white garment on a white table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage as ndi

from systems.grasp.cloud import plane_basis
from systems.ironing.clouds import CloudArrays
from systems.ironing.segmentation import (
    SegmentationParams,
    largest_euclidean_cluster,
    ransac_plane,
    segment_garment,
)
from systems.unfolding.params import UnfoldParams

GEOMETRY = "geometry"
COLOR = "color k-means"


@dataclass(frozen=True)
class WorkingPlane:
    """The plane the garment lies on: unit ``normal_W`` (towards up), a point ``point_W`` on
    it (its inliers' centroid) and its inlier count."""

    normal_W: np.ndarray
    point_W: np.ndarray
    n_inliers: int

    def heights(self, points_W: np.ndarray) -> np.ndarray:
        """Signed distances of (N, 3) points above the plane [m]."""
        return (np.asarray(points_W) - self.point_W) @ self.normal_W


@dataclass(frozen=True)
class GarmentPoints:
    """The garment's points: ``index`` (G,) into the input cloud (NaN points included, so an
    organized cloud's pixel is ``divmod(index, width)``), ``points_W`` (G, 3), their
    ``heights`` (G,) above ``plane`` and the segmentation ``method`` used."""

    index: np.ndarray
    points_W: np.ndarray
    heights: np.ndarray
    plane: WorkingPlane
    method: str


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def fit_working_plane(points_W: np.ndarray, params: UnfoldParams) -> WorkingPlane | str:
    """The working plane of §3.1 by RANSAC: the largest plane whose normal lies within
    ``max_plane_tilt_deg`` of ``up_W`` among up to ``max_planes`` successive RANSAC planes;
    or the reason why there is none."""
    up = _unit(params.up_W)
    min_inliers = max(3, params.min_garment_points // 4)
    rng = np.random.default_rng(params.seed)
    remaining = np.asarray(points_W, dtype=np.float64)
    cos_tilt = np.cos(np.radians(params.max_plane_tilt_deg))
    for _ in range(params.max_planes):
        if len(remaining) < min_inliers:
            break
        n, _, inl = ransac_plane(remaining, params.plane_threshold_m, params.ransac_iterations,
                                 rng)
        if len(inl) < min_inliers:
            break
        n = n if n @ up >= 0 else -n
        if n @ up >= cos_tilt:
            return WorkingPlane(n, remaining[inl].mean(axis=0), len(inl))
        remaining = np.delete(remaining, inl, axis=0)
    return (f"no working plane: no RANSAC plane of ≥ {min_inliers} points has its normal "
            f"within {params.max_plane_tilt_deg}° of up {tuple(params.up_W)}")


def _geometric_garment(cloud: CloudArrays, params: UnfoldParams
                       ) -> GarmentPoints | str:
    plane = fit_working_plane(cloud.points, params)
    if isinstance(plane, str):
        return plane
    h = plane.heights(cloud.points)
    above = np.flatnonzero((h > params.plane_threshold_m) & (h < params.max_garment_height_m))
    if len(above) < params.min_garment_points:
        return (f"no garment: {len(above)} points more than {params.plane_threshold_m} m above "
                f"the working plane (< min_garment_points = {params.min_garment_points})")
    keep = above[largest_euclidean_cluster(cloud.points[above], params.cluster_eps_m, 1,
                                           params.cluster_voxel_m)]
    if len(keep) < params.min_garment_points:
        return (f"no garment: the largest Euclidean cluster above the working plane has "
                f"{len(keep)} points (< min_garment_points = {params.min_garment_points})")
    return GarmentPoints(cloud.index[keep], cloud.points[keep], h[keep], plane, GEOMETRY)


def _color_garment(cloud: CloudArrays, params: UnfoldParams) -> GarmentPoints | str:
    seg = segment_garment(cloud, SegmentationParams(
        up_W=tuple(params.up_W), max_board_tilt_deg=params.max_plane_tilt_deg,
        garment_max_height_m=min(params.max_garment_height_m, 0.10),
        cluster_eps_m=params.cluster_eps_m, cluster_voxel_m=params.cluster_voxel_m,
        min_garment_points=params.min_garment_points, seed=params.seed))
    if seg.is_empty:
        return seg.reason
    in_garment = np.zeros(cloud.input_size, dtype=bool)
    in_garment[seg.garment_index] = True
    others = cloud.points[~in_garment[cloud.index]]
    plane = fit_working_plane(others, params)
    if isinstance(plane, str):
        return plane
    return GarmentPoints(seg.garment_index, seg.points_W, plane.heights(seg.points_W), plane,
                         COLOR)


def garment_points(cloud: CloudArrays, params: UnfoldParams | None = None
                   ) -> GarmentPoints | str:
    """The garment's points and the working plane (§3.1), or the reason for "no garment".

    ``cloud`` holds the finite points in a world frame whose ``up_W`` is up (and colours in
    [0, 1] or None); see the module docstring for the methods.
    """
    params = UnfoldParams() if params is None else params
    if len(cloud.points) < params.min_garment_points:
        return (f"no garment: the cloud has {len(cloud.points)} finite points of "
                f"{cloud.input_size} (< min_garment_points = {params.min_garment_points})")
    method = params.segmentation
    if method == "color" or (method == "auto" and cloud.colors is not None):
        if cloud.colors is None:
            raise ValueError("segmentation='color' needs a cloud with colours")
        found = _color_garment(cloud, params)
        if not isinstance(found, str) or method == "color":
            return found
    return _geometric_garment(cloud, params)


CLIP_SIGMAS = 3.0  # the σ-clipping of plane_noise: values beyond 3 σ are outliers
CLIP_ITERATIONS = 5


def clipped_sigma(values: np.ndarray) -> float:
    """A robust standard deviation: iterated 3σ clipping about the mean (started at the
    median and the MAD), NaN for no value. Not the MAD: depth from a structured-light sensor is
    quantized in disparity (an Xtion at 1.2 m steps 4.2 mm, more than its σ), so that more
    than half of a frame's table pixels can share one level and the MAD is then 0; the
    clipped standard deviation counts the quantization as the noise it is."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan")
    # The start must be robust too: another surface in view (the floor past the table's
    # edge, the arm) can be a large share of the values. The MAD ignores up to half; when
    # it is 0 (quantized values), one quantization level (the smallest non-zero deviation)
    # starts the clipping instead, which then keeps the neighbouring levels.
    centre = float(np.median(v))
    dev = np.abs(v - centre)
    sigma = 1.4826 * float(np.median(dev))
    if sigma == 0:
        positive = dev[dev > 0]
        sigma = float(positive.min()) if positive.size else 0.0
    for _ in range(CLIP_ITERATIONS):
        kept = v[np.abs(v - centre) <= CLIP_SIGMAS * sigma]
        if kept.size == 0:
            break
        centre, new = float(kept.mean()), float(kept.std())
        if new == sigma:
            break
        sigma = new
    return sigma


def plane_noise(cloud: CloudArrays, garment: GarmentPoints, cell_m: float, gap_m: float,
                ring_m: float) -> tuple[float, int]:
    """The depth noise σ_t of the working plane next to the garment: the robust standard
    deviation (:func:`clipped_sigma`) of the heights above the plane of the cloud's points that lie,
    in the plane, between ``gap_m`` and ``gap_m + ring_m`` from the garment (the table
    around it: near enough to share its distance to the sensor and the plane fit's local
    error, off the garment's ragged edge and flying pixels); and how many points that is.
    (NaN, 0) when the ring holds no point.

    The distances to the garment are measured on a ``cell_m`` grid of its points."""
    plane = garment.plane
    basis = np.array(plane_basis(plane.normal_W))
    uv_g = (garment.points_W - plane.point_W) @ basis.T
    reach = gap_m + ring_m
    lo = uv_g.min(axis=0) - reach - cell_m
    shape = tuple(np.floor((uv_g.max(axis=0) + reach + cell_m - lo) / cell_m).astype(int) + 1)
    occupied = np.zeros(shape, dtype=bool)
    ij = np.floor((uv_g - lo) / cell_m).astype(int)
    occupied[ij[:, 0], ij[:, 1]] = True
    distance = ndi.distance_transform_edt(~occupied) * cell_m
    not_garment = np.ones(cloud.input_size, dtype=bool)
    not_garment[garment.index] = False
    others = cloud.points[not_garment[cloud.index]]
    uv = (others - plane.point_W) @ basis.T
    ij = np.floor((uv - lo) / cell_m).astype(int)
    inside = np.all((ij >= 0) & (ij < np.array(shape)), axis=1)
    d = np.full(len(others), np.inf)
    d[inside] = distance[ij[inside, 0], ij[inside, 1]]
    ring = (d >= gap_m) & (d <= reach)
    h = plane.heights(others[ring])
    if h.size == 0:
        return float("nan"), 0
    return clipped_sigma(h), int(h.size)

"""§3.1, second half: the garment's bounding box and its bucket grid (height map, occupancy).

"The moments of inertia of those points are computed, and used to obtain the bounding box of
the garment. This bounding box, along with the estimated distance between points [...] is
used to compute a 2D projection [...]. The bounding box is discretized along the local X and
Y axes into a set of buckets [...]. For each of these buckets, the point belonging to the
bucket with the highest distance to the XY plane local to the bounding box is recorded."

The box's local Z is the working plane's normal (for a garment lying on the plane it is the
axis of largest moment of inertia; taking the RANSAC normal keeps the heights above the table
itself), its local X and Y the principal axes of the points' in-plane second moments. Map
pixels are ``[row, col]``: columns run along X, rows along Y, and X × Y = −Z, so that the map
looks like a camera's image taken from above (not mirrored).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from systems.grasp.cloud import plane_basis
from systems.unfolding.garment_points import GarmentPoints


@dataclass(frozen=True)
class MapFrame:
    """The height map's frame: the plane point ``origin_W``, axes ``axes_W`` (3, 3) = rows
    (X, Y, Z) in the world, the plane coordinates ``corner`` (x, y) of the grid's corner, the
    bucket side ``cell_m`` and the grid ``shape`` (rows, cols). Bucket (r, c) covers
    x ∈ corner_x + [c, c + 1) cell, y ∈ corner_y + [r, r + 1) cell. Continuous pixel
    coordinates put pixel centres at integers (as OpenCV and scikit-image do): the bucket of
    a continuous pixel is its rounded value."""

    origin_W: np.ndarray
    axes_W: np.ndarray
    corner: np.ndarray
    cell_m: float
    shape: tuple[int, int]

    def to_world(self, rc, height=0.0) -> np.ndarray:
        """World points (K, 3) of continuous map pixels ``rc`` (K, 2) at ``height`` (scalar
        or (K,)) above the plane: the transformations of §3.1 reverted (§3.3, last
        paragraph)."""
        rc = np.atleast_2d(np.asarray(rc, dtype=np.float64))
        x = self.corner[0] + (rc[:, 1] + 0.5) * self.cell_m
        y = self.corner[1] + (rc[:, 0] + 0.5) * self.cell_m
        h = np.broadcast_to(np.asarray(height, dtype=np.float64), x.shape)
        return (self.origin_W + x[:, None] * self.axes_W[0] + y[:, None] * self.axes_W[1]
                + h[:, None] * self.axes_W[2])

    def to_map(self, p_W) -> tuple[np.ndarray, np.ndarray]:
        """Continuous map pixels (K, 2) and heights above the plane (K,) of world points."""
        d = np.atleast_2d(np.asarray(p_W, dtype=np.float64)) - self.origin_W
        local = d @ self.axes_W.T
        rc = np.column_stack([(local[:, 1] - self.corner[1]) / self.cell_m - 0.5,
                              (local[:, 0] - self.corner[0]) / self.cell_m - 0.5])
        return rc, local[:, 2]


@dataclass(frozen=True)
class HeightMap:
    """The bucket grid of §3.1: ``height`` (rows, cols), the highest height above the plane
    of the garment points in each bucket [m] (NaN where empty); ``occupancy`` (bool), whether
    the bucket holds any point; ``top_index`` (int64), the input index of the highest point
    (−1 where empty); and the grid's ``frame``."""

    height: np.ndarray
    occupancy: np.ndarray
    top_index: np.ndarray
    frame: MapFrame


def inertia_axes(xy: np.ndarray) -> np.ndarray:
    """Principal axes (2, 2), rows, of the second moments of (N, 2) in-plane points, the one
    of smallest moment of inertia (largest spread) first; signs fixed so that the first has a
    non-negative first component and the pair is right-handed."""
    centred = xy - xy.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    a = vecs[:, 1]  # largest spread
    if a[0] < 0 or (a[0] == 0 and a[1] < 0):
        a = -a
    return np.array([a, [-a[1], a[0]]])


def point_spacing(xy: np.ndarray, sample: int = 5000, seed: int = 0) -> float:
    """The median distance between a point and its nearest neighbour, in the plane [m]
    ("the estimated distance between points", §3.1), over a sample of the points; NaN for
    fewer than two distinct points."""
    if len(xy) < 2:
        return float("nan")
    tree = cKDTree(xy)
    idx = (np.arange(len(xy)) if len(xy) <= sample
           else np.random.default_rng(seed).choice(len(xy), sample, replace=False))
    dist, _ = tree.query(xy[idx], k=8)
    dist = dist[:, 1:]
    nearest = np.where(dist > 0, dist, np.inf).min(axis=1)
    nearest = nearest[np.isfinite(nearest)]
    return float(np.median(nearest)) if len(nearest) else float("nan")


def map_frame(garment: GarmentPoints, cell_m: float, pad_cells: int,
              max_cells: int) -> MapFrame:
    """The bounding box of the garment (principal axes of its in-plane moments) discretised
    into ``cell_m`` buckets, with ``pad_cells`` empty buckets around it.

    Raises:
        ValueError: the grid would have more than ``max_cells`` buckets (units not metres?).
    """
    n = garment.plane.normal_W
    b1, b2 = plane_basis(n)
    d = garment.points_W - garment.plane.point_W
    uv = np.column_stack([d @ b1, d @ b2])
    ax = inertia_axes(uv)
    e1 = ax[0, 0] * b1 + ax[0, 1] * b2
    e2 = ax[1, 0] * b1 + ax[1, 1] * b2
    if np.cross(e1, e2) @ n > 0:
        e2 = -e2
    axes = np.array([e1, e2, n])
    local = d @ axes[:2].T
    lo = local.min(axis=0) - pad_cells * cell_m
    hi = local.max(axis=0) + pad_cells * cell_m
    cols, rows = (np.floor((hi - lo) / cell_m).astype(np.int64) + 1)
    if rows * cols > max_cells:
        raise ValueError(f"cloud: a height map of {cell_m:.4g}-unit buckets over this garment "
                         f"needs {rows}×{cols} buckets (> {max_cells}); is the cloud in metres?")
    return MapFrame(garment.plane.point_W.copy(), axes, lo, float(cell_m), (int(rows),
                                                                             int(cols)))


def _bucket_of_points(garment: GarmentPoints, frame: MapFrame) -> np.ndarray:
    """(N,) flat index (row · cols + col) of the bucket each garment point falls into."""
    rc, _ = frame.to_map(garment.points_W)
    rows, cols = frame.shape
    r = np.clip(np.floor(rc[:, 0] + 0.5).astype(np.int64), 0, rows - 1)
    c = np.clip(np.floor(rc[:, 1] + 0.5).astype(np.int64), 0, cols - 1)
    return r * cols + c


def region_surface_height(garment: GarmentPoints, frame: MapFrame, region: np.ndarray
                          ) -> float:
    """The median height above the plane of the garment points in the buckets of
    ``region`` (bool, the map's shape): the region's surface. The height map's per-bucket
    maxima lie above it by about the depth noise (the largest of a bucket's samples). NaN
    when no point falls into the region."""
    region = np.asarray(region, dtype=bool)
    if region.shape != frame.shape:
        raise ValueError(f"region has shape {region.shape}, the map {frame.shape}")
    inside = region.ravel()[_bucket_of_points(garment, frame)]
    return float(np.median(garment.heights[inside])) if inside.any() else float("nan")


def disc_mask(shape: tuple[int, int], center_rc: np.ndarray, radius_px: float) -> np.ndarray:
    """The buckets of a map of ``shape`` whose centres lie within ``radius_px`` of
    ``center_rc`` (row, col)."""
    r, c = np.ogrid[:shape[0], :shape[1]]
    return (r - center_rc[0]) ** 2 + (c - center_rc[1]) ** 2 <= radius_px ** 2


def local_step(garment: GarmentPoints, frame: MapFrame, region: np.ndarray,
               mask: np.ndarray, center_rc: np.ndarray, radius_px: float
               ) -> tuple[float, float]:
    """The surface heights (`region_surface_height`) near ``center_rc``: of ``region``
    within ``radius_px``, and of the rest of the garment's ``mask`` within twice that (the
    layer beyond the region's border there; 0, the working plane, where none is). The first
    is NaN when no garment point of the region lies that near."""
    near = disc_mask(frame.shape, center_rc, radius_px)
    top = region_surface_height(garment, frame, region & near)
    beyond = mask & ~region & disc_mask(frame.shape, center_rc, 2.0 * radius_px)
    below = region_surface_height(garment, frame, beyond) if beyond.any() else float("nan")
    return top, below if np.isfinite(below) else 0.0


def bucket_height_map(garment: GarmentPoints, frame: MapFrame) -> HeightMap:
    """The height map and occupancy of §3.1: each bucket records the highest garment point
    (largest height above the plane) falling into it, and whether any point does."""
    rows, cols = frame.shape
    cell = _bucket_of_points(garment, frame)
    order = np.lexsort((-garment.heights, cell))  # by bucket, highest first
    first = order[np.r_[True, cell[order][1:] != cell[order][:-1]]]
    height = np.full(rows * cols, np.nan)
    top = np.full(rows * cols, -1, dtype=np.int64)
    height[cell[first]] = garment.heights[first]
    top[cell[first]] = garment.index[first]
    height = height.reshape(rows, cols)
    return HeightMap(height, np.isfinite(height), top.reshape(rows, cols), frame)

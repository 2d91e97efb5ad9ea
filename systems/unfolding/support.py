"""The surface the garment lies on, as the camera sees it, and how far a place may go on it.

The paper's place point mirrors the pick about the fold edge (§3.3). When the fold edge is
wrong, or the garment has shifted, the mirror can lie past the table's edge, and a flap
laid there drags the garment over the edge (unfolding benchmark at `d1053c2`: 7 of 76
executed places lay off the table; a T-shirt ended on the floor). Ours: the working plane's
visible extent bounds the place.

* :func:`support_outline`: the convex hull, in world x–y, of the cloud's points on the
  working plane (within ``threshold_m`` of it), its small separate parts left out: the
  table top the camera sees, including what the garment hides inside it.
* :func:`place_fraction_within`: the largest f in [0, 1] for which pick + f (place − pick)
  lies inside that hull shrunk by a margin.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage as ndi
from scipy.spatial import ConvexHull, QhullError

# A part of the working plane's points counts as the table when it holds at least this share
# of the largest part's points: a garment lying across the table splits it into large parts;
# other tops at its height (the arm's pedestal, 4 % of the table) are small.
MIN_PART_SHARE = 0.25


def support_outline(points_W: np.ndarray, heights_m: np.ndarray, threshold_m: float,
                    cell_m: float = 0.01) -> np.ndarray:
    """The (K, 2) counter-clockwise world x–y vertices of the convex hull of the surface the
    garment lies on: the points (N, 3) whose height above the working plane ``heights_m``
    (N,) is within ``threshold_m``, in the parts of them (8-connected on a ``cell_m`` grid,
    ``cell_m`` wider than the points' spacing) that hold at least ``MIN_PART_SHARE`` of the
    largest part's points; (0, 2) when that spans no area.

    Parts, not every coplanar point: other tops at the table's height beside it are not
    where the garment can go. The garment's own points are not used: one hanging over the
    table's edge, or reaching from it to the arm's pedestal, would widen the hull past the
    edge (the unfolding benchmark's places then stopped 2–7 cm past it)."""
    points_W = np.asarray(points_W, dtype=np.float64)
    heights_m = np.asarray(heights_m, dtype=np.float64)
    if points_W.ndim != 2 or points_W.shape[1] != 3 or heights_m.shape != (len(points_W),):
        raise ValueError(f"support_outline: points (N, 3) and heights (N,) expected, got "
                         f"{points_W.shape} and {heights_m.shape}")
    if not cell_m > 0:
        raise ValueError(f"support_outline: cell_m must be > 0, got {cell_m}")
    on = points_W[np.abs(heights_m) <= threshold_m, :2]
    if len(on) < 3:
        return np.zeros((0, 2))
    ij = np.floor((on - on.min(axis=0)) / cell_m).astype(np.int64)
    grid = np.zeros(tuple(ij.max(axis=0) + 1), dtype=bool)
    grid[ij[:, 0], ij[:, 1]] = True
    labels, _ = ndi.label(grid, structure=np.ones((3, 3), dtype=bool))
    of_point = labels[ij[:, 0], ij[:, 1]]
    counts = np.bincount(of_point)
    surface = on[counts[of_point] >= MIN_PART_SHARE * counts[1:].max()]
    try:
        hull = ConvexHull(surface)
    except QhullError:  # collinear or coincident points: no area
        return np.zeros((0, 2))
    return surface[hull.vertices]  # counter-clockwise for 2-D hulls


def place_fraction_within(pick_xy: np.ndarray, place_xy: np.ndarray, outline_xy: np.ndarray,
                          margin_m: float) -> float:
    """The largest f in [0, 1] with pick + f (place − pick) inside the convex hull of
    ``outline_xy`` (K, 2) shrunk by ``margin_m``: each hull facet n · x + c ≤ 0 (Qhull's
    unit outward normals n) bounds n · (pick + f Δ) ≤ −c − margin, so f ≤ (−c − margin −
    n · pick) / (n · Δ) where n · Δ > 0. 1.0 for an outline spanning no area (no bound
    seen); 0.0 when the pick itself lies outside the shrunk hull on the way out."""
    outline = np.asarray(outline_xy, dtype=np.float64).reshape(-1, 2)
    try:
        facets = ConvexHull(outline).equations
    except (QhullError, ValueError):  # fewer than 3 points, or no area
        return 1.0
    p = np.asarray(pick_xy, dtype=np.float64)[:2]
    d = np.asarray(place_xy, dtype=np.float64)[:2] - p
    n, c = facets[:, :2], facets[:, 2]
    rate = n @ d
    out = rate > 1e-12
    if not out.any():
        return 1.0
    return float(np.clip(np.min((-c[out] - margin_m - n[out] @ p) / rate[out]), 0.0, 1.0))

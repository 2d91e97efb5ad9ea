"""§3.3 Garment pick and place points, in the height map's pixels ``[row, col]``.

"A set of paths is created, starting from the centroid of the highest region and arriving to
the midpoint of each edge of the polygon. Paths intersecting with a segment of the garment
outline other than the one used to create the path are considered invalid and discarded.
[...] The unfolding direction is determined by the candidate path whose sampled height points
have the lowest bumpiness (B) level. [...] the intersection between the selected unfolding
direction and the contour of the highest cluster is computed [...]. The pick point is the
furthest one from the approximated garment polygon edges, measured along the unfolding
direction. To obtain the place point, the pick point is mirrored using the fold edge as the
mirroring axis."

The garment outline the paths are checked against is the approximated polygon's edges. Ties
in B go to the edge that lies highest (the fold's hinge), then to the
shorter path (:func:`unfolding_direction`). The contour of the highest cluster is that of
its largest connected part (OpenCV ``findContours``, boundary pixel centres), and the
unfolding direction is the whole line through the centroid along the chosen path, so the
pick may lie behind the centroid (as it does when the fold edge is one side of the region).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from systems.unfolding.bumpiness import path_bumpiness
from systems.unfolding.geometry2d import (
    line_polyline_params,
    reflect_about_line,
    segments_cross,
)
from systems.unfolding.outline import outer_contour, polygon_edges


@dataclass(frozen=True)
class CandidatePath:
    """One candidate path: from ``start`` (the highest region's centroid) to ``end`` (the
    midpoint of polygon edge ``edge``); ``valid`` unless it crosses another outline edge;
    its bumpiness ``B`` (eq. 1, metres; NaN when invalid)."""

    edge: int
    start: np.ndarray
    end: np.ndarray
    valid: bool
    B: float


def region_part(region: np.ndarray) -> np.ndarray:
    """The largest 8-connected part of a region's bool mask."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(region.astype(np.uint8),
                                                           connectivity=8)
    if n <= 2:
        return region.astype(bool)
    return labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))


def region_centroid(region: np.ndarray) -> np.ndarray:
    """The centroid ``[row, col]`` of a bool region mask (of its largest connected part)."""
    rows, cols = np.nonzero(region_part(region))
    return np.array([rows.mean(), cols.mean()])


def path_origin(region: np.ndarray) -> np.ndarray:
    """Where the candidate paths start (§3.3, eq. 4's r = 0): the highest region's centroid
    (:func:`region_centroid`), or, when that falls outside the region, the region's pixel
    nearest to it.

    Eqs. 1–4 measure the height changes met on the way from the highest region out to each
    edge, so ``s_1`` must lie on that region. The paper leaves open a region that does not
    contain its centroid: a strip bent along the outline (the rounded hinge of a fold, which
    lies above the flat layers), a ring, an L. Its centroid lies on another layer, and every
    path then starts with the steps of that layer rather than those of the highest one: on
    the benchmark's first captures (``benchmarks/unfolding_plans.py``) the polo of seed 3001
    (hinge and collar an L, centroid on the flap below) chose an edge 19° and 31 cm from the
    fold edge, whose path stepped down once (B = 3.8 mm) where the fold edge's climbed onto
    the hinge (17 mm). The nearest pixel lies on the region's border, so that the first
    sample may be off it: eq. 3 samples path(0) too (``bumpiness.path_bumpiness``)."""
    part = region_part(region)
    c = region_centroid(region)
    r, k = np.clip(np.rint(c).astype(int), 0, np.array(part.shape) - 1)
    if part[r, k]:
        return c
    rows, cols = np.nonzero(part)
    i = int(np.argmin((rows - c[0]) ** 2 + (cols - c[1]) ** 2))
    return np.array([float(rows[i]), float(cols[i])])


def candidate_paths(centroid: np.ndarray, polygon: np.ndarray, D: np.ndarray,
                    spacing_px: float) -> list[CandidatePath]:
    """The paths from the centroid to every polygon edge's midpoint, their validity and, for
    the valid ones, their bumpiness over D sampled every ``spacing_px`` (eqs. 1–4)."""
    edges = polygon_edges(polygon)
    out = []
    for k, (a, b) in enumerate(edges):
        mid = 0.5 * (a + b)
        crosses = segments_cross(centroid, mid, edges)
        crosses[k] = False
        valid = not bool(crosses.any())
        B = path_bumpiness(D, centroid, mid, spacing_px) if valid else float("nan")
        out.append(CandidatePath(k, centroid.copy(), mid, valid, B))
    return out


def edge_height(height: np.ndarray, mask: np.ndarray, a: np.ndarray, b: np.ndarray,
                band_px: float) -> float:
    """The median height [m] of the garment pixels within ``band_px`` of the polygon edge
    a–b (pixels ``[row, col]``; NaN if none): how high the cloth lies along that edge."""
    rows, cols = np.nonzero(mask & np.isfinite(height))
    if rows.size == 0:
        return float("nan")
    p = np.column_stack([rows, cols]).astype(np.float64)
    ab = b - a
    t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    near = np.linalg.norm(p - (a + t[:, None] * ab), axis=1) <= band_px
    return float(np.median(height[rows[near], cols[near]])) if near.any() else float("nan")


def unfolding_direction(paths: list[CandidatePath], tie_m: float = 1e-12,
                        edge_heights: np.ndarray | None = None) -> int | None:
    """Index (into ``paths``) of the valid path of lowest bumpiness (§3.3), or None.

    Paths whose B is within ``tie_m`` of the lowest are tied. A flap larger than the part
    it covers overhangs it, and its two layers then reach the outline along the flap's sides
    as well as along the fold edge: every such path stays in the highest region, B = 0.
    (A wider tie, half a layer, also ties short edges at the hinge's ends, whose cloth lies
    high too, with the fold edge: measured worse.) Ours: the tie goes to the path whose edge
    lies highest
    (``edge_heights``, per polygon edge: the planner passes :func:`edge_height` × the edge's
    length): along the fold edge the cloth turns over the rounded hinge, above the flat
    layers; without heights, or among equal
    ones, to the shorter path."""
    valid = [i for i, p in enumerate(paths) if p.valid and np.isfinite(p.B)]
    if not valid:
        return None
    best = min(paths[i].B for i in valid)
    tied = [i for i in valid if paths[i].B - best <= tie_m]

    def high(i: int) -> float:
        if edge_heights is None or not np.isfinite(edge_heights[paths[i].edge]):
            return 0.0
        return -float(edge_heights[paths[i].edge])

    return min(tied, key=lambda i: (high(i), round(paths[i].B, 12),
                                    float(np.linalg.norm(paths[i].end - paths[i].start))))


def pick_point(path: CandidatePath, region: np.ndarray, inset_px: float = 0.0
               ) -> np.ndarray | None:
    """Where the unfolding direction's line meets the highest region's contour, the
    intersection furthest from the fold edge along the direction, moved ``inset_px`` along
    the direction onto the region (``UnfoldParams.pick_inset_m``); None if it misses.

    At the flap's free edge, a few millimetres in: the contour runs through the region's
    boundary pixels, and the gripper's open fingers straddle the edge and gather it as they
    close. Moved 1.5 cm onto the flap, the pick lies on the flap more surely, but the
    closing fingers then pinch the layer beneath too and the turn drags the whole garment
    (measured, single folds: towel seed 3001, coverage 0.69 instead of 1.00 after three
    actions; trousers seed 3000, 0.23 instead of 0.66 after two)."""
    contour = outer_contour(region_part(region))
    if len(contour) < 2:
        return None
    length = float(np.linalg.norm(path.end - path.start))
    if length == 0:
        return None
    d = (path.end - path.start) / length
    t = line_polyline_params(path.start, d, contour)
    if t.size == 0:
        return None
    # The distance to the fold edge's midpoint along d is length − t: furthest = smallest t.
    return path.start + (float(t.min()) + inset_px) * d


def place_point(pick: np.ndarray, fold_edge: np.ndarray) -> np.ndarray:
    """The pick point mirrored about the fold edge's line (fold_edge: (2, 2) endpoints)."""
    return reflect_about_line(pick, fold_edge[0], fold_edge[1])

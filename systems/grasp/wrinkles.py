"""Steps 3–4 of the point-cloud paper: wrinkle curves by PCA direction propagation
(Algorithm 1, §II-C) and one grasp pose per wrinkle (§II-D)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from systems.grasp.cloud import FloatArray, plane_basis


@dataclass(frozen=True)
class CurveParams:
    """Algorithm 1's own parameters (the paper gives no values; ours)."""

    search_radius_m: float = 0.03  # P_NN: segmented points within this of p_s
    step_m: float = 0.01  # step from p_C along the propagation direction
    gap_m: float = 0.01  # "threshold": ‖p_s^NN − p_s‖ must stay below it
    max_iterations: int = 60  # it_max per direction
    area_radius_m: float = 0.03  # "extraction of curve area": points this close to the curve
    max_wrinkles: int = 8
    min_curve_points: int = 3  # shorter curves are dropped (noise, not a wrinkle)
    min_neighbors: int = 5  # fewer points in P_NN end the propagation
    min_progress: float = 0.5  # p_C must advance ≥ this · step_m per iteration

    def __post_init__(self) -> None:
        for name in ("search_radius_m", "step_m", "gap_m", "area_radius_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"CurveParams.{name} must be finite and positive, got {value!r}")
        for name in ("max_iterations", "max_wrinkles", "min_curve_points", "min_neighbors"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"CurveParams.{name} must be a positive integer, got {value!r}")
        if not 0 <= self.min_progress < 1:
            raise ValueError(
                f"CurveParams.min_progress must be in [0, 1), got {self.min_progress!r}"
            )


@dataclass(frozen=True, eq=False)
class WrinkleCurve:
    """One wrinkle: the concatenated centroids p_C (K, 3), the index of the entropy maximum
    it grew from, that point's normalised entropy, and the segmented points of its area."""

    points: FloatArray
    seed_index: int
    seed_entropy: float
    area: NDArray[np.int64]


def _principal_direction(q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Centroid p_C and the principal eigenvector of the normalised covariance M_C."""
    centroid = q.mean(axis=0)
    d = q - centroid
    cov = d.T @ d
    tr = np.trace(cov)
    if tr > 0:
        cov = cov / tr
    _, vecs = np.linalg.eigh(cov)
    return centroid, vecs[:, 2]


def _propagate(
    start: FloatArray,
    sign: float,
    points: FloatArray,
    tree: cKDTree,
    alive: NDArray[np.bool_],
    params: CurveParams,
) -> list[FloatArray]:
    """One direction of Algorithm 1's inner loop (lines 3–14), from search point ``start``."""
    p_s = start
    prev: FloatArray | None = None
    out: list[FloatArray] = []
    for _ in range(params.max_iterations):
        nn = np.asarray(tree.query_ball_point(p_s, params.search_radius_m), dtype=np.int64)
        nn = nn[alive[nn]] if nn.size else nn
        if nn.size < params.min_neighbors:  # line 4: P_NN
            break
        p_c, e = _principal_direction(points[nn])  # line 5: p_C, M_C
        if prev is None:  # line 6: direction; an increasing motion is enforced
            direction = sign * e
        else:
            direction = e if e @ prev >= 0 else -e
            # At the wrinkle's end the centroid lags behind the search point and the walk
            # stalls: stop when p_C no longer advances by min_progress · step.
            if (p_c - out[-1]) @ prev < params.min_progress * params.step_m:
                break
        out.append(p_c)
        p_s = p_c + params.step_m * direction  # lines 7–8: step from p_C, update p_s
        d, j = tree.query(p_s, k=8, distance_upper_bound=params.gap_m)
        d = np.atleast_1d(d)
        j = np.atleast_1d(j)
        ok = np.isfinite(d) & (j < points.shape[0])
        ok[ok] &= alive[j[ok]]
        if not ok.any():  # lines 9–12: p_s^NN too far → the wrinkle ends
            break
        prev = direction
    return out


def fit_wrinkle_curves(
    points: FloatArray, entropy: FloatArray, params: CurveParams | None = None
) -> list[WrinkleCurve]:
    """Algorithm 1 on the segmented entropy-map cloud.

    ``points`` (M, 3) are the segmented (high-entropy) points, ``entropy`` (M,) their
    normalised entropy. From the global entropy maximum p_s, the curve is propagated along the
    principal direction of the neighbourhood P_NN (centroid p_C, normalised covariance M_C),
    stepping ``step_m`` from p_C while the new search point stays within ``gap_m`` of a
    segmented point. The maximum usually lies inside a wrinkle, so the propagation runs both
    ways from it and the two halves are concatenated (line 15). The curve's area (points
    within ``area_radius_m`` of it, line 16) is removed and the next global maximum seeds the
    next curve (line 17), until no segmented point is left or ``max_wrinkles`` curves exist.
    Curves shorter than ``min_curve_points`` are discarded (their area is still removed).

    Raises:
        ValueError: mismatched shapes.
    """
    params = params or CurveParams()
    points = np.asarray(points, dtype=float)
    entropy = np.asarray(entropy, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or entropy.shape != (points.shape[0],):
        raise ValueError(
            f"points must be (M, 3) and entropy (M,), got {points.shape} and {entropy.shape}"
        )
    if points.shape[0] == 0:
        return []
    tree = cKDTree(points)
    alive = np.isfinite(entropy) & np.all(np.isfinite(points), axis=1)
    curves: list[WrinkleCurve] = []
    for _ in range(4 * params.max_wrinkles):  # line 2: "for all high entropy areas"
        if not alive.any() or len(curves) >= params.max_wrinkles:
            break
        seed = int(np.argmax(np.where(alive, entropy, -np.inf)))  # lines 1, 17
        forward = _propagate(points[seed], 1.0, points, tree, alive, params)
        backward = _propagate(points[seed], -1.0, points, tree, alive, params)
        chain = backward[:0:-1] + forward if backward and forward else backward or forward
        curve = np.array(chain) if chain else points[seed][None]
        near = tree.query_ball_point(curve, params.area_radius_m)
        area = np.unique(np.concatenate([np.asarray(a, dtype=np.int64) for a in near] + [
            np.array([seed], dtype=np.int64)
        ]))
        area = area[alive[area]]
        alive[area] = False
        alive[seed] = False
        if curve.shape[0] >= params.min_curve_points:
            curves.append(WrinkleCurve(curve, seed, float(entropy[seed]), area))
    return curves


# ---------------------------------------------------------------------------------------------
# Step 4: poses.


@dataclass(frozen=True)
class PoseParams:
    """Step 4's own parameters (ours; the paper gives none)."""

    line_distance_m: float = 0.005  # RANSAC inlier distance of the "most linear section"
    ransac_hypotheses: int = 200
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.line_distance_m) and self.line_distance_m > 0):
            raise ValueError(
                f"PoseParams.line_distance_m must be finite and positive, got "
                f"{self.line_distance_m!r}"
            )


@dataclass(frozen=True, eq=False)
class WrinklePose:
    """The grasp frame of one wrinkle in the cloud's frame: origin on the curve, rotation
    columns [x y z] (x along the wrinkle, y in the ground plane, z = x × y = −up), and the
    most linear section as curve indices [start, stop)."""

    position: FloatArray
    rotation: FloatArray
    section: tuple[int, int]


def most_linear_section(
    xy: FloatArray, params: PoseParams
) -> tuple[FloatArray, tuple[int, int]]:
    """RANSAC line through the projected curve ``xy`` (K, 2), then the longest run of
    consecutive inliers: (unit direction of the refined line, [start, stop))."""
    k = xy.shape[0]
    if k < 2:
        raise ValueError("most_linear_section: a curve needs at least 2 points")
    rng = np.random.default_rng(params.seed)
    if k * (k - 1) // 2 <= params.ransac_hypotheses:
        i, j = np.triu_indices(k, 1)
    else:
        i = rng.integers(0, k, params.ransac_hypotheses)
        j = rng.integers(0, k, params.ransac_hypotheses)
    d = xy[j] - xy[i]
    ln = np.linalg.norm(d, axis=1)
    ok = ln > 1e-9
    if not ok.any():
        return np.array([1.0, 0.0]), (0, k)
    i, d = i[ok], d[ok] / ln[ok, None]
    nrm = np.stack([-d[:, 1], d[:, 0]], axis=1)
    dist = np.abs(np.einsum("pk,hk->ph", xy, nrm) - np.sum(xy[i] * nrm, axis=1))
    inl = dist <= params.line_distance_m
    # Score: the longest run of consecutive inliers (ties → more inliers), for all lines at
    # once: the run length at row r is r minus the last outlier row at or before r.
    rows = np.arange(k)[:, None]
    last_out = np.maximum.accumulate(np.where(inl, -1, rows), axis=0)
    run = rows - last_out  # 0 at outliers
    longest = run.max(axis=0)
    key = longest * (k + 1) + inl.sum(axis=0)
    best = int(np.argmax(key))
    stop = int(np.argmax(run[:, best])) + 1
    best_run = (stop - int(longest[best]), stop)
    a, b = best_run
    q = xy[a:b]
    direction = d[best]
    if q.shape[0] >= 2:
        _, _, vt = np.linalg.svd(q - q.mean(axis=0), full_matrices=False)
        direction = vt[0] if vt[0] @ d[best] >= 0 else -vt[0]
    return direction, best_run


def wrinkle_pose(
    curve: FloatArray, up: FloatArray, params: PoseParams | None = None
) -> WrinklePose:
    """§II-D: the curve is projected onto the ground plane (⟂ ``up``), RANSAC finds its most
    linear section, and the grasp frame is attached there: x along the section's direction,
    y ⟂ x in the ground plane, z = x × y (= −up, the vertical picking motion). The origin is
    the curve point (back on the original, unprojected curve) at the middle of the section.

    Raises:
        ValueError: fewer than 2 curve points.
    """
    params = params or PoseParams()
    up = up / np.linalg.norm(up)
    e1, e2 = plane_basis(up)
    xy = np.stack([curve @ e1, curve @ e2], axis=1)
    d2, (a, b) = most_linear_section(xy, params)
    if d2[0] < -1e-12 or (abs(d2[0]) <= 1e-12 and d2[1] < 0):
        d2 = -d2  # a parallel gripper is symmetric: pick the x with e1 · x ≥ 0
    x = d2[0] * e1 + d2[1] * e2
    from systems.grasp.types import grasp_rotation

    R = grasp_rotation(x, up)
    mid = (a + b - 1) / 2.0
    lo, hi = math.floor(mid), math.ceil(mid)
    position = 0.5 * (curve[lo] + curve[hi])
    return WrinklePose(position, R, (a, b))

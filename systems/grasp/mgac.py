"""The active-contour grasp-point method (``method="mgac"``) of "Autonomous Loading of a
Washing Machine with a Single-arm Robot" §2.1 (``../shared/papers/
washing_machine_loading_mgac.md``):

1. pre-segmentation, the SW-filter ``I = √(P_L L² + P_a a*² + P_b b*²)`` (§2.1.1);
2. morphological geodesic active contours (Márquez-Neila et al. 2014) with the edge function
   ``g(I) = 1/√(1 + α |∇Î|)`` (Î: I smoothed by a Gaussian of σ) and a balloon force ν,
   started from several small circles (§2.1.2–2.1.3);
3. the cluster-merging rule with the intersection ratio η and the median test (§2.1.3);
4. cluster centroids as grasp points, weighted by the distances from the basket's edges (the
   one to the longer edge scaled by the side ratio) and the reciprocal distance from its
   centre (§2.1.4); only clusters of at least 40 cm² compete;
5. the 3-D grasp point from the depth image and the camera intrinsics and pose.

The candidate's ``score`` is the final weight ``w_rc + w_eh + w_ev`` (each normalised to
[0, 1], see :func:`cluster_weights`), the ranking its order.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from skimage.color import rgb2lab
from skimage.segmentation import (
    disk_level_set,
    inverse_gaussian_gradient,
    morphological_geodesic_active_contour,
)

from systems.grasp.cloud import CameraIntrinsics, FloatArray, as_transform, up_in_frame
from systems.grasp.types import (
    STATUS_EMPTY_INPUT,
    STATUS_NO_CLUSTER,
    STATUS_OK,
    GraspCandidate,
    GraspMaps,
    GraspResult,
    grasp_rotation,
)

METHOD = "mgac"
Mask = NDArray[np.bool_]


@dataclass(frozen=True)
class MgacParams:
    """Parameters of the MGAC method: the paper's values where it gives them, else ours."""

    P_L: float = 4.0  # P_L of the SW-filter (§2.1.1)
    P_a: float = 1.5  # P_a (§2.1.1)
    P_b: float = 1.5  # P_b (§2.1.1)
    eta: float = 0.95  # η, intersection threshold of the merging rule (§2.1.3)
    min_area_m2: float = 40e-4  # "area > 40 cm²" (§2.1.4)
    # Not given in the paper (ours):
    alpha: float = 1000.0  # α of g(I), on I scaled to [0, 1]
    sigma_px: float = 2.0  # σ of the Gaussian that gives Î
    balloon: float = 1.0  # ν, the balloon force (expanding)
    threshold: float = 0.5  # g(I) below this stops the balloon (edge)
    smoothing: int = 1  # smoothing steps per iteration of the morphological operator
    iterations: int = 300  # at most, per seed
    check_every: int = 20  # stop a seed's contour once it has not changed for this long
    seed_grid: tuple[int, int] = (6, 8)  # rows × cols of circle seeds over the ROI
    seed_radius_px: int = 5  # the "circle with a small radius"
    median_tolerance: float = 0.03  # "difference small" of the median test, on I in [0, 1]
    background_tolerance: float = 0.02  # a cluster whose median I is this close to the
    # basket's (median of I on the ROI border) is basket, not garment
    skip_covered_seeds: bool = True  # a seed inside an earlier cluster would repeat it
    max_side_px: int = 256  # larger images are shrunk for the contours (speed)

    def __post_init__(self) -> None:
        for name in ("P_L", "P_a", "P_b", "alpha", "sigma_px"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"MgacParams.{name} must be finite and ≥ 0, got {value!r}")
        if not 0 < self.eta <= 1:
            raise ValueError(f"MgacParams.eta must be in (0, 1], got {self.eta!r}")
        if not (math.isfinite(self.min_area_m2) and self.min_area_m2 >= 0):
            raise ValueError(f"MgacParams.min_area_m2 must be ≥ 0, got {self.min_area_m2!r}")
        if not 0 < self.threshold < 1:
            raise ValueError(f"MgacParams.threshold must be in (0, 1), got {self.threshold!r}")
        rows, cols = self.seed_grid
        if rows < 1 or cols < 1:
            raise ValueError(f"MgacParams.seed_grid must be positive, got {self.seed_grid!r}")
        for name in ("iterations", "check_every", "seed_radius_px", "max_side_px"):
            if getattr(self, name) < 1:
                raise ValueError(f"MgacParams.{name} must be ≥ 1, got {getattr(self, name)!r}")


def sw_filter(rgb: ArrayLike, P_L: float = 4.0, P_a: float = 1.5, P_b: float = 1.5) -> FloatArray:
    """The SW-filter of §2.1.1: ``I(x, y) = √(P_L L² + P_a a*² + P_b b*²)`` with (L, a*, b*)
    the CIE L*a*b* conversion of the RGB image (L ∈ [0, 100], a*, b* ∈ about [−128, 127]).

    Raises:
        ValueError: ``rgb`` is not an (H, W, 3) or (H, W, 4) image.
    """
    img = _check_rgb(rgb)
    lab = rgb2lab(img)
    return np.sqrt(P_L * lab[..., 0] ** 2 + P_a * lab[..., 1] ** 2 + P_b * lab[..., 2] ** 2)


def _sw_scale(params: MgacParams) -> float:
    """The largest SW value (L = 100, |a*| = |b*| = 128): scales I to [0, 1]."""
    return math.sqrt(params.P_L * 100.0**2 + (params.P_a + params.P_b) * 128.0**2)


def _check_rgb(rgb: ArrayLike) -> FloatArray:
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.shape[0] < 2 or img.shape[1] < 2:
        raise ValueError(f"rgb must be an (H, W, 3) or (H, W, 4) image, got shape {img.shape}")
    img = img[..., :3]
    if np.issubdtype(img.dtype, np.integer):
        return img.astype(np.float64) / 255.0
    img = img.astype(np.float64)
    if not np.all(np.isfinite(img)) or img.min() < 0 or img.max() > 1:
        raise ValueError("rgb: a float image must hold values in [0, 1]")
    return img


def edge_function(image01: FloatArray, alpha: float, sigma_px: float) -> FloatArray:
    """``g(I) = 1/√(1 + α |∇Î|)`` (§2.1.2), via scikit-image's ``inverse_gaussian_gradient``."""
    return inverse_gaussian_gradient(image01, alpha=alpha, sigma=sigma_px)


def seed_points(shape: tuple[int, int], grid: tuple[int, int]) -> list[tuple[int, int]]:
    """Centres (row, col) of a rows × cols lattice of seeds over an image, inset by half a
    cell."""
    rows, cols = grid
    r = ((np.arange(rows) + 0.5) * shape[0] / rows).astype(int)
    c = ((np.arange(cols) + 0.5) * shape[1] / cols).astype(int)
    return [(int(a), int(b)) for a in r for b in c]


def mgac_cluster(g: FloatArray, seed_rc: tuple[int, int], params: MgacParams) -> Mask:
    """One cluster: the MGAC contour grown by the balloon force from a small circle at
    ``seed_rc`` until it stops changing (checked every ``check_every`` iterations) or
    ``iterations`` is reached."""
    level = disk_level_set(g.shape, center=seed_rc, radius=params.seed_radius_px).astype(np.int8)
    done = 0
    while done < params.iterations:
        n = min(params.check_every, params.iterations - done)
        new = morphological_geodesic_active_contour(
            g, n, init_level_set=level, smoothing=params.smoothing,
            threshold=params.threshold, balloon=params.balloon,
        ).astype(np.int8)
        done += n
        if np.array_equal(new, level):
            break
        level = new
    return level.astype(bool)


def merge_clusters(
    clusters: list[Mask], image01: FloatArray, eta: float = 0.95, median_tolerance: float = 0.03
) -> list[Mask]:
    """The post-segmentation rule of §2.1.3 for every pair (C_i, C_j), C_ij = C_i ∩ C_j:

    * n(C_ij)/n(C_i) > η and n(C_ij)/n(C_j) > η: combined into one cluster (C_i ∪ C_j);
    * n(C_ij)/n(C_i) > η but n(C_ij)/n(C_j) < η (C_i lies in C_j): if the medians of the
      image over C_i and C_j differ by less than ``median_tolerance`` they are combined,
      otherwise they become two clusters: C_i and C_j \\ C_i.

    Pairs that overlap less are left as they are. Repeated until no rule applies; empty
    clusters are dropped.

    Raises:
        ValueError: a mask's shape differs from the image's, or η ∉ (0, 1].
    """
    if not 0 < eta <= 1:
        raise ValueError(f"eta must be in (0, 1], got {eta!r}")
    out = []
    for c in clusters:
        c = np.asarray(c, dtype=bool)
        if c.shape != image01.shape:
            raise ValueError(f"cluster shape {c.shape} differs from the image's {image01.shape}")
        if c.any():
            out.append(c)
    changed = True
    while changed:
        changed = False
        for i in range(len(out)):
            for j in range(len(out)):
                if i == j:
                    continue
                ci, cj = out[i], out[j]
                ni, nj = int(ci.sum()), int(cj.sum())
                nij = int(np.count_nonzero(ci & cj))
                ri, rj = nij / ni, nij / nj
                if ri > eta and rj > eta:
                    merged = [ci | cj]
                elif ri > eta and rj <= eta:
                    diff = abs(float(np.median(image01[ci])) - float(np.median(image01[cj])))
                    rest = cj & ~ci
                    merged = [ci | cj] if diff < median_tolerance else [ci, rest]
                else:
                    continue
                out = [c for k, c in enumerate(out) if k not in (i, j)] + [
                    m for m in merged if m.any()
                ]
                changed = True
                break
            if changed:
                break
    return out


def pixel_areas_m2(depth: FloatArray, intrinsics: CameraIntrinsics) -> FloatArray:
    """Area [m²] a pixel covers on a surface facing the camera: ``(z/fx)(z/fy)``; NaN where
    the depth is invalid."""
    with np.errstate(invalid="ignore"):
        z = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan)
    return (z / intrinsics.fx) * (z / intrinsics.fy)


def cluster_weights(centroids_rc: FloatArray, shape: tuple[int, int]) -> FloatArray:
    """The weights of §2.1.4 for grasp points (row, col) in a basket image of ``shape``:

    * ``w_eh``, ``w_ev``: distances from the horizontal (top/bottom) and vertical
      (left/right) edges, the distance to the longer edges scaled by the ratio of the longer
      to the shorter side — so both range over [0, L/2], L the longer side — and normalised
      by L/2;
    * ``w_rc``: reciprocal Euclidean distance from the centre (+1 px, so the centre is
      finite), normalised by its maximum over the points (it has no natural bound).

    Returns their sum (N,), in [0, 3].
    """
    c = np.atleast_2d(np.asarray(centroids_rc, dtype=float))
    H, W = shape
    d_h = np.maximum(np.minimum(c[:, 0], H - 1 - c[:, 0]), 0.0)  # to top/bottom (length W)
    d_v = np.maximum(np.minimum(c[:, 1], W - 1 - c[:, 1]), 0.0)  # to left/right (length H)
    longer, shorter = max(H, W), min(H, W)
    if W >= H:
        d_h = d_h * (longer / shorter)
    else:
        d_v = d_v * (longer / shorter)
    half = (longer - 1) / 2.0
    centre = np.array([(H - 1) / 2.0, (W - 1) / 2.0])
    w_rc = 1.0 / (np.linalg.norm(c - centre, axis=1) + 1.0)
    return d_h / half + d_v / half + w_rc / w_rc.max()


def _inside_point(mask: Mask) -> tuple[float, float]:
    """The centroid (row, col); if it falls outside the cluster (a ring-shaped C_j \\ C_i),
    the cluster pixel nearest to it."""
    rows, cols = np.nonzero(mask)
    r, c = rows.mean(), cols.mean()
    ri, ci = round(r), round(c)
    if 0 <= ri < mask.shape[0] and 0 <= ci < mask.shape[1] and mask[ri, ci]:
        return float(r), float(c)
    k = int(np.argmin((rows - r) ** 2 + (cols - c) ** 2))
    return float(rows[k]), float(cols[k])


def _depth_at(depth: FloatArray, r: int, c: int, mask: Mask, half: int = 2) -> float:
    """Median valid depth in a (2·half+1)² window at (r, c), else over the cluster."""
    win = depth[max(0, r - half) : r + half + 1, max(0, c - half) : c + half + 1]
    with np.errstate(invalid="ignore"):
        ok = win[np.isfinite(win) & (win > 0)]
        if ok.size:
            return float(np.median(ok))
        vals = depth[mask]
        vals = vals[np.isfinite(vals) & (vals > 0)]
    return float(np.median(vals)) if vals.size else float("nan")


@dataclass(frozen=True, eq=False)
class MgacClusters:
    """Intermediates: the SW image scaled to [0, 1], g(I), the clusters after merging (in
    ROI coordinates) and their areas [m²]."""

    image01: FloatArray
    g: FloatArray
    clusters: tuple[Mask, ...]
    areas_m2: FloatArray
    background_level: float


def find_clusters(
    rgb_roi: FloatArray, depth_roi: FloatArray, intrinsics: CameraIntrinsics, params: MgacParams
) -> MgacClusters:
    """Steps 1–3 on the basket ROI: SW-filter, MGAC from the seed lattice, drop clusters of
    basket colour, merge."""
    image01 = sw_filter(rgb_roi, params.P_L, params.P_a, params.P_b) / _sw_scale(params)
    H, W = image01.shape
    scale = min(1.0, params.max_side_px / max(H, W))
    work = ndimage.zoom(image01, scale, order=1) if scale < 1 else image01
    g = edge_function(work, params.alpha, params.sigma_px)
    border = np.concatenate([work[0], work[-1], work[1:-1, 0], work[1:-1, -1]])
    background = float(np.median(border))
    clusters: list[Mask] = []
    covered = np.zeros(work.shape, dtype=bool)
    seed_r = max(1, round(params.seed_radius_px * scale))
    for rc in seed_points(work.shape, params.seed_grid):
        if params.skip_covered_seeds and covered[rc]:
            continue
        disk = disk_level_set(work.shape, center=rc, radius=seed_r).astype(bool)
        if abs(float(np.median(work[disk])) - background) < params.background_tolerance:
            continue  # the seed lies on the basket
        c = mgac_cluster(g, rc, params)
        if not c.any():
            continue
        if abs(float(np.median(work[c])) - background) < params.background_tolerance:
            continue  # the contour leaked over the basket
        clusters.append(c)
        covered |= c
    merged = merge_clusters(clusters, work, params.eta, params.median_tolerance)
    if scale < 1:
        zoom = (H / work.shape[0], W / work.shape[1])
        merged = [ndimage.zoom(c.astype(np.uint8), zoom, order=0).astype(bool)[:H, :W]
                  for c in merged]
        g = ndimage.zoom(g, zoom, order=1)[:H, :W]
    areas = pixel_areas_m2(depth_roi, intrinsics)
    out_areas = []
    for c in merged:
        a = areas[c]
        fill = np.nanmedian(a) if np.isfinite(a).any() else np.nan
        out_areas.append(float(np.nansum(np.where(np.isfinite(a), a, fill))) if np.isfinite(fill)
                         else float("nan"))
    return MgacClusters(image01, g, tuple(merged), np.array(out_areas), background)


def select_grasps_mgac(
    rgb: ArrayLike,
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    *,
    X_WC: object | None = None,
    roi: tuple[int, int, int, int] | None = None,
    params: MgacParams | None = None,
) -> GraspResult:
    """The ranked grasp points of the MGAC method (module docstring).

    Args:
        rgb: (H, W, 3|4) uint8 (or float in [0, 1]) colour image registered with ``depth``.
        depth: (H, W) depth [m]; NaN/0/inf = no return.
        intrinsics: the camera's pinhole intrinsics (H × W).
        X_WC: camera pose (Drake ``RigidTransform`` or 4 × 4); None: poses in the camera frame.
        roi: the basket's image region ``(row0, row1, col0, col1)`` (half-open); default the
            whole image. Edge and centre weights refer to it.
        params: :class:`MgacParams`.

    Returns:
        :class:`GraspResult`; empty with a reason when the depth has no valid pixel, no
        garment cluster is found, or none reaches ``min_area_m2``.

    Raises:
        ValueError: malformed images, mismatched sizes, a bad ROI or pose.
    """
    params = params or MgacParams()
    t0 = time.perf_counter()
    img = _check_rgb(rgb)
    z = np.asarray(depth, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"depth must be a 2-D image, got shape {z.shape}")
    if img.shape[:2] != z.shape or z.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"rgb {img.shape[:2]}, depth {z.shape} and intrinsics "
            f"({intrinsics.height}, {intrinsics.width}) must have the same size"
        )
    r0, r1, c0, c1 = roi if roi is not None else (0, z.shape[0], 0, z.shape[1])
    if not (0 <= r0 < r1 <= z.shape[0] and 0 <= c0 < c1 <= z.shape[1]) or (
        r1 - r0 < 8 or c1 - c0 < 8
    ):
        raise ValueError(f"roi {roi!r} must be (row0, row1, col0, col1) of ≥ 8 px inside {z.shape}")
    X = as_transform(X_WC)
    up = up_in_frame(X) if X_WC is not None else np.array([0.0, 0.0, -1.0])
    H, W = z.shape
    empty_maps = GraspMaps(
        np.full((H, W), np.nan, np.float32), np.zeros((H, W), bool), np.zeros((H, W), bool),
        np.zeros((H, W), np.int16),
    )
    with np.errstate(invalid="ignore"):
        if not (np.isfinite(z) & (z > 0)).any():
            return GraspResult.empty(
                METHOD, STATUS_EMPTY_INPUT, "no valid depth: every pixel is NaN/0/inf",
                empty_maps, {"total": time.perf_counter() - t0},
            )
    found = find_clusters(img[r0:r1, c0:c1], z[r0:r1, c0:c1], intrinsics, params)
    score_map = np.full((H, W), np.nan, np.float32)
    score_map[r0:r1, c0:c1] = found.image01
    labels = np.zeros((H, W), np.int16)
    for k, c in enumerate(found.clusters):
        labels[r0:r1, c0:c1][c] = k + 1
    maps = GraspMaps(score_map, np.zeros((H, W), bool), labels > 0, labels)
    timings = {"clusters": time.perf_counter() - t0}
    if not found.clusters:
        timings["total"] = time.perf_counter() - t0
        return GraspResult.empty(METHOD, STATUS_NO_CLUSTER, "no garment cluster in the basket",
                                 maps, timings)
    with np.errstate(invalid="ignore"):
        big = [k for k, a in enumerate(found.areas_m2) if a >= params.min_area_m2]
    if not big:
        timings["total"] = time.perf_counter() - t0
        largest = float(np.nanmax(found.areas_m2)) if np.isfinite(found.areas_m2).any() else 0
        return GraspResult.empty(
            METHOD, STATUS_NO_CLUSTER,
            f"no cluster of at least {params.min_area_m2 * 1e4:.0f} cm² (largest "
            f"{largest * 1e4:.1f} cm²)", maps, timings,
        )
    points = [_inside_point(found.clusters[k]) for k in big]
    weights = cluster_weights(np.array(points), (r1 - r0, c1 - c0))
    R_WC, p_WC = X[:3, :3], X[:3, 3]
    R = R_WC @ grasp_rotation(np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9
                              else np.array([0.0, 1.0, 0.0]), up)
    candidates = []
    for k, (r, c), w in zip(big, points, weights, strict=True):
        ri, ci = round(r) + r0, round(c) + c0
        zc = _depth_at(z, ri, ci, labels == k + 1)
        if not math.isfinite(zc):
            continue
        p_C = np.array([(ci - intrinsics.cx) * zc / intrinsics.fx,
                        (ri - intrinsics.cy) * zc / intrinsics.fy, zc])
        border = min(r, c, (r1 - r0 - 1) - r, (c1 - c0 - 1) - c) * zc / intrinsics.fx
        candidates.append(GraspCandidate(R_WC @ p_C + p_WC, R, float(w), METHOD, (ri, ci),
                                         float(border)))
    timings["total"] = time.perf_counter() - t0
    if not candidates:
        return GraspResult.empty(METHOD, STATUS_NO_CLUSTER, "no cluster centroid has depth",
                                 maps, timings)
    candidates.sort(key=lambda g: -g.score)
    return GraspResult(tuple(candidates), METHOD, STATUS_OK, "", maps, timings)

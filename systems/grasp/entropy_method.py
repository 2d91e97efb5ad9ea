"""The point-cloud grasp-pose method (``method="entropy"``), all four steps of
"Pointcloud-based Identification of Optimal Grasping Poses for Cloth-like Deformable
Objects" (``../shared/papers/pointcloud_grasp_poses_entropy.md``):

1. bin segmentation (§II-A, :mod:`systems.grasp.bin_segmentation`);
2. graspable regions (§II-B): MLS smoothing and normals, spherical angles (φ, θ), convexity
   map, depth map, weighted entropy (eq. 2) over the local neighbourhood, entropy threshold;
3. wrinkle curves (§II-C, Algorithm 1);
4. one grasp pose per wrinkle (§II-D), in the world frame, ordered by distance from the bin
   border (farthest, i.e. safest, first).

The candidate's ``score`` is the normalised weighted entropy at the maximum its wrinkle grew
from (in (threshold, 1]); the ranking is the border-distance order of §II-D.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from numpy.typing import ArrayLike, NDArray

from systems.grasp.bin_segmentation import BinParams, BinSegmentation, segment_bin, segment_scene
from systems.grasp.cloud import (
    FloatArray,
    as_points_array,
    as_transform,
    check_unit_vector,
    downsample_stride,
    rasterize_top_down,
    up_in_frame,
)
from systems.grasp.entropy import (
    depth_map,
    entropy_map,
    normalize_entropy,
    reference_plane_offset,
    segment_entropy,
    window_half_from_neighborhood,
)
from systems.grasp.surface import (
    SurfaceGrid,
    angle_bin_labels,
    convexity_map,
    mls_smooth,
    spherical_angles,
)
from systems.grasp.types import (
    STATUS_EMPTY_INPUT,
    STATUS_FLAT,
    STATUS_NO_BIN,
    STATUS_NO_WRINKLE,
    STATUS_OK,
    GraspCandidate,
    GraspMaps,
    GraspResult,
)
from systems.grasp.wrinkles import (
    CurveParams,
    PoseParams,
    WrinkleCurve,
    WrinklePose,
    fit_wrinkle_curves,
    wrinkle_pose,
)

METHOD = "entropy"
PHI_RANGE = (-math.pi, math.pi)  # azimuth φ (atan2)
THETA_RANGE = (0.0, math.pi)  # inclination θ


@dataclass(frozen=True)
class EntropyGraspParams:
    """Parameters of the point-cloud method. Table I of the paper gives the defaults marked
    "Table I"; the rest are ours (the paper gives no value).

    Table I's curvature threshold (0.1) is ``bin.curvature_threshold``: the high-curvature
    edges of step 1 (off by default, see :class:`BinParams`). Table I's depth threshold
    (0.03 m) is used by the depth map (§II-B.3): a point must rise this far above the
    reference plane to be graspable, and with fewer than ``min_raised_points`` such points
    the scene is flat (flat garment, empty bin) and the result empty; the same value is the
    default of ``bin.depth_jump_m``, the depth-discontinuity edge step. The weight of eq. 2
    is ``w_x = d_x / max d``, d the depth map. The downsampling leaf size sets the pixel
    stride of an organized cloud (the stride whose footprint is nearest 5 mm; 1 for the
    Pico Flexx at the bin) or the cell of the top-down raster of an unorganized one.
    """

    entropy_threshold: float = 0.5  # Table I "entropy threshold" (§II-B.5), on H / max H
    depth_threshold_m: float = 0.03  # Table I "depth threshold" [m] (§II-B.3)
    convexity_angle_deg: float = 5.0  # Table I "convexity angle threshold" [deg] (§II-B.2)
    neighborhood_px: int = 500  # Table I "local search neighborhood" [pixels]: entropy window
    leaf_size_m: float = 0.005  # Table I "downsampling leaf-size" [m]
    histogram_bins: tuple[int, int] = (64, 64)  # Table I "histogram dimensions" n × n (φ, θ)
    weighted: bool = True  # eq. 2 with w_x = depth-map intensity (False: w_x = 1)
    convex_only: bool = False  # entropy only at convex points (Fig. 6 B/D, Fig. 7)
    mls_radius_m: float = 0.03  # MLS search radius (ours; PCL's MLS tutorial uses 3 cm)
    mls_order: int = 2  # MLS polynomial order (PCL's default)
    mls_samples_per_side: int = 7  # grid MLS: 7 × 7 samples spread over the radius
    mls_max_step_m: float = 0.03  # grid MLS: cylinder along up, height within this (ours)
    mls_neighbors: str = "grid"  # "grid" (pixel window ∩ radius) or "kdtree" (Open3D)
    min_raised_points: int = 20  # fewer points above depth_threshold_m → flat (ours)
    segment_bin: bool = True  # run step 1; False: the whole cloud above its ground plane
    require_bin: bool = False  # True: no bin found → empty result; False: scene fallback
    bin: BinParams = field(default_factory=BinParams)
    curve: CurveParams = field(default_factory=CurveParams)
    pose: PoseParams = field(default_factory=PoseParams)

    def __post_init__(self) -> None:
        if not 0 <= self.entropy_threshold < 1:
            raise ValueError(
                f"entropy_threshold must be in [0, 1), got {self.entropy_threshold!r}"
            )
        for name in ("depth_threshold_m", "leaf_size_m", "mls_radius_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and ≥ 0, got {value!r}")
        if not self.leaf_size_m > 0 or not self.mls_radius_m > 0:
            raise ValueError("leaf_size_m and mls_radius_m must be positive")
        if not 0 < self.convexity_angle_deg < 180:
            raise ValueError(
                f"convexity_angle_deg must be in (0, 180), got {self.convexity_angle_deg!r}"
            )
        window_half_from_neighborhood(self.neighborhood_px)
        bins = self.histogram_bins
        if len(bins) != 2 or any(isinstance(b, bool) or int(b) != b or b < 1 for b in bins):
            raise ValueError(f"histogram_bins must be two positive integers, got {bins!r}")
        if self.mls_samples_per_side < 3 or self.mls_samples_per_side % 2 == 0:
            raise ValueError(
                f"mls_samples_per_side must be odd and ≥ 3, got {self.mls_samples_per_side!r}"
            )
        if not (math.isfinite(self.mls_max_step_m) and self.mls_max_step_m > 0):
            raise ValueError(f"mls_max_step_m must be positive, got {self.mls_max_step_m!r}")
        if self.min_raised_points < 1:
            raise ValueError(f"min_raised_points must be ≥ 1, got {self.min_raised_points!r}")
        if self.mls_order not in (1, 2):
            raise ValueError(f"mls_order must be 1 or 2, got {self.mls_order!r}")
        if self.mls_neighbors not in ("grid", "kdtree"):
            raise ValueError(
                f"mls_neighbors must be 'grid' or 'kdtree', got {self.mls_neighbors!r}"
            )


@dataclass(frozen=True, eq=False)
class EntropyPipeline:
    """Every intermediate of one run (for tests, benchmarks and pictures), and the result.

    Grids are the working grid (the input's organized grid subsampled by ``stride``, or the
    top-down raster of an unorganized cloud, ``stride`` 0), all in the cloud's frame C.
    """

    result: GraspResult
    grid: FloatArray | None = None
    stride: int = 1
    up_C: FloatArray | None = None
    segmentation: BinSegmentation | None = None
    surface: SurfaceGrid | None = None
    phi: FloatArray | None = None
    theta: FloatArray | None = None
    convex: NDArray[np.bool_] | None = None
    depth: FloatArray | None = None
    reference_offset: float = float("nan")
    entropy: FloatArray | None = None  # weighted, unnormalised (nats × w)
    normalized_entropy: FloatArray | None = None
    graspable: NDArray[np.bool_] | None = None
    evaluated_points: int = 0  # points whose entropy was computed
    curves: tuple[WrinkleCurve, ...] = ()
    poses_C: tuple[WrinklePose, ...] = ()


def _prepare_grid(
    cloud: o3d.geometry.PointCloud | ArrayLike,
    shape: tuple[int, int] | None,
    up: FloatArray,
    leaf: float,
) -> tuple[FloatArray, int]:
    """Organized working grid and its stride (0 = rasterized)."""
    arr = as_points_array(cloud)
    if arr.ndim == 2 and shape is not None:
        if len(shape) != 2 or shape[0] * shape[1] != arr.shape[0]:
            raise ValueError(f"shape {shape!r} does not hold the cloud's {arr.shape[0]} points")
        arr = arr.reshape(shape[0], shape[1], 3)
    if arr.ndim == 3:
        stride = downsample_stride(arr, leaf, up)
        return arr[::stride, ::stride], stride
    return rasterize_top_down(arr, up, leaf), 0


def entropy_pipeline(
    cloud: o3d.geometry.PointCloud | ArrayLike,
    *,
    X_WC: object | None = None,
    up_C: ArrayLike | None = None,
    shape: tuple[int, int] | None = None,
    params: EntropyGraspParams | None = None,
) -> EntropyPipeline:
    """Runs the four steps on one cloud (see the module docstring).

    Args:
        cloud: points in the camera frame C [m]: an organized (H, W, 3) array (NaN = no
            return), an (N, 3) array or an Open3D cloud (organized when ``shape`` is given).
        X_WC: the camera pose (Drake ``RigidTransform`` or 4 × 4); None: poses stay in C.
        up_C: world +z in C; default ``R_WCᵀ e_z`` from ``X_WC``, else (0, 0, −1) (a camera
            looking straight down).
        shape: (H, W) of an organized cloud given as (N, 3) / Open3D.
        params: :class:`EntropyGraspParams`.

    Returns:
        :class:`EntropyPipeline`; ``.result`` is the :class:`GraspResult`, empty with a reason
        for an empty cloud, no valid point, no bin (with ``require_bin``), a flat garment or
        empty bin, or no wrinkle.

    Raises:
        ValueError: malformed ``cloud``, ``X_WC``, ``up_C``, ``shape`` or ``params``.
    """
    params = params or EntropyGraspParams()
    if not isinstance(params, EntropyGraspParams):
        raise ValueError(f"params must be EntropyGraspParams, got {type(params).__name__}")
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    X = as_transform(X_WC)
    if up_C is not None:
        up = check_unit_vector(up_C, "up_C")
    elif X_WC is not None:
        up = up_in_frame(X)
    else:
        up = np.array([0.0, 0.0, -1.0])

    def tick(name: str, t0: float) -> float:
        t1 = time.perf_counter()
        timings[name] = t1 - t0
        return t1

    def empty(status: str, reason: str, **kw) -> EntropyPipeline:
        timings["total"] = time.perf_counter() - t_start
        maps = kw.pop("maps", None)
        return EntropyPipeline(
            GraspResult.empty(METHOD, status, reason, maps, timings), **kw
        )

    arr = as_points_array(cloud)
    if arr.size == 0:
        return empty(STATUS_EMPTY_INPUT, "empty cloud: no points")
    if not np.isfinite(arr).all(axis=-1).any():
        return empty(STATUS_EMPTY_INPUT, "no valid point: every point is NaN/inf (no depth)")
    t = time.perf_counter()
    grid, stride = _prepare_grid(arr, shape, up, params.leaf_size_m)
    t = tick("downsample", t)

    # Step 1: segmentation.
    if params.segment_bin:
        seg = segment_bin(grid, up, params.bin)
        if not seg.found and params.require_bin:
            return empty(STATUS_NO_BIN, seg.reason, grid=grid, stride=stride, up_C=up,
                         segmentation=seg)
    else:
        seg = segment_scene(grid, up, params.bin)
    t = tick("segmentation", t)
    crop_grid = np.where(seg.crop[..., None], grid, np.nan)
    n_crop = int(seg.crop.sum())
    common = {"grid": grid, "stride": stride, "up_C": up, "segmentation": seg}
    if n_crop < 9:
        return empty(STATUS_EMPTY_INPUT, f"the crop holds {n_crop} point(s)", **common)

    # Step 2: graspable regions.
    grid_mls = params.mls_neighbors == "grid"
    surf = mls_smooth(
        crop_grid, up, radius_m=params.mls_radius_m, order=params.mls_order,
        samples_per_side=params.mls_samples_per_side, neighbors=params.mls_neighbors,
        max_step_m=params.mls_max_step_m if grid_mls else None,
    )
    t = tick("mls", t)
    valid = surf.valid
    phi, theta = spherical_angles(surf.normals)
    labels = angle_bin_labels(phi, theta, params.histogram_bins, (PHI_RANGE, THETA_RANGE))
    labels[~valid] = -1
    convex = convexity_map(
        surf.points, surf.normals, angle_threshold_deg=params.convexity_angle_deg
    )
    convex &= valid
    t = tick("convexity", t)
    heights = np.where(valid, surf.points @ seg.normal, np.nan)
    if not valid.any():
        return empty(STATUS_EMPTY_INPUT, "no point survived MLS smoothing", **common)
    ref = reference_plane_offset(
        heights, band_m=params.depth_threshold_m or params.bin.plane_distance_m,
        inlier_m=0.5 * params.bin.plane_distance_m,
    )
    depth = depth_map(heights, ref)
    max_depth = float(np.nanmax(depth))
    t = tick("depth_map", t)
    common.update(surface=surf, phi=phi, theta=theta, convex=convex, depth=depth,
                  reference_offset=ref)
    zero_maps = GraspMaps(
        np.where(valid, 0.0, np.nan).astype(np.float32), convex, np.zeros_like(valid),
        np.zeros(valid.shape, np.int16), max(stride, 1),
    )
    with np.errstate(invalid="ignore"):
        raised = int(np.count_nonzero(depth > params.depth_threshold_m))
    if raised < params.min_raised_points:
        return empty(
            STATUS_FLAT,
            f"flat: {raised} point(s) rise more than {params.depth_threshold_m} m above the "
            f"reference plane (highest {max_depth:.3f} m; at least {params.min_raised_points} "
            "needed): flat garment or empty bin",
            maps=zero_maps, **common,
        )
    weights = depth / max_depth if params.weighted else None
    evaluate = valid & convex if params.convex_only else valid
    n_bins = params.histogram_bins[0] * params.histogram_bins[1]
    ent = entropy_map(
        labels, half_window=window_half_from_neighborhood(params.neighborhood_px),
        n_bins=n_bins, evaluate=evaluate, weights=weights,
    )
    norm, peak = normalize_entropy(ent)
    graspable = segment_entropy(
        norm, params.entropy_threshold, depth=depth, depth_threshold_m=params.depth_threshold_m
    )
    t = tick("entropy", t)
    common.update(entropy=ent, normalized_entropy=norm, graspable=graspable,
                  evaluated_points=int(evaluate.sum()))
    maps = GraspMaps(
        norm.astype(np.float32), convex, graspable, np.zeros(valid.shape, np.int16),
        max(stride, 1),
    )
    if peak <= 0:
        return empty(STATUS_FLAT, "flat: the entropy is zero everywhere (all normals aligned)",
                     maps=maps, **common)
    if not graspable.any():
        return empty(
            STATUS_NO_WRINKLE,
            f"no point has normalised entropy above {params.entropy_threshold} and rises more "
            f"than {params.depth_threshold_m} m",
            maps=maps, **common,
        )

    # Step 3: wrinkle curves.
    seg_rc = np.argwhere(graspable)
    seg_pts = surf.points[graspable]
    curves = fit_wrinkle_curves(seg_pts, norm[graspable], params.curve)
    t = tick("curves", t)
    if not curves:
        return empty(STATUS_NO_WRINKLE, "high-entropy areas, but no wrinkle curve of at least "
                     f"{params.curve.min_curve_points} points", maps=maps, **common)

    # Step 4: poses.
    # The picking motion is orthogonal to the ground (§II-D): the world's when the camera pose
    # or up is given, else the fitted ground/rim plane's.
    pose_up = up if (X_WC is not None or up_C is not None) else seg.normal
    poses = [wrinkle_pose(c.points, pose_up, params.pose) for c in curves]
    R_WC, p_WC = X[:3, :3], X[:3, 3]
    candidates = []
    for c, pose in zip(curves, poses, strict=True):
        border = (
            float(seg.border_distance(pose.position)[0]) if seg.border_2d.shape[0] >= 3
            else float("nan")
        )
        area_pts = seg_pts[c.area]
        nearest = int(np.argmin(np.linalg.norm(area_pts - pose.position, axis=1)))
        r, col = seg_rc[c.area[nearest]]
        pixel = (int(r) * stride, int(col) * stride) if stride > 0 else None
        candidates.append(GraspCandidate(
            R_WC @ pose.position + p_WC, R_WC @ pose.rotation, c.seed_entropy, METHOD,
            pixel, border,
        ))
    order = sorted(
        range(len(candidates)),
        key=lambda i: -candidates[i].border_distance_m
        if math.isfinite(candidates[i].border_distance_m) else math.inf,
    )
    labels_img = np.zeros(valid.shape, np.int16)  # label k + 1 = the k-th ranked wrinkle
    for k, i in enumerate(order):
        labels_img[seg_rc[curves[i].area, 0], seg_rc[curves[i].area, 1]] = k + 1
    maps = GraspMaps(norm.astype(np.float32), convex, graspable, labels_img, max(stride, 1))
    t = tick("poses", t)
    timings["total"] = time.perf_counter() - t_start
    result = GraspResult(
        tuple(candidates[i] for i in order), METHOD, STATUS_OK, "", maps, timings
    )
    return EntropyPipeline(
        result, curves=tuple(curves[i] for i in order), poses_C=tuple(poses[i] for i in order),
        **common,
    )


def select_grasps_entropy(
    cloud: o3d.geometry.PointCloud | ArrayLike,
    *,
    X_WC: object | None = None,
    up_C: ArrayLike | None = None,
    shape: tuple[int, int] | None = None,
    params: EntropyGraspParams | None = None,
) -> GraspResult:
    """The ranked grasp poses of the point-cloud method (:func:`entropy_pipeline`'s result)."""
    return entropy_pipeline(cloud, X_WC=X_WC, up_C=up_C, shape=shape, params=params).result

"""The cloth mask the collar detector assumes (Ramisa et al. 2012, §II: "We assume a
segmentation method able to precisely select the cloth object is provided. In our case we
accomplish this using a simple color threshold").

From one RGB-D image of garments on a table:

1. **Table plane.** The depth image back-projected to the camera frame; the table is the
   highest plane (successive RANSAC) whose normal lies within ``max_plane_tilt_deg`` of the
   world's up (``systems.ironing.segmentation.find_board_plane``: a thick garment's own
   horizontal layer is recognised as such, not taken for the table).
2. **Table region.** The convex hull of the table's inlier points in the plane: cloth lies
   on the table, so a point whose foot on the plane (p − h n, h its height) falls outside the
   hull is not cloth (the floor, the arm and its pedestal beside the table, even where they
   overlap the table in the image).
3. **The colour threshold.** The table's colour is the robust mean (CIELAB) of its inlier
   pixels within ``border_band_m`` of the hull's boundary (cloth lies inside the table and
   may cover most of it; the table's border is table); a pixel differs from it by
   ``ΔE = sqrt((w_L ΔL*)² + Δa*² + Δb*²)`` (CIE76 with lightness weighted down by
   ``lightness_weight``, since shading changes L* but not the hue of cloth or table).
4. **Cloth.** Inside the table region, with depth: from just below the plane to
   ``max_height_m`` above it (higher is the arm, not cloth on the table), and either raised
   more than ``raised_m`` above the plane (a pile or a fold, whatever its colour) or off the
   table's colour by more than ``color_threshold``. Then a morphological closing (fills
   missing depth returns and seams) and opening; connected components smaller than
   ``min_area_px``, or with no point within ``touch_m`` of the plane (they float above
   the table), dropped. Off-colour patches without depth (occlusion shadows, steep folds)
   that border the cloth found are cloth too.

**Not separated:** the arm where it reaches over the table close to its surface: its links
then pass for a raised region of cloth. On the rendered collar dataset this is most of the
false positives (mean IoU with the label masks in the README's collar section).

Pure function, :func:`segment_cloth`; the result says why when the mask is empty.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

from systems.camera import CameraIntrinsics
from systems.collar.inputs import check_depth, check_rgb
from systems.grasp.cloud import as_transform, depth_to_points, up_in_frame
from systems.ironing.segmentation import SegmentationParams, find_board_plane


@dataclass(frozen=True)
class ClothMaskParams:
    """Parameters of :func:`segment_cloth` (ours; the paper gives none). The defaults suit a
    Kinect-class camera 0.8–1.3 m above the table."""

    plane_threshold_m: float = 0.01  # RANSAC inlier distance of the table plane
    max_plane_tilt_deg: float = 25.0  # table normal vs world up
    raised_m: float = 0.012  # this far above the plane is cloth, whatever its colour
    below_m: float = 0.01  # cloth is never further below the plane than this (depth noise)
    touch_m: float = 0.01  # a cloth region has points this close to the plane
    max_height_m: float = 0.30  # higher than this above the table is not cloth lying on it
    color_threshold: float = 20.0  # ΔE from the table's colour (step 3)
    lightness_weight: float = 0.5  # w_L
    edge_margin_m: float = 0.03  # cloth lies this far inside the table's edge (the arm's
    # pedestal and lowest links pass just outside it)
    border_band_m: float = 0.05  # the table's colour is taken this close to its border
    close_px: int = 7  # closing kernel (square side)
    open_px: int = 3  # opening kernel
    min_area_px: int = 300  # smaller components are dropped
    stride_px: int = 2  # RANSAC on every stride-th pixel each way
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("plane_threshold_m", "raised_m", "max_height_m", "color_threshold"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"ClothMaskParams.{name} must be positive, got {v}")
        if not 0 <= self.lightness_weight <= 1:
            raise ValueError("ClothMaskParams.lightness_weight must be in [0, 1], got "
                             f"{self.lightness_weight}")
        for name in ("close_px", "open_px", "min_area_px", "stride_px"):
            if int(getattr(self, name)) < (1 if name == "stride_px" else 0):
                raise ValueError(f"ClothMaskParams.{name} must be ≥ "
                                 f"{1 if name == 'stride_px' else 0}, got "
                                 f"{getattr(self, name)}")


@dataclass(frozen=True, eq=False)
class ClothMask:
    """The (H, W) cloth ``mask``, the table's ``table_region`` and ``table_lab`` colour
    (L*, a*, b*), the ``height_m`` of every pixel above the table plane (NaN without depth),
    and ``reason`` ("" when some cloth was found)."""

    mask: NDArray[np.bool_]
    table_region: NDArray[np.bool_]
    table_lab: NDArray[np.float64] | None
    height_m: NDArray[np.float64]
    reason: str

    @property
    def empty(self) -> bool:
        return not bool(self.mask.any())


def lab_image(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """CIELAB (L* in [0, 100]) of an sRGB uint8 image (OpenCV, D65)."""
    return cv2.cvtColor(rgb.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)


def color_distance(lab: NDArray, reference: NDArray, lightness_weight: float) -> NDArray:
    """Step 3's ΔE of every pixel of ``lab`` (…, 3) from ``reference`` (3,)."""
    d = np.asarray(lab, np.float64) - np.asarray(reference, np.float64)
    d[..., 0] *= lightness_weight
    return np.sqrt((d ** 2).sum(axis=-1))


def _robust_colour(lab: NDArray, params: ClothMaskParams) -> NDArray[np.float64]:
    """The table's colour: the median of its border pixels, then the mean of those within
    the colour threshold of it (twice), so that cloth lying at the border does not pull it."""
    c = np.median(lab, axis=0)
    for _ in range(2):
        near = color_distance(lab, c, params.lightness_weight) < params.color_threshold
        if near.sum() < 10:
            break
        c = lab[near].mean(axis=0)
    return c.astype(np.float64)


def _empty(shape: tuple[int, int], reason: str, region=None, lab=None, height=None
           ) -> ClothMask:
    return ClothMask(np.zeros(shape, bool), np.zeros(shape, bool) if region is None else region,
                     lab, np.full(shape, np.nan) if height is None else height, reason)


def segment_cloth(rgb: ArrayLike, depth: ArrayLike, intrinsics: CameraIntrinsics,
                  X_WC: object, params: ClothMaskParams | None = None) -> ClothMask:
    """The cloth mask of one RGB-D image (module docstring, steps 1–4).

    ``depth`` in metres (NaN or 0 where there is no return), ``X_WC`` the camera's pose in a
    world frame whose +z is up. Empty, with the reason, when there is no valid depth, no
    table plane, or nothing on the table.

    Raises:
        ValueError: malformed inputs (named).
    """
    p = ClothMaskParams() if params is None else params
    rgb = check_rgb(rgb)
    H, W = rgb.shape[:2]
    z = check_depth(depth, (H, W))
    if (intrinsics.height, intrinsics.width) != (H, W):
        raise ValueError(f"the intrinsics are {intrinsics.height}×{intrinsics.width}, the "
                         f"images {H}×{W}")
    up = up_in_frame(as_transform(X_WC))
    grid = depth_to_points(z, intrinsics)
    valid = np.isfinite(grid[..., 2])
    if not valid.any():
        return _empty((H, W), "no valid depth")
    s = int(p.stride_px)
    sub = np.zeros((H, W), bool)
    sub[::s, ::s] = True
    pick = np.flatnonzero((valid & sub).ravel())
    plane = find_board_plane(grid.reshape(-1, 3)[pick], SegmentationParams(
        up_W=tuple(up), max_board_tilt_deg=p.max_plane_tilt_deg,
        ransac_threshold_m=p.plane_threshold_m, seed=p.seed))
    if isinstance(plane, str):
        return _empty((H, W), f"no table: {plane}")
    height = (grid - plane.point) @ plane.normal  # NaN where there is no depth
    inliers = pick[plane.inliers]
    to_plane = plane.axes.T  # (3, 2): in-plane coordinates of a point relative to plane.point
    try:
        hull = ConvexHull((grid.reshape(-1, 3)[inliers] - plane.point) @ to_plane)
    except QhullError:
        return _empty((H, W), "no table: its inliers span no area", height=height)
    inside = np.full(H * W, -np.inf)  # distance inside the hull's boundary (m), −inf outside
    flat = grid.reshape(-1, 3)
    ok = np.flatnonzero(valid.ravel())
    foot = (flat[ok] - plane.point) @ to_plane  # the vertical projection's in-plane coords
    inside[ok] = -(foot @ hull.equations[:, :2].T + hull.equations[:, 2]).max(axis=1)
    region = (inside >= p.edge_margin_m).reshape(H, W)
    if not region.any():
        return _empty((H, W), f"no table: nothing in view lies {p.edge_margin_m} m inside "
                      "the table's edge", height=height)
    lab = lab_image(rgb)
    border = inliers[inside[inliers] < p.border_band_m]
    rows, cols = np.divmod(border if len(border) >= 10 else inliers, W)
    table_lab = _robust_colour(lab[rows, cols], p)
    with np.errstate(invalid="ignore"):
        in_band = (height > -p.below_m) & (height < p.max_height_m)
        raised = height > p.raised_m
    off_colour = color_distance(lab, table_lab, p.lightness_weight) > p.color_threshold
    cloth = (region & valid & in_band & (raised | off_colour)).astype(np.uint8)
    if p.close_px > 1:
        cloth = cv2.morphologyEx(cloth, cv2.MORPH_CLOSE, np.ones((p.close_px,) * 2, np.uint8))
    if p.open_px > 1:
        cloth = cv2.morphologyEx(cloth, cv2.MORPH_OPEN, np.ones((p.open_px,) * 2, np.uint8))
    cloth &= region.astype(np.uint8)
    # Cloth lies on the table: a region none of whose points is within touch_m of the plane
    # floats above it, and is not cloth.
    _, labels, stats, _ = cv2.connectedComponentsWithStats(cloth, connectivity=8)
    big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= p.min_area_px) + 1
    with np.errstate(invalid="ignore"):
        low = valid & (np.abs(height) < p.touch_m)
    mask = np.isin(labels, np.intersect1d(big, np.unique(labels[low & (labels > 0)])))
    # No depth return (occlusion shadows, steep folds): off-colour patches without depth
    # that border the cloth found are cloth too.
    rr, cc = np.nonzero(region)
    outline = np.zeros((H, W), np.uint8)
    cv2.fillConvexPoly(outline, cv2.convexHull(np.stack([cc, rr], 1).astype(np.int32)), 1)
    holes = (~valid & off_colour & outline.astype(bool)).astype(np.uint8)
    _, hole_labels = cv2.connectedComponents(holes, connectivity=8)
    grown = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    mask |= np.isin(hole_labels, np.unique(hole_labels[grown & (hole_labels > 0)])) & \
        (hole_labels > 0)
    if p.close_px > 1:
        mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE,
                                np.ones((p.close_px,) * 2, np.uint8)).astype(bool)
    if not mask.any():
        return _empty((H, W), f"no cloth on the table: no region of ≥ {p.min_area_px} px "
                      f"off the table's colour (ΔE > {p.color_threshold}) or raised > "
                      f"{p.raised_m} m above it", region, table_lab, height)
    return ClothMask(mask, region, table_lab, height, "")


def mask_the_model_needs(model_info: dict, rgb: ArrayLike, depth: ArrayLike,
                         intrinsics: CameraIntrinsics, X_WC: object) -> ClothMask | None:
    """The segmented cloth mask for a collar model trained on cloth masks
    (``model_info["cloth_mask"]``, ``laundry train collars --cloth-mask``), else None: such a
    model needs the mask the paper assumes at detection too."""
    if not model_info.get("cloth_mask"):
        return None
    return segment_cloth(rgb, depth, intrinsics, X_WC)


__all__ = ["ClothMask", "ClothMaskParams", "color_distance", "lab_image",
           "mask_the_model_needs", "segment_cloth"]

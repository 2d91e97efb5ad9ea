"""Checking for items fallen on the floor (``washing_machine_loading_mgac.md`` §2.3).

As in §2.3: an image I_of of the floor is taken before loading; a new image I is compared
with it in the HSV colour space (Sural et al. 2002), on the hue and on the value channel,
and the larger of the two differences is kept per pixel ("in some cases, the difference in
the hue channel is very small ... in other cases, this can happen in the value channel as
well and therefore, we consider the larger value"). Differences below the threshold (the
same 50 as §2.2's, which §2.3 reuses: "we use the same idea here as well") are ignored; a
morphological closing fills the item's gaps, and the largest connected component is the
item on the floor. Its grasp point is lifted to 3D on the floor plane (z = ``floor_z_m`` in
the world) along the pixel's ray, from the camera pose.

Two details the paper leaves open, chosen here: hue is circular (OpenCV's 8-bit hue runs
over 0..179), so the hue difference is the shorter way round the circle, rescaled to 0..255
like the value's; and hue is undefined on grey pixels (OpenCV calls it 0, which is also red's
hue, so a red shirt on a grey floor would show no hue change at all). So the hue term is the
circular difference where both images are saturated (≥ ``min_saturation_for_hue``), the
saturation change |S − S_of| where only one of them is (a colour appearing on, or vanishing
from, a grey surface — the paper's Fig. 7 caption itself shows a saturation difference), and
0 where neither is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform

from systems.camera import CameraIntrinsics
from systems.inspection.projection import as_rgb, intersect_pixels_with_plane
from systems.inspection.types import (
    STATUS_BEHIND_CAMERA,
    STATUS_OK,
    FloorImages,
    FloorReport,
)


@dataclass(frozen=True)
class FloorParams:
    """Parameters of the floor inspection; the paper's values where it gives one (§2.3)."""

    difference_threshold: int = 50  # |I − I_of| below this is ignored (§2.2's 50, reused)
    min_saturation_for_hue: int = 40  # hue is defined where S ≥ this, 0..255 (ours)
    closing_kernel_px: int = 7  # diameter of the closing's elliptic element (ours)
    min_item_area_px: int = 150  # the largest component is an item from this size on (ours)
    floor_z_m: float = 0.0  # the floor plane z in the world frame

    def __post_init__(self) -> None:
        if not (0 <= self.difference_threshold <= 255):
            raise ValueError(f"difference_threshold must be in [0, 255], got "
                             f"{self.difference_threshold!r}")
        if not (0 <= self.min_saturation_for_hue <= 255):
            raise ValueError(f"min_saturation_for_hue must be in [0, 255], got "
                             f"{self.min_saturation_for_hue!r}")
        if self.closing_kernel_px < 1:
            raise ValueError(f"closing_kernel_px must be >= 1, got {self.closing_kernel_px!r}")
        if self.min_item_area_px < 1:
            raise ValueError(f"min_item_area_px must be >= 1, got {self.min_item_area_px!r}")
        if not math.isfinite(self.floor_z_m):
            raise ValueError(f"floor_z_m must be finite, got {self.floor_z_m!r}")


def hsv_difference(rgb: NDArray[np.uint8], reference: NDArray[np.uint8],
                   min_saturation_for_hue: int = 40
                   ) -> tuple[NDArray[np.uint8], NDArray[np.uint8], NDArray[np.uint8]]:
    """(hue difference, value difference, their maximum), each uint8 in 0..255.

    The hue difference is circular (OpenCV's 8-bit hue 0..179 spans 360°) and rescaled so
    that opposite hues give 255, where both pixels are saturated to at least
    ``min_saturation_for_hue``; where only one is, the hue of the other is undefined and the
    saturation change |S − S_ref| stands in; where neither is, it is 0.
    """
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV).astype(np.int16)
    hsv_ref = cv2.cvtColor(reference, cv2.COLOR_RGB2HSV).astype(np.int16)
    dh = np.abs(hsv[..., 0] - hsv_ref[..., 0])
    dh = np.minimum(dh, 180 - dh)  # 0..90
    dh = np.round(dh * (255.0 / 90.0)).astype(np.int16)
    sat, sat_ref = hsv[..., 1] >= min_saturation_for_hue, hsv_ref[..., 1] >= \
        min_saturation_for_hue
    ds = np.abs(hsv[..., 1] - hsv_ref[..., 1])
    dh = np.where(sat & sat_ref, dh, np.where(sat | sat_ref, ds, 0)).astype(np.uint8)
    dv = np.abs(hsv[..., 2] - hsv_ref[..., 2]).astype(np.uint8)
    return dh, dv, np.maximum(dh, dv)


def grasp_pixel(component: NDArray[np.bool_]) -> tuple[tuple[float, float], tuple[int, int]]:
    """(centroid (row, col), grasp pixel (row, col)) of a component: the centroid's pixel if it
    lies on the component, else its most interior pixel (largest distance to the border)."""
    rows, cols = np.nonzero(component)
    cr, cc = float(rows.mean()), float(cols.mean())
    ir, ic = round(cr), round(cc)
    if component[ir, ic]:
        return (cr, cc), (ir, ic)
    dist = cv2.distanceTransform(component.astype(np.uint8), cv2.DIST_L2, 5)
    r, c = np.unravel_index(int(np.argmax(dist)), dist.shape)
    return (cr, cc), (int(r), int(c))


def inspect_floor(image, reference, intrinsics: CameraIntrinsics, X_WC: RigidTransform,
                  params: FloorParams | None = None, *, roi=None,
                  keep_images: bool = True) -> FloorReport:
    """§2.3 on one image of the floor against the empty-floor reference.

    Args:
        image: the current image (H × W × 3 RGB or × 4 RGBA, uint8).
        reference: I_of, the same camera's image of the floor before loading.
        intrinsics: the camera's pinhole intrinsics (no distortion).
        X_WC: the camera's pose in the world.
        params: :class:`FloorParams` (default: the paper's values).
        roi: optional H × W mask (bool or uint8, nonzero = inspect), e.g. the floor area.
        keep_images: attach the diagnostic :class:`FloorImages` to the report.

    Returns:
        A :class:`FloorReport`: ``item_fallen`` with the grasp point, or the explicit
        "nothing fallen" result with the largest change's size in ``reason``.

    Raises:
        ValueError: an image or ROI of the wrong shape, dtype or size.
    """
    params = params if params is not None else FloorParams()
    rgb = as_rgb(image, "image", intrinsics)
    ref = as_rgb(reference, "reference", intrinsics)
    if not isinstance(X_WC, RigidTransform):
        raise ValueError(f"X_WC must be a RigidTransform, got {type(X_WC).__name__}")
    if roi is not None:
        roi = np.asarray(roi)
        if roi.shape != rgb.shape[:2]:
            raise ValueError(f"roi must be {rgb.shape[0]}×{rgb.shape[1]}, got {roi.shape}")
        roi = roi.astype(bool)
    dh, dv, diff = hsv_difference(rgb, ref, params.min_saturation_for_hue)
    mask = (diff >= params.difference_threshold).astype(np.uint8)
    if roi is not None:
        mask &= roi.astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (params.closing_kernel_px,) * 2)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    if roi is not None:
        mask &= roi.astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA])) if count > 1 else 0
    area = int(stats[largest, cv2.CC_STAT_AREA]) if largest else 0
    component = (labels == largest) if largest else np.zeros(mask.shape, bool)
    images = (FloorImages(dh, dv, diff, mask * 255, component.astype(np.uint8) * 255)
              if keep_images else None)
    if area < params.min_item_area_px:
        return FloorReport(STATUS_OK, f"nothing on the floor (largest change {area} px < "
                                      f"{params.min_item_area_px} px)", images=images)
    (cr, cc), (gr, gc) = grasp_pixel(component)
    up = np.array([0.0, 0.0, 1.0])
    p, ok = intersect_pixels_with_plane(intrinsics, X_WC, [(gr, gc)],
                                        [0.0, 0.0, params.floor_z_m], up)
    if not ok[0]:
        return FloorReport(STATUS_BEHIND_CAMERA,
                           "the changed region's ray does not meet the floor in front of the "
                           "camera", images=images)
    # Its area on the floor: each pixel's footprint is (depth² / (fx fy)) / cos(incidence).
    rows, cols = np.nonzero(component)
    pts, ok_all = intersect_pixels_with_plane(intrinsics, X_WC, np.column_stack([rows, cols]),
                                              [0.0, 0.0, params.floor_z_m], up)
    o = X_WC.translation()
    d = pts[ok_all] - o
    dist2 = np.sum(d * d, axis=1)
    cos_inc = np.abs(d[:, 2]) / np.sqrt(dist2)
    # pixel solid angle ≈ cos³(off-axis) / (fx fy); footprint = solid angle · dist² / cos_inc
    ray_C = d @ X_WC.rotation().matrix()
    cos_axis = ray_C[:, 2] / np.sqrt(dist2)
    area_m2 = float(np.sum(cos_axis**3 / (intrinsics.fx * intrinsics.fy) * dist2 / cos_inc))
    return FloorReport(STATUS_OK, f"an item on the floor ({area} px)", item_fallen=True,
                       item_rc=(cr, cc), grasp_rc=(float(gr), float(gc)), grasp_W=p[0],
                       item_area_px=area, item_area_m2=area_m2, images=images)

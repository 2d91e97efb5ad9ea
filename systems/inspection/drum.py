"""Checking for items partly outside the drum (``washing_machine_loading_mgac.md`` §2.2).

The pipeline of §2.2, on a 2D camera that sees the washer's front and its top-panel AprilTag:

1. **Tag → drum.** The AprilTag's pose X_CT (``solvePnP`` with the tag's known side) and the
   washer model's fixed transforms (tag → drum-opening centre O, tag → drum centre D,
   :class:`DrumGeometry`) give the opening's centre, the drum axis (+x of O, "the direction
   of the AprilTag x-axis also dictates the direction of the drum central axis", §2.4/Fig. 8)
   and the door plane (the y-z plane of O). Nothing is read from the simulator.
2. **Circles.** The station's drum camera looks at the door from the side and above, so the
   opening is an ellipse in the image. The image is therefore first rectified onto the door
   plane (the homography the tag pose gives, :func:`~systems.inspection.projection.
   plane_homography`), where the opening is a circle again; the inner circle (the opening's
   edge) and the outer circle (the gasket's edge) are found there by the Hough transform
   (Yuen et al. 1990, OpenCV's ``HOUGH_GRADIENT``). A circle is accepted only if its centre
   lies within ``circle_center_tol_m`` of the tag's prediction and its radius within
   ``circle_radius_tol_frac`` of the model's ("to ensure that the correct circle is
   detected, we place a fiduciary marker ... at a known position relative to the drum
   center"); a circle with no acceptable candidate falls back to the model's (its
   ``source`` says which).
3. **ROI and log-polar.** The ROI is the annulus between the two circles, and (ours) a strip
   of the front face ``roi_beyond_outer_m`` wide just outside the outer circle. §2.2's
   annulus is a white surface ("the contrast against the white surface"); the bundled
   washer's annulus is its mid-grey gasket, against which a mid-grey garment shows no
   difference at all. A garment hanging over the rim also covers the face below the gasket,
   which is white, so no garment matches both. The image is
   resampled in log-polar coordinates about the drum centre, ρ = log √((x−x_c)² + (y−y_c)²),
   θ = atan((y−y_c)/(x−x_c)) (§2.2's two equations), with (x, y) on the door plane, so that
   the annulus becomes a rectangular band of columns.
4. **Difference.** |I − I_od| against the empty-drum reference I_od taken before loading
   (maximum over the colour channels); values below the threshold (50, §2.2) are ignored.
   The largest connected changed region in the band (if it covers at least
   ``min_item_area_frac`` of the annulus) is an item partly outside the drum; its grasp
   point is the region's log-polar centroid snapped onto the region, lifted to 3D on the
   door plane (a 2D camera has no depth: the pixel's ray meets the plane known from the tag).

The camera is assumed not to move between the reference and the inspection (the same
rectification is applied to both images).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform

from systems.camera import CameraIntrinsics
from systems.inspection.apriltag import TagParams, detect_tags, estimate_tag_pose
from systems.inspection.projection import as_rgb, plane_homography, project
from systems.inspection.types import (
    SOURCE_HOUGH,
    SOURCE_MODEL,
    STATUS_BEHIND_CAMERA,
    STATUS_NO_REFERENCE,
    STATUS_OK,
    STATUS_OPENING_NOT_VISIBLE,
    STATUS_TAG_NOT_FOUND,
    Circle,
    DrumImages,
    DrumReport,
    TagDetection,
)


def _washer_X_TO() -> RigidTransform:
    # models/tools/generate_models.py: tag centre at (TAG_X, 0, H + TAG_LIFT) = (0.15, 0,
    # 0.851), opening centre at (D/2, 0, DOOR_Z) = (0.30, 0, 0.45), both unrotated.
    return RigidTransform([0.30 - 0.15, 0.0, 0.45 - 0.851])


def _washer_X_TD() -> RigidTransform:
    # drum centre at ((x_front_in + x_back_drum) / 2, 0, DOOR_Z) = (0.105, 0, 0.45).
    return RigidTransform([0.105 - 0.15, 0.0, 0.45 - 0.851])


@dataclass(frozen=True)
class DrumGeometry:
    """The washer model's fixed geometry around the tag (``models/washer/washer.sdf``).

    ``X_TO``: the drum-opening frame O (centre of the opening on the front face, +x out of
    the washer, +z up) in the tag frame T; ``X_TD``: the drum centre D in T;
    ``inner_radius_m``: the opening's radius (DOOR_R); ``outer_radius_m``: the door gasket's
    outer radius (DOOR_R + 0.035). Defaults are the bundled washer's; :meth:`from_plant` reads
    them from any plant's model (fixed frame offsets only — no simulated pose).
    """

    X_TO: RigidTransform = field(default_factory=_washer_X_TO)
    X_TD: RigidTransform = field(default_factory=_washer_X_TD)
    inner_radius_m: float = 0.15
    outer_radius_m: float = 0.185

    def __post_init__(self) -> None:
        if not (0 < self.inner_radius_m < self.outer_radius_m):
            raise ValueError("DrumGeometry: need 0 < inner_radius_m < outer_radius_m, got "
                             f"{self.inner_radius_m!r}, {self.outer_radius_m!r}")

    @classmethod
    def from_plant(cls, plant, model_instance, *, tag_frame: str = "apriltag",
                   opening_frame: str = "drum_opening_center",
                   drum_frame: str = "drum_center", inner_radius_m: float = 0.15,
                   outer_radius_m: float = 0.185) -> DrumGeometry:
        """The tag → opening and tag → drum transforms from a (finalized or not) plant's
        washer model. The three frames must be fixed to one body."""
        frames = [plant.GetFrameByName(n, model_instance)
                  for n in (tag_frame, opening_frame, drum_frame)]
        if len({f.body().index() for f in frames}) != 1:
            raise ValueError("DrumGeometry.from_plant: the tag, opening and drum frames must "
                             "be on one body")
        X_BT, X_BO, X_BD = (f.GetFixedPoseInBodyFrame() for f in frames)
        return cls(X_BT.inverse() @ X_BO, X_BT.inverse() @ X_BD, inner_radius_m,
                   outer_radius_m)


@dataclass(frozen=True)
class DrumParams:
    """Parameters of the drum inspection; the paper's values where it gives one (§2.2)."""

    tag: TagParams = field(default_factory=TagParams)
    geometry: DrumGeometry = field(default_factory=DrumGeometry)
    difference_threshold: int = 50  # |I − I_od| below this is ignored (§2.2, "set at 50")
    px_per_m: float = 600.0  # resolution of the door-plane rectification (ours)
    rectified_half_width: float = 1.5  # rectified image half-width, × outer radius (ours)
    hough_canny_high: float = 100.0  # HoughCircles param1: Canny's high threshold (ours)
    hough_votes: float = 18.0  # HoughCircles param2: accumulator threshold (ours)
    circle_center_tol_m: float = 0.02  # tag check: Hough centre vs prediction (ours)
    circle_radius_tol_frac: float = 0.15  # tag check: Hough radius vs model (ours)
    n_theta: int = 360  # log-polar rows, θ in [0, 2π) (ours)
    n_rho: int = 160  # log-polar columns, ρ = log r (ours)
    r_min_frac: float = 0.5  # log-polar r_min, × inner radius (ours)
    r_max_frac: float = 1.4  # log-polar r_max, × outer radius (ours)
    roi_margin_m: float = 0.005  # ROI starts this far outside the inner circle (ours: the
    # gasket stands proud of the door plane, so at its inner edge an oblique camera sees
    # past it into the drum)
    roi_beyond_outer_m: float = 0.03  # ROI ends this far outside the outer circle (ours)
    min_item_area_frac: float = 0.005  # changed share of the annulus that is an item (ours)

    def __post_init__(self) -> None:
        if not (0 <= self.difference_threshold <= 255):
            raise ValueError(f"difference_threshold must be in [0, 255], got "
                             f"{self.difference_threshold!r}")
        for name in ("px_per_m", "rectified_half_width", "hough_canny_high", "hough_votes",
                     "circle_center_tol_m", "circle_radius_tol_frac", "r_min_frac",
                     "r_max_frac"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.n_theta < 8 or self.n_rho < 8:
            raise ValueError("n_theta and n_rho must be >= 8")
        if not (0 <= self.min_item_area_frac < 1):
            raise ValueError(f"min_item_area_frac must be in [0, 1), got "
                             f"{self.min_item_area_frac!r}")
        if self.r_min_frac * self.geometry.inner_radius_m >= \
                self.r_max_frac * self.geometry.outer_radius_m:
            raise ValueError("log-polar r_min must be below r_max")
        if self.geometry.outer_radius_m + self.roi_beyond_outer_m >= \
                self.r_max_frac * self.geometry.outer_radius_m:
            raise ValueError("the ROI (outer radius + roi_beyond_outer_m) must end inside the "
                             "log-polar image (r_max_frac × outer radius)")
        if not (math.isfinite(self.roi_beyond_outer_m) and self.roi_beyond_outer_m >= 0):
            raise ValueError(f"roi_beyond_outer_m must be >= 0 (0: the paper's annulus), got "
                             f"{self.roi_beyond_outer_m!r}")
        if not (0 <= self.roi_margin_m < self.geometry.outer_radius_m
                - self.geometry.inner_radius_m):
            raise ValueError(f"roi_margin_m must be in [0, outer − inner radius), got "
                             f"{self.roi_margin_m!r}")


# --------------------------------------------------------------------------------------------
# Steps


def find_tag(rgb: NDArray[np.uint8], intrinsics: CameraIntrinsics, params: TagParams
             ) -> TagDetection | None:
    """The tag ``params.tag_id`` of ``params.family`` in an RGB image with its pose, or None
    (not seen, or its pose does not fit the corners)."""
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    for tag_id, corners in detect_tags(grey, params.family):
        if tag_id != params.tag_id:
            continue
        X_CT, err = estimate_tag_pose(corners, intrinsics, params.size_m)
        if err <= params.max_reprojection_error_px:
            return TagDetection(tag_id, corners, X_CT, err)
    return None


def rectify_door(rgb: NDArray[np.uint8], intrinsics: CameraIntrinsics, X_CO: RigidTransform,
                 params: DrumParams) -> tuple[NDArray[np.uint8], NDArray[np.float64], float]:
    """The door plane seen face-on: (image, homography rectified → camera, centre pixel)."""
    half = params.rectified_half_width * params.geometry.outer_radius_m * params.px_per_m
    size = 2 * round(half) + 1
    c = float(round(half))
    H = plane_homography(intrinsics, X_CO, params.px_per_m, (c, c))
    rectified = cv2.warpPerspective(rgb, H, (size, size),
                                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                    borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return rectified, H, c


def hough_circle(grey: NDArray[np.uint8], center_px: float, radius_px: float,
                 params: DrumParams) -> tuple[float, float, float] | None:
    """The strongest Hough circle ``(col, row, radius)`` in the rectified grey image that
    passes the tag check against the predicted centre ``(center_px, center_px)`` and
    radius; None if there is none."""
    tol_r = params.circle_radius_tol_frac * radius_px
    tol_c = params.circle_center_tol_m * params.px_per_m
    circles = cv2.HoughCircles(
        grey, cv2.HOUGH_GRADIENT, dp=1, minDist=1.0, param1=params.hough_canny_high,
        param2=params.hough_votes, minRadius=max(1, int(radius_px - tol_r)),
        maxRadius=math.ceil(radius_px + tol_r))
    if circles is None:
        return None
    for x, y, r in circles.reshape(-1, 3):  # strongest first
        if math.hypot(x - center_px, y - center_px) <= tol_c and abs(r - radius_px) <= tol_r:
            return float(x), float(y), float(r)
    return None


def log_polar_maps(intrinsics: CameraIntrinsics, X_CO: RigidTransform,
                   center_O: tuple[float, float], r_min: float, r_max: float, n_theta: int,
                   n_rho: int) -> tuple[NDArray[np.float32], NDArray[np.float32],
                                        NDArray[np.float64], NDArray[np.float64]]:
    """``cv2.remap`` maps that sample the camera image on a log-polar grid of the door plane
    about ``center_O`` = (y, z) in O: row j is θ_j = 2π j / n_theta (from +y of O toward +z),
    column i is ρ_i = log r_min + i (log r_max − log r_min) / (n_rho − 1). Returns
    ``(map_col, map_row, theta, r)``; samples behind the camera map to −1 (outside)."""
    theta = 2.0 * np.pi * np.arange(n_theta) / n_theta
    r = np.exp(np.linspace(math.log(r_min), math.log(r_max), n_rho))
    y = center_O[0] + np.cos(theta)[:, None] * r[None, :]
    z = center_O[1] + np.sin(theta)[:, None] * r[None, :]
    p_O = np.stack([np.zeros_like(y), y, z], axis=-1).reshape(-1, 3)
    R = X_CO.rotation().matrix()
    p_C = p_O @ R.T + X_CO.translation()
    front = p_C[:, 2] > 1e-6
    rc = np.full((len(p_C), 2), -1.0)
    rc[front] = project(intrinsics, p_C[front])
    map_row = rc[:, 0].reshape(n_theta, n_rho).astype(np.float32)
    map_col = rc[:, 1].reshape(n_theta, n_rho).astype(np.float32)
    return map_col, map_row, theta, r


def _remap(rgb, map_col, map_row):
    return cv2.remap(rgb, map_col, map_row, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                     borderValue=0)


def _largest_band_component(mask: NDArray[np.bool_], weights: NDArray[np.float64]):
    """Largest (area-weighted) 8-connected component of a log-polar band mask whose rows wrap
    around (θ = 0 ≡ 2π). Returns (rows, cols, weighted area) of its pixels, rows in the
    original (unrolled) numbering, or None."""
    if not mask.any():
        return None
    n = mask.shape[0]
    shift = int(np.argmin(mask.sum(axis=1)))  # put the seam on the emptiest row
    rolled = np.roll(mask, -shift, axis=0).astype(np.uint8)
    count, labels = cv2.connectedComponents(rolled, connectivity=8)
    if count > 2 and rolled[0].any() and rolled[-1].any():  # fully occupied rows: join ends
        for a in np.unique(labels[0][labels[0] > 0]):
            for b in np.unique(labels[-1][labels[-1] > 0]):
                labels[labels == b] = a
    best, best_area = None, 0.0
    for k in np.unique(labels[labels > 0]):
        rows, cols = np.nonzero(labels == k)
        area = float(weights[cols].sum())
        if area > best_area:
            best, best_area = (rows, cols), area
    rows, cols = best
    return (rows + shift) % n, cols, best_area, shift


# --------------------------------------------------------------------------------------------
# The inspection


def drum_pose_from_tag(X_WC: RigidTransform, X_CT: RigidTransform, geometry: DrumGeometry
                       ) -> tuple[RigidTransform, RigidTransform, RigidTransform]:
    """(X_WT, X_WO, X_WD): the tag, drum-opening and drum-centre poses in the world."""
    X_WT = X_WC @ X_CT
    return X_WT, X_WT @ geometry.X_TO, X_WT @ geometry.X_TD


def inspect_drum(image, reference, intrinsics: CameraIntrinsics, X_WC: RigidTransform,
                 params: DrumParams | None = None, *, keep_images: bool = True) -> DrumReport:
    """§2.2 on one image of the washer's front against the empty-drum reference.

    Args:
        image: the current image (H × W × 3 RGB or × 4 RGBA, uint8).
        reference: I_od, the same camera's image of the empty drum before loading; None to
            only locate the drum (a ``STATUS_NO_REFERENCE`` report with the pose and circles).
        intrinsics: the camera's pinhole intrinsics (no distortion).
        X_WC: the camera's pose in the world (for the 3D outputs).
        params: :class:`DrumParams` (default: the paper's values and the bundled washer).
        keep_images: attach the diagnostic :class:`DrumImages` to the report.

    Returns:
        A :class:`DrumReport`; ``STATUS_TAG_NOT_FOUND`` (everything else ``None``) when the
        tag is not seen, ``STATUS_OPENING_NOT_VISIBLE`` / ``STATUS_BEHIND_CAMERA`` when the
        tag is seen but the opening cannot be.

    Raises:
        ValueError: an image of the wrong shape, dtype or size.
    """
    params = params if params is not None else DrumParams()
    rgb = as_rgb(image, "image", intrinsics)
    ref = None if reference is None else as_rgb(reference, "reference", intrinsics)
    if not isinstance(X_WC, RigidTransform):
        raise ValueError(f"X_WC must be a RigidTransform, got {type(X_WC).__name__}")
    geo = params.geometry

    tag = find_tag(rgb, intrinsics, params.tag)
    if tag is None:
        return DrumReport.empty(
            STATUS_TAG_NOT_FOUND,
            f"AprilTag {params.tag.family} id {params.tag.tag_id} not found in the image "
            "(covered or out of view): the drum is not located")
    X_WT, X_WO, X_WD = drum_pose_from_tag(X_WC, tag.X_CT, geo)
    X_CO = tag.X_CT @ geo.X_TO
    pose = dict(tag=tag, X_WT=X_WT, p_WO=X_WO.translation(),
                drum_axis_W=X_WO.rotation().matrix()[:, 0], p_WD=X_WD.translation())
    p_CO = X_CO.translation()
    if p_CO[2] <= 0 or p_CO @ X_CO.rotation().matrix()[:, 0] >= 0:
        return DrumReport.empty(STATUS_BEHIND_CAMERA,
                                "the door plane is behind the camera or faces away", **pose)
    pred = project(intrinsics, p_CO)[0]
    pose["predicted_center_rc"] = (float(pred[0]), float(pred[1]))
    if not (0 <= pred[0] <= intrinsics.height - 1 and 0 <= pred[1] <= intrinsics.width - 1):
        return DrumReport.empty(STATUS_OPENING_NOT_VISIBLE,
                                f"the opening's predicted centre {pred.round(1).tolist()} "
                                "is outside the image", **pose)

    # Circles by the Hough transform on the rectified door plane, checked against the tag.
    rectified, _, c = rectify_door(rgb, intrinsics, X_CO, params)
    grey = cv2.GaussianBlur(cv2.cvtColor(rectified, cv2.COLOR_RGB2GRAY), (5, 5), 1.2)
    k = params.px_per_m
    circles = []
    for radius in (geo.inner_radius_m, geo.outer_radius_m):
        found = hough_circle(grey, c, radius * k, params)
        if found is None:
            y, z, r, source = 0.0, 0.0, radius, SOURCE_MODEL
        else:
            y, z, r, source = (found[0] - c) / k, -(found[1] - c) / k, found[2] / k, \
                SOURCE_HOUGH
        rc = project(intrinsics, (X_CO @ np.array([0.0, y, z]))[None])[0]
        circles.append(Circle((float(rc[0]), float(rc[1])), (y, z), float(r), source))
    inner, outer = circles
    if outer.radius_m <= inner.radius_m:  # inconsistent pair: trust the model
        inner = Circle(pose["predicted_center_rc"], (0.0, 0.0), geo.inner_radius_m,
                       SOURCE_MODEL)
        outer = Circle(pose["predicted_center_rc"], (0.0, 0.0), geo.outer_radius_m,
                       SOURCE_MODEL)
    hough = [ci for ci in (inner, outer) if ci.source == SOURCE_HOUGH]
    center_O = (tuple(float(v) for v in np.mean([ci.center_O_m for ci in hough], axis=0))
                if hough else (0.0, 0.0))
    pose.update(inner=inner, outer=outer)
    if ref is None:
        return DrumReport.empty(STATUS_NO_REFERENCE, "no empty-drum reference image yet: the "
                                "drum is located but not inspected", images=None, **pose)

    # Log-polar about the drum centre, the ROI band, the difference to the reference.
    r_min = params.r_min_frac * geo.inner_radius_m
    r_max = params.r_max_frac * geo.outer_radius_m
    map_col, map_row, theta, r = log_polar_maps(intrinsics, X_CO, center_O, r_min, r_max,
                                                params.n_theta, params.n_rho)
    inside = ((map_col >= 0) & (map_col <= intrinsics.width - 1) & (map_row >= 0)
              & (map_row <= intrinsics.height - 1))
    lp = _remap(rgb, map_col, map_row)
    lp_ref = _remap(ref, map_col, map_row)
    diff = np.abs(lp.astype(np.int16) - lp_ref.astype(np.int16)).max(axis=2).astype(np.uint8)
    band_cols = (r >= inner.radius_m + params.roi_margin_m) & \
        (r <= outer.radius_m + params.roi_beyond_outer_m)
    roi = inside & band_cols[None, :]
    changed = roi & (diff >= params.difference_threshold)
    images = (DrumImages(rectified, lp, lp_ref, diff, (changed * 255).astype(np.uint8))
              if keep_images else None)
    pose["images"] = images
    if not roi.any():
        return DrumReport.empty(STATUS_OPENING_NOT_VISIBLE,
                                "the ROI annulus is outside the image", **pose)

    weights = r**2  # dA = r² dρ dθ: the log-polar grid's pixel areas
    roi_area = float((roi * weights[None, :]).sum())
    comp = _largest_band_component(changed, weights)
    if comp is None or comp[2] < params.min_item_area_frac * roi_area:
        frac = 0.0 if comp is None else comp[2] / roi_area
        return DrumReport(STATUS_OK, f"nothing on the opening's annulus (largest change "
                                     f"{100 * frac:.2f} % of the ROI)", **pose)
    rows, cols, area, shift = comp
    # The region's centroid in log-polar space (unwrapped at the seam), snapped onto it.
    unwrapped = (rows - shift) % params.n_theta
    w = weights[cols]
    cr, cc = (unwrapped * w).sum() / w.sum(), (cols * w).sum() / w.sum()
    j = int(np.argmin((unwrapped - cr) ** 2 + (cols - cc) ** 2))
    gj, gi = int(rows[j]), int(cols[j])

    def lift(theta_j, r_i):
        p_O = np.array([0.0, center_O[0] + r_i * math.cos(theta_j),
                        center_O[1] + r_i * math.sin(theta_j)])
        return X_WO @ p_O, project(intrinsics, (X_CO @ p_O)[None])[0]

    grasp_W, grasp_rc = lift(theta[gj], r[gi])
    # The region's area centroid on the door plane (may lie off an arc-shaped region).
    ys = center_O[0] + r[cols] * np.cos(theta[rows])
    zs = center_O[1] + r[cols] * np.sin(theta[rows])
    p_O = np.array([0.0, (ys * w).sum() / w.sum(), (zs * w).sum() / w.sum()])
    item_W = X_WO @ p_O
    item_rc = project(intrinsics, (X_CO @ p_O)[None])[0]
    return DrumReport(
        STATUS_OK, f"an item lies across the opening's rim ({100 * area / roi_area:.1f} % of "
                   "the ROI)",
        item_outside=True, item_rc=(float(item_rc[0]), float(item_rc[1])), item_W=item_W,
        grasp_rc=(float(grasp_rc[0]), float(grasp_rc[1])), grasp_W=grasp_W,
        item_angle_rad=float(theta[gj]), item_area_frac=area / roi_area, **pose)

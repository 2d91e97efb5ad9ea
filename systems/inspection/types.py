"""Result types of the washer-loading inspections (``washing_machine_loading_mgac.md`` §2.2,
§2.3): the AprilTag detection, a circle of the drum opening, the drum and floor reports.

Every report is a frozen dataclass; a report that found nothing says why in ``status`` and
``reason`` (``DrumReport.empty(STATUS_TAG_NOT_FOUND, "...")``). Pixel coordinates are
``(row, col)`` in the camera's own image (Drake's ``CameraInfo`` convention: integer
coordinates are pixel centres). Positions are in the world frame W, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform

# Status codes (the reason text says more).
STATUS_OK = "ok"  # the inspection ran; ``item_outside`` / ``item_fallen`` hold its answer
STATUS_NO_REFERENCE = "no_reference"  # no empty-drum / empty-floor reference image yet
STATUS_TAG_NOT_FOUND = "tag_not_found"  # the washer's AprilTag is not visible (covered, ...)
STATUS_OPENING_NOT_VISIBLE = "opening_not_visible"  # the predicted opening is off the image
STATUS_BEHIND_CAMERA = "behind_camera"  # the plane of interest is not in front of the camera

SOURCE_HOUGH = "hough"  # a circle found by the Hough transform and accepted by the tag check
SOURCE_MODEL = "model"  # no acceptable Hough circle: the tag's prediction from the model


def _frozen_array(a, shape=None) -> NDArray[np.float64]:
    a = np.array(a, dtype=float)
    if shape is not None:
        a = a.reshape(shape)
    a.setflags(write=False)
    return a


def _frozen_image(a):
    if a is None:
        return None
    a = np.array(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class TagDetection:
    """One AprilTag found in an image.

    ``corners_px`` are the 4 × 2 image corners of the tag's black square as ``(col, row)`` =
    (x, y), in OpenCV's order (the tag's top-left, top-right, bottom-right, bottom-left in its
    own frame: (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2)). ``X_CT`` is the pose of the
    tag frame T (x right, y up, z out of the tag) in the camera frame C, from ``solvePnP``;
    ``reprojection_error_px`` is the RMS corner error of that pose.
    """

    tag_id: int
    corners_px: NDArray[np.float64]
    X_CT: RigidTransform
    reprojection_error_px: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "corners_px", _frozen_array(self.corners_px, (4, 2)))


@dataclass(frozen=True)
class Circle:
    """A circle of the drum opening on the door plane.

    ``center_rc`` is where its centre falls in the camera image (row, col); ``center_O_m`` the
    centre on the door plane, ``(y, z)`` in the drum-opening frame O (the model's
    ``drum_opening_center``: +x out of the washer, +z up); ``radius_m`` its radius;
    ``source`` is :data:`SOURCE_HOUGH` or :data:`SOURCE_MODEL`.
    """

    center_rc: tuple[float, float]
    center_O_m: tuple[float, float]
    radius_m: float
    source: str


@dataclass(frozen=True, eq=False)
class DrumImages:
    """Diagnostic images of one drum inspection (for PNGs and Meshcat).

    ``rectified``: the door plane seen face-on (RGB, ``px_per_m`` pixels per metre, the
    predicted opening centre in the middle, image right = +y of O, down = −z of O);
    ``log_polar``/``log_polar_reference``: the log-polar transforms (RGB; rows θ from 0 to
    2π, columns ρ = log r from log r_min to log r_max); ``difference``: max over the colour
    channels of |I − I_od| in log-polar (uint8); ``mask``: 255 where the difference passes the
    threshold inside the ROI band (uint8, log-polar grid).
    """

    rectified: NDArray
    log_polar: NDArray
    log_polar_reference: NDArray
    difference: NDArray
    mask: NDArray

    def __post_init__(self) -> None:
        for name in ("rectified", "log_polar", "log_polar_reference", "difference", "mask"):
            object.__setattr__(self, name, _frozen_image(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class DrumReport:
    """What the drum inspection (§2.2) found.

    With ``status == STATUS_OK``: ``item_outside`` says whether something lies on the ROI
    annulus between the opening's inner and outer circle (and the strip of the front face
    just outside it, ``DrumParams.roi_beyond_outer_m``), i.e. an item is partly outside the
    drum. If it is, ``item_rc``/``item_W`` locate the largest changed region (its centroid in
    log-polar space, snapped onto the region), ``grasp_rc``/``grasp_W`` are the grasp point on
    it (on the door plane: a 2D camera measures no depth, so the pixel ray is intersected with
    the plane known from the tag pose), ``item_angle_rad`` is its angle about the drum axis
    (0 along +y of O, π/2 up) and ``item_area_frac`` the share of the ROI it covers.

    The drum itself (from the tag and the washer model, with or without an item):
    ``X_WT`` the tag pose, ``p_WO`` the opening centre, ``drum_axis_W`` the drum axis (unit,
    pointing out of the washer), ``p_WD`` the drum's centre; ``predicted_center_rc`` where the
    model puts the opening centre in the image; ``inner``/``outer`` the two circles.

    A report without a tag (``STATUS_TAG_NOT_FOUND``) has every geometric field ``None``: the
    inspector does not guess.
    """

    status: str
    reason: str
    item_outside: bool = False
    item_rc: tuple[float, float] | None = None
    item_W: NDArray[np.float64] | None = None
    grasp_rc: tuple[float, float] | None = None
    grasp_W: NDArray[np.float64] | None = None
    item_angle_rad: float | None = None
    item_area_frac: float = 0.0
    tag: TagDetection | None = None
    X_WT: RigidTransform | None = None
    p_WO: NDArray[np.float64] | None = None
    drum_axis_W: NDArray[np.float64] | None = None
    p_WD: NDArray[np.float64] | None = None
    predicted_center_rc: tuple[float, float] | None = None
    inner: Circle | None = None
    outer: Circle | None = None
    images: DrumImages | None = None

    def __post_init__(self) -> None:
        for name in ("item_W", "grasp_W", "p_WO", "drum_axis_W", "p_WD"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _frozen_array(value, 3))
        if self.status != STATUS_OK and self.item_outside:
            raise ValueError("DrumReport: item_outside needs status 'ok'")
        if self.item_outside and (self.grasp_W is None or self.item_W is None):
            raise ValueError("DrumReport: an item outside needs item_W and grasp_W")

    @property
    def found(self) -> bool:
        """The inspection ran (``status == "ok"``), whatever its answer."""
        return self.status == STATUS_OK

    @classmethod
    def empty(cls, status: str, reason: str, **geometry) -> DrumReport:
        """A report that could not inspect, because ``reason`` (``geometry``: whatever of the
        drum's pose was found before it stopped)."""
        if status == STATUS_OK:
            raise ValueError("DrumReport.empty: status must say why nothing was inspected")
        return cls(status, reason, **geometry)

    def as_dict(self) -> dict:
        """A JSON-ready summary (no images)."""

        def vec(v):
            return None if v is None else [float(x) for x in v]

        def circle(c):
            return None if c is None else {
                "center_rc": list(c.center_rc), "center_O_m": list(c.center_O_m),
                "radius_m": c.radius_m, "source": c.source}

        return {
            "status": self.status, "reason": self.reason, "item_outside": self.item_outside,
            "item_rc": vec(self.item_rc), "item_m": vec(self.item_W),
            "grasp_rc": vec(self.grasp_rc), "grasp_m": vec(self.grasp_W),
            "item_angle_rad": self.item_angle_rad, "item_area_frac": self.item_area_frac,
            "tag_found": self.tag is not None,
            "drum_opening_center_m": vec(self.p_WO), "drum_axis": vec(self.drum_axis_W),
            "drum_center_m": vec(self.p_WD),
            "predicted_center_rc": vec(self.predicted_center_rc),
            "inner_circle": circle(self.inner), "outer_circle": circle(self.outer),
        }


@dataclass(frozen=True, eq=False)
class FloorImages:
    """Diagnostic images of one floor inspection: ``hue_difference``,
    ``value_difference``, ``difference`` (their per-pixel maximum), ``mask`` (after the
    threshold and the closing) and ``component`` (the largest connected component), all
    uint8 in the camera's image grid."""

    hue_difference: NDArray
    value_difference: NDArray
    difference: NDArray
    mask: NDArray
    component: NDArray

    def __post_init__(self) -> None:
        for name in ("hue_difference", "value_difference", "difference", "mask", "component"):
            object.__setattr__(self, name, _frozen_image(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class FloorReport:
    """What the floor inspection (§2.3) found.

    With ``status == STATUS_OK``: ``item_fallen`` says whether the largest changed region is
    big enough to be an item; if it is, ``item_rc`` is its centroid (row, col),
    ``grasp_rc``/``grasp_W`` the grasp point on it (the centroid if it lies on the region,
    else the region's most interior pixel; 3D from the floor plane and the camera pose),
    ``item_area_px`` its size in pixels and ``item_area_m2`` its area on the floor.
    """

    status: str
    reason: str
    item_fallen: bool = False
    item_rc: tuple[float, float] | None = None
    grasp_rc: tuple[float, float] | None = None
    grasp_W: NDArray[np.float64] | None = None
    item_area_px: int = 0
    item_area_m2: float = 0.0
    images: FloorImages | None = None

    def __post_init__(self) -> None:
        if self.grasp_W is not None:
            object.__setattr__(self, "grasp_W", _frozen_array(self.grasp_W, 3))
        if self.status != STATUS_OK and self.item_fallen:
            raise ValueError("FloorReport: item_fallen needs status 'ok'")
        if self.item_fallen and self.grasp_W is None:
            raise ValueError("FloorReport: a fallen item needs grasp_W")

    @property
    def found(self) -> bool:
        """The inspection ran (``status == "ok"``), whatever its answer."""
        return self.status == STATUS_OK

    @classmethod
    def empty(cls, status: str, reason: str) -> FloorReport:
        """A report that could not inspect, because ``reason``."""
        if status == STATUS_OK:
            raise ValueError("FloorReport.empty: status must say why nothing was inspected")
        return cls(status, reason)

    def as_dict(self) -> dict:
        """A JSON-ready summary (no images)."""

        def vec(v):
            return None if v is None else [float(x) for x in v]

        return {
            "status": self.status, "reason": self.reason, "item_fallen": self.item_fallen,
            "item_rc": vec(self.item_rc), "grasp_rc": vec(self.grasp_rc),
            "grasp_m": vec(self.grasp_W), "item_area_px": self.item_area_px,
            "item_area_m2": self.item_area_m2,
        }

"""The washer-loading inspections (``washing_machine_loading_mgac.md`` §2.2, §2.3).

* :func:`inspect_drum` / :class:`DrumInspector` — is an item partly outside the drum?
  AprilTag pose → drum centre and axis from the washer model; the opening's inner and outer
  circles by the Hough transform (checked against the tag); the annulus ROI in log-polar
  space; the difference to the empty-drum reference (threshold 50); a grasp point on the
  item, in 3D on the door plane (:mod:`systems.inspection.drum`);
* :func:`inspect_floor` / :class:`FloorInspector` — has an item fallen on the floor? HSV
  hue/value difference to the empty-floor reference, closing, largest connected component,
  a grasp point on the floor plane (:mod:`systems.inspection.floor`), on the floor area in
  front of the washer (:func:`floor_in_front_of_washer`, :func:`floor_roi`);
* :mod:`systems.inspection.apriltag` — tag36h11 detection and pose (OpenCV ArUco).

Every inspection returns a frozen report (:class:`DrumReport`, :class:`FloorReport`) — or
the explicit empty one with its ``status`` and ``reason`` (``tag_not_found``,
``no_reference``, ...).
"""

from systems.inspection.apriltag import TagParams, detect_tags, estimate_tag_pose
from systems.inspection.drum import DrumGeometry, DrumParams, drum_pose_from_tag, inspect_drum
from systems.inspection.floor import FloorParams, hsv_difference, inspect_floor
from systems.inspection.floor_roi import floor_in_front_of_washer, floor_roi
from systems.inspection.inspector_systems import DrumInspector, FloorInspector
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
    FloorImages,
    FloorReport,
    TagDetection,
)

__all__ = [
    "SOURCE_HOUGH",
    "SOURCE_MODEL",
    "STATUS_BEHIND_CAMERA",
    "STATUS_NO_REFERENCE",
    "STATUS_OK",
    "STATUS_OPENING_NOT_VISIBLE",
    "STATUS_TAG_NOT_FOUND",
    "Circle",
    "DrumGeometry",
    "DrumImages",
    "DrumInspector",
    "DrumParams",
    "DrumReport",
    "FloorImages",
    "FloorInspector",
    "FloorParams",
    "FloorReport",
    "TagDetection",
    "TagParams",
    "detect_tags",
    "drum_pose_from_tag",
    "estimate_tag_pose",
    "floor_in_front_of_washer",
    "floor_roi",
    "hsv_difference",
    "inspect_drum",
    "inspect_floor",
]

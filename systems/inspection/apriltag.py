"""AprilTag detection and pose (``washing_machine_loading_mgac.md`` §2.2 and §2.4: "we place
a fiduciary marker (AprilTag) at a known position relative to the drum center").

OpenCV's ArUco module detects the tag (its ``DICT_APRILTAG_36h11`` dictionary, the AprilTag
library's own corner refinement), and ``solvePnP`` with the tag's known side gives its pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform, RotationMatrix

from systems.camera import CameraIntrinsics
from systems.inspection.projection import camera_matrix

DICTIONARIES = {
    "tag36h11": cv2.aruco.DICT_APRILTAG_36h11,
    "tag25h9": cv2.aruco.DICT_APRILTAG_25h9,
    "tag16h5": cv2.aruco.DICT_APRILTAG_16h5,
}


@dataclass(frozen=True)
class TagParams:
    """The washer's fiducial (``models/washer/washer.sdf``: tag36h11 id 0, black square
    0.1 m)."""

    family: str = "tag36h11"  # AprilTag family (Wang and Olson 2016)
    tag_id: int = 0
    size_m: float = 0.10  # side of the tag's black square (not the white quiet zone)
    max_reprojection_error_px: float = 2.0  # a pose fitting worse is not trusted (ours)

    def __post_init__(self) -> None:
        if self.family not in DICTIONARIES:
            raise ValueError(f"family must be one of {sorted(DICTIONARIES)}, got "
                             f"{self.family!r}")
        if not (np.isfinite(self.size_m) and self.size_m > 0):
            raise ValueError(f"size_m must be positive, got {self.size_m!r}")
        if self.tag_id < 0:
            raise ValueError(f"tag_id must be >= 0, got {self.tag_id!r}")


def tag_object_points(size_m: float) -> NDArray[np.float64]:
    """The tag's 4 corners in its own frame (x right, y up, z out), in OpenCV's order."""
    h = size_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def detect_tags(grey: NDArray[np.uint8], family: str = "tag36h11"
                ) -> list[tuple[int, NDArray[np.float64]]]:
    """Every tag of ``family`` in a grey image: ``[(id, corners 4 × 2 (col, row))]``."""
    detector_params = cv2.aruco.DetectorParameters()
    # The AprilTag library's edge-fitting refinement: ~1 mm on the washer tag at 1.2 m, where
    # the default (none) and sub-pixel corner search are off by 1-2 cm.
    detector_params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(DICTIONARIES[family]),
                                       detector_params)
    corners, ids, _ = detector.detectMarkers(grey)
    if ids is None:
        return []
    return [(int(i), np.asarray(c, dtype=float).reshape(4, 2))
            for i, c in zip(ids.ravel(), corners, strict=True)]


def estimate_tag_pose(corners_px, intrinsics: CameraIntrinsics, size_m: float,
                      dist_coeffs=None) -> tuple[RigidTransform, float]:
    """X_CT of a square tag with image corners ``corners_px`` (4 × 2, (col, row), OpenCV's
    order) and side ``size_m``; and the RMS reprojection error in pixels."""
    obj = tag_object_points(size_m)
    img = np.asarray(corners_px, dtype=float).reshape(4, 2)
    K = camera_matrix(intrinsics)
    dist = np.zeros(5) if dist_coeffs is None else np.asarray(dist_coeffs, dtype=float)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        raise RuntimeError("solvePnP failed on the tag corners")
    R, _ = cv2.Rodrigues(rvec)
    projected, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
    err = float(np.sqrt(np.mean(np.sum((projected.reshape(4, 2) - img) ** 2, axis=1))))
    return RigidTransform(RotationMatrix(R), tvec.ravel()), err

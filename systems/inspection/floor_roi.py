"""The floor area the floor inspection looks at (``washing_machine_loading_mgac.md`` §2.3).

§2.3 compares the whole image with the empty-floor reference. The station's floor camera
also sees the washer's front face and, through the door, a sliver of the drum; a garment
hanging over the door's rim or lying in the drum would then count as "fallen". So the
inspection is restricted to the pixels that see a known area of the floor: a polygon on the
floor plane (by default the strip in front of the washer, from its ``drum_opening_center``
frame), projected into the image with the camera's pose. What stands on that area is in
front of it from the camera's side only if it is on the floor, so the mask needs no depth —
except for what stands out from the washer's face above the floor: a garment hanging over the
rim bulges out from the face by a few centimetres, and from the camera it covers floor points
up to that far in front of the face. So the default strip starts 10 cm in front of the face.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform

from systems.camera import CameraIntrinsics
from systems.inspection.projection import project


def floor_in_front_of_washer(X_WO: RigidTransform, ahead_m: Sequence[float] = (0.10, 0.40),
                             half_width_m: float = 0.35, floor_z_m: float = 0.0
                             ) -> NDArray[np.float64]:
    """(4, 3) corners, in order, of the floor strip in front of the washer's front face:
    from ``ahead_m[0]`` to ``ahead_m[1]`` in front of it along the drum axis (+x of the
    opening frame O, made horizontal) and ``half_width_m`` to either side, at ``floor_z_m``.

    Raises:
        ValueError: a non-horizontal axis, an empty range or a non-positive half-width.
    """
    if not isinstance(X_WO, RigidTransform):
        raise ValueError(f"X_WO must be a RigidTransform, got {type(X_WO).__name__}")
    near, far = (float(a) for a in ahead_m)
    if not (np.isfinite(near) and np.isfinite(far) and far > near):
        raise ValueError(f"ahead_m must be (near, far) with far > near, got {ahead_m!r}")
    if not (np.isfinite(half_width_m) and half_width_m > 0):
        raise ValueError(f"half_width_m must be positive, got {half_width_m!r}")
    axis = X_WO.rotation().matrix()[:, 0].copy()
    axis[2] = 0.0
    if np.linalg.norm(axis) < 1e-6:
        raise ValueError("the drum axis is vertical: no 'in front of the washer' on the floor")
    axis /= np.linalg.norm(axis)
    side = np.array([-axis[1], axis[0], 0.0])
    origin = X_WO.translation().copy()
    origin[2] = floor_z_m
    return np.array([origin + a * axis + s * half_width_m * side
                     for a, s in ((near, -1), (far, -1), (far, 1), (near, 1))])


def floor_roi(intrinsics: CameraIntrinsics, X_WC: RigidTransform, corners_W
              ) -> NDArray[np.bool_]:
    """H × W mask of the pixels that see the floor polygon ``corners_W`` (K × 3 world points
    in order around it, K ≥ 3), for ``FloorInspector(roi=...)`` / ``inspect_floor(roi=...)``.

    Raises:
        ValueError: fewer than 3 corners, or a corner behind the camera.
    """
    if not isinstance(X_WC, RigidTransform):
        raise ValueError(f"X_WC must be a RigidTransform, got {type(X_WC).__name__}")
    p_W = np.asarray(corners_W, dtype=float)
    if p_W.ndim != 2 or p_W.shape[1] != 3 or len(p_W) < 3 or not np.isfinite(p_W).all():
        raise ValueError(f"corners_W must be K × 3 finite points, K >= 3, got shape "
                         f"{p_W.shape}")
    p_C = X_WC.inverse().multiply(p_W.T).T
    if np.any(p_C[:, 2] <= 1e-6):
        raise ValueError("a floor-area corner is behind the camera: the area must lie in "
                         "front of it")
    rc = project(intrinsics, p_C)
    mask = np.zeros((intrinsics.height, intrinsics.width), np.uint8)
    cv2.fillPoly(mask, [np.round(rc[:, ::-1]).astype(np.int32)], 1)
    return mask.astype(bool)

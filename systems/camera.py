"""Pinhole camera intrinsics shared by every perception method."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels, Drake's ``CameraInfo`` convention: pixel (u, v) =
    (column, row) of a camera-frame point (x, y, z) is u = fx x / z + cx, v = fy y / z + cy.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value <= 0:
                raise ValueError(f"{name} must be a positive integer pixel count, got {value!r}")
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite focal length in pixels, "
                                 f"got {value!r}")
        for name in ("cx", "cy"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")

    @classmethod
    def from_camera_info(cls, info) -> CameraIntrinsics:
        """From a ``pydrake.systems.sensors.CameraInfo`` (duck-typed)."""
        return cls(int(info.width()), int(info.height()), float(info.focal_x()),
                   float(info.focal_y()), float(info.center_x()), float(info.center_y()))

    @classmethod
    def from_fov(cls, width: int, height: int, fov_x_deg: float, fov_y_deg: float
                 ) -> CameraIntrinsics:
        """Centred pinhole with the given full fields of view (Drake's ``FovDegrees``)."""
        fx = width / 2.0 / math.tan(math.radians(fov_x_deg) / 2.0)
        fy = height / 2.0 / math.tan(math.radians(fov_y_deg) / 2.0)
        return cls(width, height, fx, fy, width / 2.0 - 0.5, height / 2.0 - 0.5)

    def to_open3d(self):
        """The same intrinsics as an ``open3d.camera.PinholeCameraIntrinsic``."""
        import open3d as o3d

        return o3d.camera.PinholeCameraIntrinsic(self.width, self.height, self.fx, self.fy,
                                                 self.cx, self.cy)

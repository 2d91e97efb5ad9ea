"""World points of a plan back in a camera's image: pixels ``[row, col]`` of the input grid."""

from __future__ import annotations

import numpy as np

from systems.camera import CameraIntrinsics
from systems.grasp.cloud import as_transform
from systems.inspection.projection import project


def to_image_px(points_W, X_WC, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Continuous pixels (K, 2) ``[row, col]`` where the camera (pose ``X_WC``, a
    ``RigidTransform`` or 4 × 4 matrix) sees the world points (K, 3) (pinhole model; pixel
    centres at integers); NaN rows for non-finite points or points behind the camera. A
    point may project outside the image (e.g. a place point beyond its border)."""
    p = np.atleast_2d(np.asarray(points_W, dtype=np.float64))
    if p.shape[-1] != 3:
        raise ValueError(f"points_W must have shape (K, 3), got {p.shape}")
    X = as_transform(X_WC)
    p_C = (p - X[:3, 3]) @ X[:3, :3]
    out = np.full((len(p), 2), np.nan)
    ok = np.all(np.isfinite(p_C), axis=1) & (p_C[:, 2] > 1e-9)
    if ok.any():
        out[ok] = project(intrinsics, p_C[ok])
    return out

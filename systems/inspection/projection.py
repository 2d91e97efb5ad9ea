"""Image checks and pinhole geometry shared by the inspectors: projecting points, casting a
pixel's ray onto a plane (a 2D camera measures no depth, so 3D comes from a known plane), and
the homography from a plane to the image."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform

from systems.camera import CameraIntrinsics


def as_rgb(image, name: str = "image", intrinsics: CameraIntrinsics | None = None
           ) -> NDArray[np.uint8]:
    """``image`` (H × W × 3 RGB or H × W × 4 RGBA, uint8) as a contiguous H × W × 3 array.

    Raises:
        ValueError: another shape or dtype, or a size other than the intrinsics'.
    """
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"{name} must be H×W×3 (RGB) or H×W×4 (RGBA), got shape {a.shape}")
    if a.dtype != np.uint8:
        raise ValueError(f"{name} must be uint8, got {a.dtype}")
    if a.shape[0] < 8 or a.shape[1] < 8:
        raise ValueError(f"{name} is too small: {a.shape[0]}×{a.shape[1]}")
    if intrinsics is not None and (a.shape[0], a.shape[1]) != (intrinsics.height,
                                                                intrinsics.width):
        raise ValueError(f"{name} is {a.shape[0]}×{a.shape[1]} but the camera is "
                         f"{intrinsics.height}×{intrinsics.width}")
    return np.ascontiguousarray(a[:, :, :3])


def camera_matrix(k: CameraIntrinsics) -> NDArray[np.float64]:
    """The 3 × 3 pinhole matrix K."""
    return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])


def project(k: CameraIntrinsics, p_C) -> NDArray[np.float64]:
    """Pixels ``(row, col)`` (N × 2) of camera-frame points ``p_C`` (N × 3, z > 0)."""
    p = np.atleast_2d(np.asarray(p_C, dtype=float))
    return np.column_stack([k.fy * p[:, 1] / p[:, 2] + k.cy, k.fx * p[:, 0] / p[:, 2] + k.cx])


def pixel_rays_C(k: CameraIntrinsics, rc) -> NDArray[np.float64]:
    """Camera-frame ray directions (N × 3, z = 1) through pixels ``rc`` (N × 2, row, col)."""
    rc = np.atleast_2d(np.asarray(rc, dtype=float))
    return np.column_stack([(rc[:, 1] - k.cx) / k.fx, (rc[:, 0] - k.cy) / k.fy,
                            np.ones(len(rc))])


def intersect_pixels_with_plane(
    k: CameraIntrinsics, X_WC: RigidTransform, rc, p_W_plane, n_W_plane
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """World points where the rays of pixels ``rc`` (N × 2) meet the plane through
    ``p_W_plane`` with normal ``n_W_plane``; and which of them lie in front of the camera
    (rays parallel to the plane or meeting it behind the camera are ``False``, their point
    NaN)."""
    R = X_WC.rotation().matrix()
    o = X_WC.translation()
    d_W = pixel_rays_C(k, rc) @ R.T
    n = np.asarray(n_W_plane, dtype=float)
    n = n / np.linalg.norm(n)
    denom = d_W @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        s = ((np.asarray(p_W_plane, dtype=float) - o) @ n) / denom
    ok = np.isfinite(s) & (s > 1e-9) & (np.abs(denom) > 1e-12)
    p = o + s[:, None] * d_W
    p[~ok] = np.nan
    return p, ok


def plane_homography(k: CameraIntrinsics, X_CP: RigidTransform, px_per_m: float,
                     center_px: tuple[float, float]) -> NDArray[np.float64]:
    """The homography H (3 × 3) from a face-on image of the y-z plane of frame P to the camera
    image: rectified pixel ``(col, row, 1)`` ↦ camera pixel ``(col, row, 1)`` (up to scale).

    The rectified image has ``px_per_m`` pixels per metre, P's origin at ``center_px`` =
    (col, row), +y of P to the right and +z of P up (so rows run along −z). Use it with
    ``cv2.warpPerspective(..., flags=cv2.WARP_INVERSE_MAP)``.
    """
    R = X_CP.rotation().matrix()
    t = X_CP.translation()
    c0, r0 = center_px
    A = np.array([[1.0 / px_per_m, 0.0, -c0 / px_per_m],
                  [0.0, -1.0 / px_per_m, r0 / px_per_m],
                  [0.0, 0.0, 1.0]])  # rectified (col, row, 1) -> (y, z, 1) on the plane
    M = np.column_stack([R[:, 1], R[:, 2], t])  # (y, z, 1) -> point in C
    return camera_matrix(k) @ M @ A


def bounding_box_px(k: CameraIntrinsics, X_WC: RigidTransform, p_W
                    ) -> tuple[int, int, int, int] | None:
    """The image rectangle ``(row0, row1, col0, col1)`` (half-open, clipped to the image)
    that holds the projections of world points ``p_W`` (N × 3), e.g. a box's corners; None
    when a point is behind the camera or the rectangle misses the image.

    Raises:
        ValueError: ``p_W`` is not a non-empty N × 3 array of finite points.
    """
    p = np.asarray(p_W, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.isfinite(p).all():
        raise ValueError(f"p_W must be N × 3 finite points (N ≥ 1), got shape {p.shape}")
    p_C = X_WC.inverse().multiply(p.T).T
    if (p_C[:, 2] <= 1e-9).any():
        return None
    rc = project(k, p_C)
    r0, c0 = np.maximum(np.floor(rc.min(axis=0)).astype(int), 0)
    r1 = min(int(np.ceil(rc[:, 0].max())) + 1, k.height)
    c1 = min(int(np.ceil(rc[:, 1].max())) + 1, k.width)
    if r0 >= r1 or c0 >= c1:
        return None
    return int(r0), r1, int(c0), c1

"""The third layer, §II-D: inside the best window, the point of highest "wrinkledness" (the
entropy of the surface normals' orientation, eq. 5–7), reusing the grasp selector's layer
:mod:`systems.grasp.wrinkledness`.

The map is computed on a crop of the depth image around the window, with a margin of the
entropy window and the normal window so that every value inside the window equals the whole
image's. Fig. 2 (e) starts from the window's centre (the black cross); with no wrinkledness
in the window (no depth there) the centre is the grasp point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from systems.camera import CameraIntrinsics
from systems.collar.boxes import Box, box_center
from systems.grasp.cloud import as_transform, depth_to_points
from systems.grasp.wrinkledness import (
    WrinklednessParams,
    highest_wrinkledness_point,
    wrinkledness_map,
)


@dataclass(frozen=True, eq=False)
class CollarGraspPoint:
    """``pixel_rc`` [row, col] in the image; ``wrinkledness`` [nats] there (NaN when the
    window had none and the centre was taken); ``p_C`` [m] in the camera frame (with
    intrinsics and depth there) and ``p_W`` [m] in the world (with X_WC too), else None."""

    pixel_rc: tuple[int, int]
    wrinkledness: float
    p_C: NDArray[np.float64] | None
    p_W: NDArray[np.float64] | None


def nominal_intrinsics(image_hw: tuple[int, int], focal_px: float) -> CameraIntrinsics:
    """A centred pinhole of focal length ``focal_px`` for an image of ``image_hw``: the
    wrinkledness's normals when the caller gives no intrinsics."""
    H, W = image_hw
    return CameraIntrinsics(int(W), int(H), float(focal_px), float(focal_px),
                            W / 2.0 - 0.5, H / 2.0 - 0.5)


def collar_grasp_point(depth: NDArray[np.float64], box: Box, *,
                       intrinsics: CameraIntrinsics | None = None, X_WC: object | None = None,
                       params: WrinklednessParams | None = None, focal_px: float = 525.0,
                       mask: NDArray[np.bool_] | None = None) -> CollarGraspPoint:
    """The most wrinkled pixel of ``box`` (§II-D) in a depth image [m] (NaN = no return).

    ``intrinsics`` default: :func:`nominal_intrinsics` with ``focal_px`` (then no p_C/p_W).

    Raises:
        ValueError: intrinsics of another image size; a malformed X_WC.
    """
    params = params or WrinklednessParams()
    H, W = depth.shape
    if intrinsics is not None and (intrinsics.height, intrinsics.width) != (H, W):
        raise ValueError(f"intrinsics are {intrinsics.height}×{intrinsics.width}, the depth "
                         f"image {H}×{W}")
    X = as_transform(X_WC) if X_WC is not None else None
    K = intrinsics or nominal_intrinsics((H, W), focal_px)
    r0, r1, c0, c1 = box
    margin = params.window_px // 2 + params.normal_window_px // 2 + 1
    R0, R1 = max(0, r0 - margin), min(H, r1 + margin)
    C0, C1 = max(0, c0 - margin), min(W, c1 + margin)
    crop = depth[R0:R1, C0:C1]
    K_crop = CameraIntrinsics(C1 - C0, R1 - R0, K.fx, K.fy, K.cx - C0, K.cy - R0)
    m = None if mask is None else mask[R0:R1, C0:C1]
    wmap = wrinkledness_map(crop, K_crop, params, m)
    peak = highest_wrinkledness_point(wmap, (r0 - R0, r1 - R0, c0 - C0, c1 - C0))
    if peak is None:
        rc = box_center(box)
        row, col, value = math.floor(rc[0] + 0.5), math.floor(rc[1] + 0.5), float("nan")
    else:
        row, col, value = peak.row + R0, peak.col + C0, peak.value
    p_C = p_W = None
    if intrinsics is not None and np.isfinite(depth[row, col]):
        p_C = depth_to_points(crop, K_crop)[row - R0, col - C0].copy()
        if X is not None:
            p_W = X[:3, :3] @ p_C + X[:3, 3]
    return CollarGraspPoint((row, col), value, p_C, p_W)

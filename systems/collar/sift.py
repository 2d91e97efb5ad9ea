"""Dense SIFT, the appearance feature of §II-A: at every grid point, 4 × 4 sub-regions × 8
gradient orientations (magnitude-weighted, Gaussian-weighted about the centre, trilinear
interpolation), concatenated into 128-d, normalised, thresholded at 0.2 and re-normalised
(Lowe's descriptor, which is what OpenCV's ``SIFT.compute`` builds).

The points come from the grid, not from a detector, and are upright (angle 0) at one scale.
OpenCV's descriptor window is 4 cells of ``3 · size / 2`` pixels, so a keypoint of
``size = patch_px / 6`` covers ``patch_px`` (32 px: cells of 8 px).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from systems.collar.grid import DenseGrid
from systems.collar.params import SIFT_DIM, FeatureParams

# OpenCV scales the unit descriptor by 512 before rounding; undo it for unit-norm vectors.
_OPENCV_SIFT_SCALE = 512.0


def dense_sift(rgb: NDArray[np.uint8], grid: DenseGrid,
               params: FeatureParams) -> NDArray[np.float32]:
    """(N, 128) SIFT descriptors (unit L2 norm, or 0 where the patch has no gradient) of the
    grid points, row-major, from the image's grey levels."""
    if grid.size == 0:
        return np.zeros((0, SIFT_DIM), np.float32)
    grey = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
    size = params.patch_px / 6.0
    pts = grid.points_rc()
    keypoints = [cv2.KeyPoint(float(c), float(r), size, 0.0) for r, c in pts]
    sift = cv2.SIFT_create()
    out_kp, desc = sift.compute(grey, keypoints)
    if desc is None or len(out_kp) != len(keypoints):
        raise RuntimeError(f"OpenCV SIFT returned {0 if desc is None else len(desc)} "
                           f"descriptors for {len(keypoints)} grid points")
    return (desc / _OPENCV_SIFT_SCALE).astype(np.float32)

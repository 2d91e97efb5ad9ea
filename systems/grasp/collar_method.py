"""``method="collar"``: Ramisa et al. 2012 whole (``../shared/papers/
ramisa2012_collar_bof_wrinkledness.md``) as a grasp selector — the collar detector's
detections (§II-A–C, :mod:`systems.collar`) and, in each, the most wrinkled point (§II-D) as
grasp candidates in the world frame, ranked by the detector's score.

The detector needs a model trained on annotated images (``laundry train collars``); it is
passed in (``systems.collar.CollarDetector``), so that this module only turns detections into
:class:`~systems.grasp.types.GraspCandidate`\\ s.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from systems.grasp.cloud import CameraIntrinsics, as_transform, up_in_frame
from systems.grasp.types import (
    COLLAR_METHOD,
    STATUS_EMPTY_INPUT,
    STATUS_NO_COLLAR,
    STATUS_OK,
    GraspCandidate,
    GraspMaps,
    GraspResult,
    grasp_rotation,
)

if TYPE_CHECKING:
    from systems.collar import CollarDetector, Detection

METHOD = COLLAR_METHOD


def _maps(score: NDArray[np.float32], boxes: list[tuple[int, int, int, int]]) -> GraspMaps:
    """The probability map as the score; the detection boxes as mask and labels (box k has
    label k + 1; a better box is drawn over a worse one)."""
    H, W = score.shape
    mask = np.zeros((H, W), bool)
    labels = np.zeros((H, W), np.int16)
    for k in range(len(boxes) - 1, -1, -1):
        r0, r1, c0, c1 = boxes[k]
        mask[r0:r1, c0:c1] = True
        labels[r0:r1, c0:c1] = k + 1
    return GraspMaps(score, np.zeros((H, W), bool), mask, labels)


def detection_candidates(detections: Sequence[Detection], X_WC: object | None = None
                         ) -> list[tuple[Detection, GraspCandidate]]:
    """(detection, candidate) for every detection with a 3-D grasp point (in order): the
    point put in the world with ``X_WC`` (identity: the camera frame), the approach along
    −up, x along the window's longer side (see :func:`select_grasps_collar`)."""
    X = as_transform(X_WC)
    up = up_in_frame(X)
    out = []
    for d in detections:
        if d.grasp.p_C is None:
            continue
        r0, r1, c0, c1 = d.box
        along = np.array([1.0, 0.0, 0.0]) if c1 - c0 >= r1 - r0 else np.array([0.0, 1.0, 0.0])
        if abs(along @ up) > 0.9:  # the window's run points along the vertical
            along = np.roll(along, 1)
        R = X[:3, :3] @ grasp_rotation(along, up)
        p = X[:3, :3] @ d.grasp.p_C + X[:3, 3]
        out.append((d, GraspCandidate(p, R, d.score, METHOD, tuple(d.grasp_px))))
    return out


def select_grasps_collar(
    detector: CollarDetector,
    rgb: ArrayLike,
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    *,
    X_WC: object | None = None,
    mask: NDArray[np.bool_] | None = None,
    refine: bool | None = None,
) -> GraspResult:
    """Grasp candidates at the collar detections' grasp points, best detection first.

    Each candidate is the §II-D point of one detection (the most wrinkled pixel of its
    window), back-projected with its depth and put in the world with ``X_WC``; the approach
    is vertical (z = −up, as the other methods' candidates), x along the window's longer
    side (the collar's run). ``score`` is the detection's: the χ² SVM's f(x) (§II-C), or the
    logistic probability (eq. 1) with the refinement off. ``pixel_rc`` is the grasp pixel.
    Detections whose grasp pixel has no depth give no candidate.

    The maps: ``score`` the first layer's probability map at image resolution (Fig. 3, NaN
    where no window is centred), ``mask`` the detection windows, ``labels`` window k + 1.

    ``mask`` is the cloth mask the paper assumes (§II). A model trained with cloth masks
    (``laundry train collars --cloth-mask``) needs one; without ``mask`` it is segmented
    here from the image and depth (``systems.collar.cloth_mask.segment_cloth``: the table
    plane and a colour threshold), which needs ``X_WC`` (up).

    Empty (``no_collar``) when the detector returns no window (nothing scoreable, or every
    peak below ``DetectionParams.min_probability``), none of its windows has depth at its
    grasp point, or the segmentation finds no cloth (its reason is given); ``empty_input``
    when the depth image has no valid pixel.

    Raises:
        ValueError: malformed inputs (named).
    """
    t0 = time.perf_counter()
    rgb = np.asarray(rgb)
    z = np.asarray(depth, dtype=np.float64)
    if z.ndim == 3 and z.shape[2] == 1:
        z = z[:, :, 0]
    if z.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth has shape {z.shape}, the intrinsics "
                         f"{intrinsics.height}×{intrinsics.width}")
    X = as_transform(X_WC)
    H, W = z.shape
    valid = np.isfinite(z) & (z > 0)
    if not valid.any():
        maps = _maps(np.full((H, W), np.nan, np.float32), [])
        return GraspResult.empty(METHOD, STATUS_EMPTY_INPUT, "no valid depth", maps,
                                 {"total": time.perf_counter() - t0})
    segmentation_s = 0.0
    if mask is None:
        from systems.collar.cloth_mask import mask_the_model_needs

        t1 = time.perf_counter()
        cloth = mask_the_model_needs(detector.model.info, rgb, z, intrinsics, X)
        segmentation_s = time.perf_counter() - t1
        if cloth is not None and cloth.empty:
            maps = _maps(np.full((H, W), np.nan, np.float32), [])
            return GraspResult.empty(METHOD, STATUS_NO_COLLAR, f"no collar: {cloth.reason}",
                                     maps, {"segmentation": segmentation_s,
                                            "total": time.perf_counter() - t0})
        mask = None if cloth is None else cloth.mask
    result = detector.detect_with_maps(rgb, z, mask=mask, intrinsics=intrinsics, X_WC=X,
                                       refine=refine)
    timings = {**result.timings_s, "segmentation": segmentation_s,
               "total": time.perf_counter() - t0}
    detections = result.detections
    maps = _maps(result.probability_map_px(), [d.box for d in detections])
    if not detections:
        return GraspResult.empty(METHOD, STATUS_NO_COLLAR,
                                 "no collar: the detector scored no window above "
                                 f"p = {detector.model.params.detection.min_probability:g}",
                                 maps, timings)
    candidates = [c for _, c in detection_candidates(detections, X)]
    if not candidates:
        return GraspResult.empty(METHOD, STATUS_NO_COLLAR,
                                 f"no collar with depth: {len(detections)} detection(s), none "
                                 "with a depth return at its grasp point", maps, timings)
    return GraspResult(tuple(candidates), METHOD, STATUS_OK, "", maps, timings)

"""The collar detector at run time, Ramisa et al. 2012's three layers (Fig. 2):

1. §II-B: sliding windows of the training shapes over the image, scored by the logistic
   regression (eq. 1) on their BoF histograms → probability map → local peaks;
2. §II-C: about each peak, windows of every shape and offset re-scored by the χ² SVM
   (eq. 4); the best per peak is a detection (its score: the SVM's f(x));
3. §II-D: in each detection's window, the most wrinkled point is the grasp point.

``CollarDetector(model).detect(rgb, depth)`` returns the detections best first; an empty
list when nothing can be scored (an image smaller than a patch or every window, no valid
feature at all, a cloth mask that leaves no window).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from systems.camera import CameraIntrinsics
from systems.collar.boxes import Box
from systems.collar.features import (
    Descriptors,
    ImageWords,
    compute_descriptors,
    image_words,
    reuse_descriptors,
)
from systems.collar.grasp_point import CollarGraspPoint, collar_grasp_point
from systems.collar.grid import DenseGrid
from systems.collar.inputs import check_depth, check_mask, check_rgb
from systems.collar.model import CollarModel, load_model
from systems.collar.params import DetectionParams
from systems.collar.windows import (
    local_peaks,
    non_max_suppression,
    probability_map,
    refinement_windows,
    sliding_windows,
)
from systems.grasp.cloud import as_transform


@dataclass(frozen=True, eq=False)
class Detection:
    """One detected collar: ``box`` (row0, row1, col0, col1) px; ``score`` the χ² SVM's
    f(x) (the logistic probability when refinement is off), the ranking key; ``probability``
    the logistic p(collar | box) (eq. 1); ``peak_rc`` the probability-map peak it came from;
    ``grasp`` the §II-D grasp point; ``refined`` whether the SVM chose the box."""

    box: Box
    score: float
    probability: float
    peak_rc: tuple[int, int]
    grasp: CollarGraspPoint
    refined: bool

    @property
    def grasp_px(self) -> tuple[int, int]:
        """[row, col] of the grasp point."""
        return self.grasp.pixel_rc

    @property
    def grasp_W(self) -> NDArray[np.float64] | None:
        """The grasp point in the world frame [m] (None without intrinsics, X_WC or depth)."""
        return self.grasp.p_W

    def as_dict(self) -> dict:
        """JSON-able record: ``box_px``, ``score``, ``probability``, ``peak_px``,
        ``grasp_px``, ``wrinkledness``, ``grasp_C_m``, ``grasp_W_m``, ``refined``."""
        g = self.grasp
        return {
            "box_px": list(self.box),
            "score": self.score,
            "probability": self.probability,
            "peak_px": list(self.peak_rc),
            "grasp_px": list(g.pixel_rc),
            "wrinkledness": None if not np.isfinite(g.wrinkledness) else g.wrinkledness,
            "grasp_C_m": None if g.p_C is None else [float(v) for v in g.p_C],
            "grasp_W_m": None if g.p_W is None else [float(v) for v in g.p_W],
            "refined": self.refined,
        }


@dataclass(frozen=True, eq=False)
class DetectionResult:
    """Detections best first, with the first layer's ``probability_map`` on the feature
    ``grid`` (NaN where no window is centred) and ``timings_s`` per stage."""

    detections: tuple[Detection, ...]
    probability_map: NDArray[np.float64]
    grid: DenseGrid
    timings_s: dict[str, float] = field(default_factory=dict)

    def probability_map_px(self) -> NDArray[np.float32]:
        """The probability map at the image's resolution (bilinear between grid points, NaN
        outside them), for pictures like the paper's Fig. 3."""
        H, W = self.grid.image_hw
        out = np.full((H, W), np.nan, np.float32)
        gh, gw = self.grid.shape
        if gh == 0 or gw == 0:
            return out
        r0, r1 = int(self.grid.rows[0]), int(self.grid.rows[-1]) + 1
        c0, c1 = int(self.grid.cols[0]), int(self.grid.cols[-1]) + 1
        pm = np.nan_to_num(self.probability_map, nan=0.0).astype(np.float32)
        out[r0:r1, c0:c1] = cv2.resize(pm, (c1 - c0, r1 - r0), interpolation=cv2.INTER_LINEAR)
        return out


def _empty(grid: DenseGrid, t0: float) -> DetectionResult:
    return DetectionResult((), np.full(grid.shape, np.nan), grid,
                           {"total_s": time.perf_counter() - t0})


@dataclass(frozen=True, eq=False)
class CollarDetector:
    """Applies a trained :class:`~systems.collar.model.CollarModel`."""

    model: CollarModel

    @classmethod
    def load(cls, path: str | Path) -> CollarDetector:
        """A detector from a model file (:func:`~systems.collar.model.load_model`)."""
        return cls(load_model(path))

    def detect(self, rgb: ArrayLike, depth: ArrayLike, *, mask: ArrayLike | None = None,
               intrinsics: CameraIntrinsics | None = None, X_WC: object | None = None,
               refine: bool | None = None) -> list[Detection]:
        """Collars in an RGB-D image, best first (see :meth:`detect_with_maps`)."""
        return list(self.detect_with_maps(rgb, depth, mask=mask, intrinsics=intrinsics,
                                          X_WC=X_WC, refine=refine).detections)

    def detect_with_maps(self, rgb: ArrayLike, depth: ArrayLike, *,
                         mask: ArrayLike | None = None,
                         intrinsics: CameraIntrinsics | None = None, X_WC: object | None = None,
                         refine: bool | None = None,
                         descriptors: Descriptors | None = None) -> DetectionResult:
        """The three layers on one image.

        Args:
            rgb: (H, W, 3) uint8.
            depth: (H, W) float [m], NaN (or ≤ 0) where there is no return.
            mask: optional (H, W) cloth mask: only grid points on it give words, and windows
                are centred on it (the paper assumes the cloth segmented, §II).
            intrinsics, X_WC: the camera's, for the grasp point in the camera and world
                frames (pixels only without them).
            refine: override ``model.params.detection.refine`` (False = Fig. 4d's "no χ²").
            descriptors: optional precomputed descriptors of this image (with the model's
                feature parameters and ``mask``), e.g. cached across models.

        Raises:
            ValueError: malformed inputs, naming the argument.
        """
        t0 = time.perf_counter()
        rgb = check_rgb(rgb, "rgb")
        hw = rgb.shape[:2]
        depth = check_depth(depth, hw, "depth")
        mask = check_mask(mask, hw, "mask")
        if intrinsics is not None and (intrinsics.height, intrinsics.width) != hw:
            raise ValueError(f"intrinsics are {intrinsics.height}×{intrinsics.width}, the rgb "
                             f"image {hw[0]}×{hw[1]}")
        if X_WC is not None:
            as_transform(X_WC, "X_WC")
        model = self.model
        dp = model.params.detection if refine is None else replace(model.params.detection,
                                                                   refine=bool(refine))
        timings: dict[str, float] = {}

        if descriptors is None:
            descs = compute_descriptors(rgb, depth, model.params.features, model.kinds, mask)
        else:
            descs = reuse_descriptors(descriptors, hw, model.params.features, model.kinds)
        words = image_words(descs, model.vocabularies)
        grid = words.grid
        timings["features_s"] = time.perf_counter() - t0
        if grid.size == 0:
            return _empty(grid, t0)

        t1 = time.perf_counter()
        boxes, centre, _ = sliding_windows(grid, model.window_shapes, dp.window_stride_cells,
                                           mask)
        X, total = words.box_vectors(boxes)
        scored = total > 0
        boxes, centre, X = boxes[scored], centre[scored], X[scored]
        if len(boxes) == 0:
            return _empty(grid, t0)
        prob = model.logistic.probability(X)
        pmap = probability_map(grid, centre, prob)
        peaks = local_peaks(pmap, grid, min_distance_px=dp.peak_min_distance_px,
                            max_peaks=dp.max_peaks, min_value=dp.min_probability)
        timings["windows_s"] = time.perf_counter() - t1

        t1 = time.perf_counter()
        found = [self._best_window(words, grid, (int(i), int(j)), dp, hw) for i, j in peaks]
        found = [f for f in found if f is not None]
        if found:
            keep = non_max_suppression([f[0] for f in found], [f[1] for f in found],
                                       dp.nms_jaccard)
            found = [found[k] for k in keep]
        timings["refine_s"] = time.perf_counter() - t1

        t1 = time.perf_counter()
        detections = []
        for box, score, p, peak_rc, refined in found:
            grasp = collar_grasp_point(depth, box, intrinsics=intrinsics, X_WC=X_WC,
                                       params=dp.wrinkledness,
                                       focal_px=model.params.features.focal_px, mask=mask)
            detections.append(Detection(box, score, p, peak_rc, grasp, refined))
        timings["grasp_s"] = time.perf_counter() - t1
        timings["total_s"] = time.perf_counter() - t0
        return DetectionResult(tuple(detections), pmap, grid, timings)

    def _best_window(self, words: ImageWords, grid: DenseGrid, peak: tuple[int, int],
                     dp: DetectionParams, hw: tuple[int, int]
                     ) -> tuple[Box, float, float, tuple[int, int], bool] | None:
        """(box, score, probability, peak_rc, refined) of one peak, or None if no window
        about it holds a word. Refined: the χ² SVM's best of the windows of every shape and
        offset about the peak; else the logistic regression's best of the windows of every
        shape centred on it."""
        model = self.model
        peak_rc = (int(grid.rows[peak[0]]), int(grid.cols[peak[1]]))
        steps = dp.refine_offset_steps if dp.refine else 0
        cand = refinement_windows(peak_rc, model.window_shapes, dp.refine_offset_fraction,
                                  steps, hw)
        if len(cand) == 0:
            return None
        Xc, total = words.box_vectors(cand)
        ok = total > 0
        if not ok.any():
            return None
        cand, Xc = cand[ok], Xc[ok]
        prob = model.logistic.probability(Xc)
        score = model.svm.decision(Xc) if dp.refine else prob
        k = int(np.argmax(score))
        box = tuple(int(v) for v in cand[k])
        return box, float(score[k]), float(prob[k]), peak_rc, dp.refine

"""Training the collar detector (Ramisa et al. 2012, ``../shared/papers/
ramisa2012_collar_bof_wrinkledness.md``): vocabularies by k-means (§II-A), positives = the
annotated boxes and random negatives with Jaccard ≤ 0.5 (§II-B eq. 3), the logistic
regression with C by cross-validation (eq. 1–2) and the χ² SVM (§II-C eq. 4) on their BoF
histograms.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from systems.collar.boxes import as_box_array
from systems.collar.classifiers import train_chi2_svm, train_logistic
from systems.collar.features import (
    Descriptors,
    ImageWords,
    compute_descriptors,
    feature_kinds,
    image_words,
    reuse_descriptors,
)
from systems.collar.inputs import check_depth, check_mask, check_rgb
from systems.collar.model import CollarModel
from systems.collar.params import CollarParams
from systems.collar.sampling import sample_negative_boxes
from systems.collar.vocabulary import learn_vocabulary
from systems.collar.windows import window_shapes

Progress = Callable[[str, int, int], None]  # (stage, done, total)


@dataclass(frozen=True, eq=False)
class CollarSample:
    """One training image: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float [m] (NaN = no
    return), ``boxes`` (n, 4) annotated collars (row0, row1, col0, col1), and an optional
    cloth ``mask`` (H, W) bool (negatives are then sampled on the cloth, §II-B)."""

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float64]
    boxes: NDArray[np.int64]
    mask: NDArray[np.bool_] | None = None


def as_sample(sample: CollarSample | tuple, index: int = 0) -> CollarSample:
    """A checked :class:`CollarSample` from one, or from a tuple (rgb, depth, boxes[, mask]).

    Raises:
        ValueError: malformed parts; the message names ``samples[index]`` and the part.
    """
    where = f"samples[{index}]"
    if isinstance(sample, CollarSample):
        parts: tuple = (sample.rgb, sample.depth, sample.boxes, sample.mask)
    elif isinstance(sample, tuple | list) and len(sample) in (3, 4):
        parts = (*sample, None) if len(sample) == 3 else tuple(sample)
    else:
        raise ValueError(f"{where} must be a CollarSample or (rgb, depth, boxes[, mask])")
    rgb = check_rgb(parts[0], f"{where}.rgb")
    hw = rgb.shape[:2]
    depth = check_depth(parts[1], hw, f"{where}.depth")
    boxes = as_box_array(parts[2], f"{where}.boxes")
    mask = check_mask(parts[3], hw, f"{where}.mask")
    return CollarSample(rgb, depth, boxes, mask)


def _pool(descs: list[Descriptors], kind: str) -> NDArray[np.float32]:
    parts = [d.descriptors[kind][d.valid[kind]] for d in descs]
    return np.concatenate(parts) if parts else np.zeros((0, 1), np.float32)


def train_collar_detector(samples: Iterable[CollarSample | tuple],
                          params: CollarParams | None = None,
                          rng: np.random.Generator | None = None, *,
                          progress: Progress | None = None,
                          descriptors: Sequence[Descriptors] | None = None) -> CollarModel:
    """Trains the two-layer detector of §II-A–C on annotated images.

    Args:
        samples: :class:`CollarSample` s or tuples (rgb, depth, boxes[, mask]).
        params: feature, training and detection parameters (the feature set and vocabulary
            sizes are in ``params.training``).
        rng: randomness of the vocabulary sample, k-means, negatives and CV folds (default
            ``np.random.default_rng(0)``).
        progress: optional callback ``(stage, done, total)`` (stage "features").
        descriptors: optional precomputed descriptors, one per sample
            (:func:`~systems.collar.features.compute_descriptors` with ``params.features``,
            at least the feature set's kinds, and the sample's mask), e.g. cached across
            trainings that share the features; checked against each sample's grid.

    Raises:
        ValueError: malformed samples, no annotated box, too few descriptors for the
            vocabularies, or no negative box fits.
    """
    params = params or CollarParams()
    rng = rng if rng is not None else np.random.default_rng(0)
    tp = params.training
    kinds = feature_kinds(tp.feature_set)
    checked = [as_sample(s, i) for i, s in enumerate(samples)]
    if not checked:
        raise ValueError("samples is empty")
    n_boxes = sum(len(s.boxes) for s in checked)
    if n_boxes == 0:
        raise ValueError("samples hold no annotated collar box")
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    if descriptors is not None and len(descriptors) != len(checked):
        raise ValueError(f"descriptors: {len(descriptors)} for {len(checked)} samples")
    descs = []
    for i, s in enumerate(checked):
        if descriptors is None:
            descs.append(compute_descriptors(s.rgb, s.depth, params.features, kinds, s.mask))
        else:
            descs.append(reuse_descriptors(descriptors[i], s.rgb.shape[:2], params.features,
                                           kinds))
        if progress is not None:
            progress("features", i + 1, len(checked))
    timings["descriptors_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    sizes = {"sift": tp.sift_vocabulary_size, "gdh": tp.gdh_vocabulary_size}
    vocabularies = {}
    for kind in kinds:
        pool = _pool(descs, kind)
        if len(pool) == 0:
            raise ValueError(f"no valid {kind} descriptor in the training images"
                             + (" (is there depth?)" if kind == "gdh" else ""))
        vocabularies[kind] = learn_vocabulary(pool, sizes[kind], rng,
                                              sample_size=tp.vocabulary_sample_size,
                                              n_init=tp.kmeans_n_init)
    words: list[ImageWords] = [image_words(d, vocabularies) for d in descs]
    timings["vocabulary_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    all_boxes = np.concatenate([s.boxes for s in checked])
    shapes = window_shapes(all_boxes, tp.n_window_shapes, rng)
    sizes_hw = np.stack([all_boxes[:, 1] - all_boxes[:, 0], all_boxes[:, 3] - all_boxes[:, 2]],
                        axis=1)
    X_parts, y_parts, g_parts = [], [], []
    dropped_positives = 0
    for i, (s, w) in enumerate(zip(checked, words, strict=True)):
        negs = sample_negative_boxes(s.boxes, s.rgb.shape[:2], sizes_hw, tp.negatives_per_image,
                                     rng, max_jaccard=tp.negative_max_jaccard,
                                     near_fraction=tp.near_negative_fraction, mask=s.mask)
        for boxes, label in ((s.boxes, 1), (negs, 0)):
            if len(boxes) == 0:
                continue
            X, total = w.box_vectors(boxes)
            keep = total > 0
            if label == 1:
                dropped_positives += int((~keep).sum())
            X_parts.append(X[keep])
            y_parts.append(np.full(int(keep.sum()), label))
            g_parts.append(np.full(int(keep.sum()), i))
    X = np.concatenate(X_parts)
    y = np.concatenate(y_parts)
    groups = np.concatenate(g_parts)
    if not (y == 1).any():
        raise ValueError("no annotated box holds a grid point: boxes smaller than the grid "
                         f"step ({params.features.grid_step_px} px) or off the image")
    if not (y == 0).any():
        raise ValueError("no negative box could be sampled (images too small for the boxes?)")
    timings["sampling_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    seed = int(rng.integers(2**31 - 1))
    logistic = train_logistic(X, y, groups, tp.logistic_Cs, folds=tp.cv_folds,
                              balanced=tp.balanced_classes, seed=seed)
    timings["logistic_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    svm = train_chi2_svm(X, y, groups, tp.svm_Cs, folds=tp.cv_folds,
                         balanced=tp.balanced_classes, seed=seed)
    timings["svm_s"] = time.perf_counter() - t0

    info = {
        "images": len(checked),
        "positives": int((y == 1).sum()),
        "negatives": int((y == 0).sum()),
        "positives_without_words": dropped_positives,
        "support_vectors": len(svm.dual_coef),
        "timings": timings,
    }
    return CollarModel(params, vocabularies, shapes, logistic, svm, info)


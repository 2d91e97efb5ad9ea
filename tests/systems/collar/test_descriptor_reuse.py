"""Precomputed descriptors (a benchmark's cache across models) give the same model and the
same detections as computing them, and mismatched ones are refused."""

import numpy as np
import pytest

from systems.collar import (
    CollarDetector,
    CollarParams,
    DetectionParams,
    FeatureParams,
    TrainingParams,
    train_collar_detector,
)
from systems.collar.features import compute_descriptors, reuse_descriptors
from systems.collar.inputs import check_depth
from tests.systems.collar.synthetic import make_set

FEATURES = FeatureParams(grid_step_px=6, patch_px=24)
PARAMS = CollarParams(features=FEATURES,
                      training=TrainingParams(feature_set="sift", sift_vocabulary_size=16,
                                              n_window_shapes=2),
                      detection=DetectionParams(peak_min_distance_px=18))


def _both(rgb, depth):
    return compute_descriptors(rgb, check_depth(depth, rgb.shape[:2]), FEATURES,
                               ("sift", "gdh"))


def test_cached_descriptors_give_the_same_model_and_detections():
    scenes = make_set(11, 6)
    cache = [_both(rgb, depth) for rgb, depth, _ in scenes]  # both kinds, a sift model
    a = train_collar_detector(scenes, PARAMS, np.random.default_rng(0))
    b = train_collar_detector(scenes, PARAMS, np.random.default_rng(0), descriptors=cache)
    assert np.array_equal(a.vocabularies["sift"], b.vocabularies["sift"])
    assert np.array_equal(a.logistic.coef, b.logistic.coef)
    rgb, depth, _ = make_set(12, 1)[0]
    det = CollarDetector(a)
    direct = det.detect(rgb, depth)
    cached = det.detect_with_maps(rgb, depth, descriptors=_both(rgb, depth)).detections
    assert [d.as_dict() for d in direct] == [d.as_dict() for d in cached]


def test_mismatched_descriptors_are_refused():
    rgb, depth, _ = make_set(13, 1)[0]
    d = _both(rgb, depth)
    with pytest.raises(ValueError, match="another grid"):
        reuse_descriptors(d, (rgb.shape[0] + 8, rgb.shape[1]), FEATURES, ("sift",))
    sift_only = compute_descriptors(rgb, check_depth(depth, rgb.shape[:2]), FEATURES,
                                    ("sift",))
    with pytest.raises(ValueError, match="lack the kind"):
        reuse_descriptors(sift_only, rgb.shape[:2], FEATURES, ("sift", "gdh"))
    with pytest.raises(ValueError, match="descriptors: 1 for 2 samples"):
        train_collar_detector(make_set(14, 2), PARAMS, descriptors=[d])

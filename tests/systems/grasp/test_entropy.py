"""The entropy filter (eq. 2), its running-histogram kernel, and the depth map."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.grasp import entropy as mut


def brute_entropy(labels, r, c, half):
    win = labels[max(0, r - half) : r + half + 1, max(0, c - half) : c + half + 1]
    vals = win[win >= 0]
    if vals.size == 0:
        return math.nan
    _, counts = np.unique(vals, return_counts=True)
    p = counts / counts.sum()
    return float(-(p * np.log(p)).sum())


@settings(max_examples=40, deadline=None)
@given(
    h=st.integers(1, 14), w=st.integers(1, 14), half=st.integers(0, 4),
    n_bins=st.integers(1, 12), seed=st.integers(0, 10_000), holes=st.floats(0.0, 0.6),
)
def test_running_histogram_equals_brute_force(h, w, half, n_bins, seed, holes):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, n_bins, size=(h, w)).astype(np.int32)
    labels[rng.random((h, w)) < holes] = -1
    evaluate = rng.random((h, w)) < 0.7
    got = mut.entropy_map(labels, half_window=half, n_bins=n_bins, evaluate=evaluate)
    for r in range(h):
        for c in range(w):
            if evaluate[r, c] and labels[r, c] >= 0:
                assert got[r, c] == pytest.approx(brute_entropy(labels, r, c, half), abs=1e-9)
            else:
                assert math.isnan(got[r, c])


def test_known_values_and_weights():
    labels = np.zeros((9, 9), np.int32)
    assert np.all(mut.entropy_map(labels, half_window=2, n_bins=4) == 0.0)  # one bin
    labels = (np.arange(81).reshape(9, 9) % 4).astype(np.int32)  # 4 bins ~ evenly
    e = mut.entropy_map(labels, half_window=4, n_bins=4)
    assert e[4, 4] == pytest.approx(brute_entropy(labels, 4, 4, 4))
    assert e[4, 4] == pytest.approx(math.log(4), abs=0.01)
    w = np.full((9, 9), 0.5)
    assert mut.entropy_map(labels, half_window=4, n_bins=4, weights=w)[4, 4] == pytest.approx(
        0.5 * e[4, 4]
    )


def test_restricted_evaluation_gives_the_same_values():
    rng = np.random.default_rng(0)
    labels = rng.integers(0, 50, size=(60, 70)).astype(np.int32)
    subset = rng.random((60, 70)) < 0.1
    full = mut.entropy_map(labels, half_window=11, n_bins=50)
    part = mut.entropy_map(labels, half_window=11, n_bins=50, evaluate=subset)
    assert np.allclose(part[subset], full[subset])
    assert np.isnan(part[~subset]).all()


def test_window_from_neighbourhood():
    assert mut.window_half_from_neighborhood(500) == 11  # 23 × 23 = 529 px
    assert mut.window_half_from_neighborhood(9) == 1
    assert mut.window_half_from_neighborhood(961) == 15
    with pytest.raises(ValueError, match="neighborhood_px"):
        mut.window_half_from_neighborhood(4)


def test_reference_plane_ignores_outliers():
    rng = np.random.default_rng(2)
    floor = rng.normal(0.10, 0.002, 5000)
    cloth = rng.uniform(0.10, 0.25, 3000)
    outliers = np.array([0.02, 0.03])  # two flying pixels far below
    sparse = rng.normal(0.08, 0.001, 150)  # a small patch 2 cm under the floor level
    h = np.concatenate([floor, cloth, outliers, sparse, [np.nan]])
    ref = mut.reference_plane_offset(h, band_m=0.03, inlier_m=0.005)
    assert ref == pytest.approx(0.10, abs=0.002)  # the densest level near the bottom
    d = mut.depth_map(h, ref)
    assert np.nanmin(d) == 0.0 and np.isnan(d[-1])
    with pytest.raises(ValueError, match="heights"):
        mut.reference_plane_offset(np.array([np.nan]), band_m=0.03, inlier_m=0.005)


def test_segmentation_needs_entropy_and_depth():
    norm = np.array([0.9, 0.9, 0.4, np.nan])
    depth = np.array([0.05, 0.01, 0.05, 0.05])
    assert mut.segment_entropy(norm, 0.5, depth=depth, depth_threshold_m=0.03).tolist() == [
        True, False, False, False
    ]
    n, peak = mut.normalize_entropy(np.array([0.0, 2.0, 1.0, np.nan]))
    assert peak == 2.0 and n[1] == 1.0 and n[2] == 0.5 and np.isnan(n[3])


def test_bad_inputs():
    with pytest.raises(ValueError, match="labels"):
        mut.entropy_map(np.zeros(5, np.int32), half_window=1, n_bins=2)
    with pytest.raises(ValueError, match="n_bins"):
        mut.entropy_map(np.full((3, 3), 5, np.int32), half_window=1, n_bins=2)
    with pytest.raises(ValueError, match="weights"):
        mut.entropy_map(np.zeros((3, 3), np.int32), half_window=1, n_bins=2,
                        weights=np.ones((2, 2)))

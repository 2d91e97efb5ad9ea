"""§3.2: the 8-bit height image, the watershed regions, their merging into layers and the
clustered depth image D."""

from __future__ import annotations

import numpy as np
import pytest

from systems.unfolding import clustering as mut

CELL = 0.004


def test_normalise_to_8bit_spans_the_masked_range():
    h = np.array([[0.01, 0.02, 0.03], [np.nan, 0.5, 0.015]])
    mask = np.array([[True, True, True], [False, False, True]])
    img, lo, hi = mut.normalise_to_8bit(h, mask)
    assert (lo, hi) == (0.01, 0.03)
    np.testing.assert_array_equal(img, [[0, 128, 255], [0, 0, 64]])
    flat, lo, hi = mut.normalise_to_8bit(np.full((2, 2), 0.01), np.ones((2, 2), bool))
    assert lo == hi and not flat.any()


def test_fill_from_nearest_fills_only_inside_the_mask():
    h = np.full((3, 4), np.nan)
    h[0, 0], h[2, 3] = 1.0, 2.0
    mask = np.ones((3, 4), bool)
    mask[1, 0] = False
    out = mut.fill_from_nearest(h, mask)
    assert out[0, 1] == 1.0 and out[2, 2] == 2.0 and np.isnan(out[1, 0])


def _two_layers(seed: int = 0, noise: float = 0.0015, slope: float = 0.0,
                hem: bool = False):
    """A 60 × 80 garment one layer high (5 mm) with a 40 × 30 flap on it 10 mm higher, a
    slope of ``slope`` m per pixel across the flap, Kinect-like noise; with ``hem``, a
    seam 2 pixels wide and 8 mm high across the flap (a hem: a double layer)."""
    rng = np.random.default_rng(seed)
    h = np.full((60, 80), 0.005)
    flap = np.zeros_like(h, bool)
    flap[5:35, 10:50] = True
    h[flap] = 0.015 + slope * (np.arange(80)[None, :] - 10).repeat(60, 0)[flap]
    if hem:
        h[5:35, 29:31] += 0.008
    h += rng.normal(0, noise, h.shape)
    return h, flap


def _regions(h: np.ndarray, max_step: float = 0.007) -> np.ndarray:
    mask = np.ones(h.shape, bool)
    img, lo, hi = mut.normalise_to_8bit(h, mask)
    labels = mut.watershed_regions(img, mask, 255 / (hi - lo), CELL, 0.002, 0.005, 0.01,
                                   0.003, 0.002)
    return mut.merge_layer_regions(h, labels, max_step, round(0.015 / CELL))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_flap_on_a_layer_gives_two_regions_the_flap_highest(seed):
    """Watershed on the gradient, then merging: the two layers of a folded garment, even
    with a 4 mm drift across the flap (a slope the merging must not split it at)."""
    h, flap = _two_layers(seed, slope=0.0001, hem=True)
    labels = _regions(h)
    D, medians = mut.clustered_depth(h, labels)
    assert np.isfinite(medians[1:]).sum() == 2
    top = mut.highest_region(medians)
    region = labels == top
    iou = (region & flap).sum() / (region | flap).sum()
    assert iou > 0.9
    assert medians[top] == pytest.approx(np.median(h[region]))
    assert np.all(D[region] == medians[top])


def test_without_merging_the_noise_splits_layers():
    """The merging is what makes one region per layer: with no step allowed (max_step 0)
    the hem across the flap cuts it into two basins."""
    h, _ = _two_layers(0, slope=0.0001, hem=True)
    assert _regions(h, max_step=0.0).max() > 2


def test_merging_keeps_layers_apart_and_joins_a_split_layer():
    h = np.full((40, 60), 0.005)
    h[:, 30:] = 0.015
    labels = np.ones((40, 60), np.int32)
    labels[:, 30:45] = 2
    labels[:, 45:] = 3  # the upper layer cut in two
    merged = mut.merge_layer_regions(h, labels, 0.007, 3)
    assert merged.max() == 2
    assert len(np.unique(merged[:, 30:])) == 1 and merged[0, 0] != merged[0, 40]
    assert mut.merge_layer_regions(h, labels, 0.011, 3).max() == 1  # a step below the limit


def test_border_step_measures_the_step_not_the_noise_or_a_far_slope():
    rng = np.random.default_rng(3)
    h = np.where(np.arange(100)[None, :] < 50, 0.005, 0.012).repeat(40, 0)
    h = h + rng.normal(0, 0.003, h.shape)
    a = np.zeros(h.shape, bool)
    a[:, :50] = True
    band = np.ones((7, 7), bool)
    assert mut.border_step(h, a, ~a, band) == pytest.approx(0.007, abs=0.001)
    ramp = 0.0004 * np.arange(100)[None, :].repeat(40, 0)  # 4 cm of height over the map
    assert mut.border_step(ramp, a, ~a, band) < 0.004
    assert np.isnan(mut.border_step(h, a, np.zeros_like(a), band))


def test_a_flat_garment_is_one_region():
    rng = np.random.default_rng(4)
    h = 0.005 + rng.normal(0, 0.0015, (60, 80))
    labels = _regions(h)
    assert labels.max() == 1 and (labels == 1).all()


def test_layer_rise_is_against_the_lowest_layer_not_the_rest():
    """A flap overhanging what it covers: the flap over the garment (label 1, 8 mm), the
    flap's own hinge part (label 2, 9 mm, most of "the rest") and the overhang on the table
    (label 3, 4 mm); a speck (label 4) below the minimum area does not count."""
    labels = np.zeros((10, 10), np.int32)
    labels[:4], labels[4:8], labels[8:], labels[9, 9] = 1, 2, 3, 4
    medians = np.array([np.nan, 0.008, 0.009, 0.004, 0.0])
    assert mut.layer_rise(medians, labels, 2, 5) == pytest.approx(0.005)
    assert mut.layer_rise(medians, labels, 2, 1) == pytest.approx(0.009)
    assert mut.layer_rise(medians, np.where(labels > 0, 2, 0), 2, 5) == 0.0

"""Board plane, colour clusters and the garment (§4.1, eqs. 5–6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.ironing import segmentation as mut
from systems.ironing.clouds import cloud_arrays, to_open3d
from tests.systems.ironing.scenes import Ridge, garment_scene


def _scores(seg: mut.GarmentSegmentation, truth: np.ndarray) -> tuple[float, float]:
    found = np.zeros(len(truth), bool)
    found[seg.garment_index] = True
    tp = (found & truth).sum()
    return tp / max(found.sum(), 1), tp / truth.sum()


@pytest.mark.parametrize(
    ("garment_rgb", "board_rgb"),
    [((0.12, 0.20, 0.60), (0.92, 0.92, 0.90)),  # dark blue on white
     ((0.85, 0.25, 0.20), (0.25, 0.45, 0.25)),  # red on green
     ((0.92, 0.92, 0.90), (0.15, 0.15, 0.18))],  # white on black: labels do not hinge on
)                                                 # which is brighter
def test_segmentation_splits_a_board_and_a_garment_of_different_colours(garment_rgb,
                                                                        board_rgb):
    sc = garment_scene(ridges=(Ridge((-0.1, 0), (0.1, 0.05)),), garment_rgb=garment_rgb,
                       board_rgb=board_rgb, noise_m=0.001, color_noise=0.03)
    seg = mut.segment_garment(to_open3d(sc.points, sc.colors))
    assert seg.reason == "" and seg.method == mut.COLOR_METHOD
    precision, recall = _scores(seg, sc.is_garment)
    assert precision > 0.99 and recall > 0.98, (precision, recall)
    np.testing.assert_allclose(seg.board_normal_W, [0, 0, 1], atol=0.01)
    assert abs(seg.board_point_W[2] - sc.board_z) < 0.01  # the board, not the floor
    np.testing.assert_array_equal(seg.points_W, sc.points[seg.garment_index])


def test_garment_off_centre_and_covering_most_of_the_board():
    sc = garment_scene(garment_size=(0.7, 0.42), garment_center=(0.08, 0.02))
    seg = mut.segment_garment(to_open3d(sc.points, sc.colors))
    precision, recall = _scores(seg, sc.is_garment)
    assert precision > 0.99 and recall > 0.98


def test_a_thick_folded_garment_does_not_become_the_board():
    """A folded layer 4 cm above the board forms its own horizontal plane, above the
    board's: the board stays the lowest plane of the stack."""
    sc = garment_scene(garment_size=(0.5, 0.4), thickness_m=0.04, floor=True)
    seg = mut.segment_garment(to_open3d(sc.points, sc.colors),
                              mut.SegmentationParams(ransac_threshold_m=0.01))
    assert abs(seg.board_point_W[2] - sc.board_z) < 0.01
    precision, recall = _scores(seg, sc.is_garment)
    assert precision > 0.99 and recall > 0.98


def test_bare_board_and_no_board_are_explicit_empty_results():
    bare = garment_scene(garment_size=None)
    seg = mut.segment_garment(to_open3d(bare.points, bare.colors))
    assert seg.is_empty and seg.reason.startswith("no garment")
    assert abs(seg.board_point_W[2] - bare.board_z) < 0.01
    rng = np.random.default_rng(0)
    wall = np.c_[rng.uniform(0, 1, 5000), np.zeros(5000), rng.uniform(0, 1, 5000)]
    seg = mut.segment_garment(wall)
    assert seg.is_empty and "no plane" in seg.reason
    seg = mut.segment_garment(np.zeros((0, 3)))
    assert seg.is_empty and seg.reason.startswith("empty cloud")
    seg = mut.segment_garment(np.full((100, 3), np.nan))
    assert seg.is_empty and seg.reason.startswith("empty cloud")


def test_without_colours_the_board_plane_region_stands_in_for_the_garment():
    sc = garment_scene(ridges=(Ridge((-0.1, 0), (0.1, 0.05)),))
    seg = mut.segment_garment(sc.points)
    assert seg.method == mut.NO_COLOR_METHOD and seg.colors is None
    on_board = np.abs(sc.points[:, 2] - sc.board_z) < 0.05
    found = np.zeros(len(sc.points), bool)
    found[seg.garment_index] = True
    np.testing.assert_array_equal(found, on_board)


def test_euclidean_clustering_drops_outliers_of_the_garment_colour():
    sc = garment_scene()
    rng = np.random.default_rng(1)
    blobs = np.c_[rng.uniform(-0.44, -0.36, (30, 2)), np.full(30, sc.board_z + 0.004)]
    pts = np.concatenate([sc.points, blobs])
    cols = np.concatenate([sc.colors, np.tile((0.12, 0.2, 0.6), (30, 1))])
    seg = mut.segment_garment(to_open3d(pts, cols))
    assert not np.isin(np.arange(len(sc.points), len(pts)), seg.garment_index).any()
    precision, recall = _scores(seg, np.r_[sc.is_garment, np.zeros(30, bool)])
    assert precision > 0.99 and recall > 0.98


def test_nan_points_keep_their_input_indices():
    sc = garment_scene()
    rng = np.random.default_rng(2)
    n = len(sc.points)
    holes = rng.random(n) < 0.2
    pts = sc.points.copy()
    pts[holes] = np.nan
    seg = mut.segment_garment(to_open3d(pts, sc.colors))
    assert not holes[seg.garment_index].any()
    np.testing.assert_array_equal(seg.points_W, pts[seg.garment_index])
    arrays = cloud_arrays(pts, sc.colors)
    assert len(arrays.points) == (~holes).sum() and arrays.input_size == n


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31), tilt=st.floats(0, 0.2), frac=st.floats(0.25, 0.8))
def test_ransac_finds_a_plane_among_outliers(seed, tilt, frac):
    rng = np.random.default_rng(seed)
    n = 4000
    k = int(frac * n)
    normal = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    xy = rng.uniform(-0.5, 0.5, (k, 2))
    plane = np.c_[xy, -(normal[0] * xy[:, 0]) / normal[2] + 0.7]
    outliers = rng.uniform(-0.5, 0.5, (n - k, 3)) + np.array([0, 0, 0.7])
    pts = np.concatenate([plane, outliers])
    nrm, _, inl = mut.ransac_plane(pts, 0.005, 1000, np.random.default_rng(seed))
    assert abs(abs(nrm @ normal) - 1) < 1e-6
    assert np.isin(np.arange(k), inl).mean() > 0.999
    assert len(inl) < k + 0.02 * (n - k) + 5


def test_kmeans_separates_two_blobs_and_is_deterministic():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(0, 0.1, (500, 6)), rng.normal(1, 0.1, (300, 6))])
    c1, l1 = mut.kmeans(x, 2, 100, np.random.default_rng(5))
    _, l2 = mut.kmeans(x, 2, 100, np.random.default_rng(5))
    np.testing.assert_array_equal(l1, l2)
    assert len(set(l1[:500])) == 1 and len(set(l1[500:])) == 1 and l1[0] != l1[-1]
    np.testing.assert_allclose(np.sort(c1.mean(axis=1)), [0, 1], atol=0.03)


def test_params_are_checked():
    with pytest.raises(ValueError, match="k = 2"):
        mut.SegmentationParams(kmeans_k=3)
    with pytest.raises(ValueError):
        mut.SegmentationParams(feature_weights=(1.0, 1.0))
    with pytest.raises(ValueError, match="colors"):
        cloud_arrays(np.zeros((3, 3)), np.full((3, 3), 255.0))

"""Bumpiness of a path over the clustered depth image (Estévez et al. §3.3, eqs. 1–4)."""

from __future__ import annotations

import numpy as np
import pytest

from systems.unfolding import bumpiness as mut


def test_sample_count_is_the_floor_of_length_over_spacing():
    """eq. 2: m = ⌊L / l⌋."""
    assert mut.sample_count(10.0, 3.0) == 3
    assert mut.sample_count(9.0, 3.0) == 3  # exact multiples are not lost to rounding
    assert mut.sample_count(0.3, 0.1) == 3
    assert mut.sample_count(2.9, 3.0) == 0
    with pytest.raises(ValueError, match="spacing"):
        mut.sample_count(1.0, 0.0)


def test_path_points_are_at_constant_spacing_from_the_start_excluding_it():
    """eqs. 3–4: path(i · l) for i = 1…m along the line from the centroid."""
    pts = mut.path_points(np.array([0.0, 0.0]), np.array([0.0, 10.0]), 2.5)
    np.testing.assert_allclose(pts, [[0, 2.5], [0, 5.0], [0, 7.5], [0, 10.0]])
    diag = mut.path_points(np.array([1.0, 1.0]), np.array([4.0, 5.0]), 1.0)  # L = 5
    assert len(diag) == 5
    np.testing.assert_allclose(np.linalg.norm(diag - [1.0, 1.0], axis=1), [1, 2, 3, 4, 5])


def test_bumpiness_is_the_sum_of_absolute_differences():
    """eq. 1: B = Σ_{i=2}^{m} |s_i − s_{i−1}|."""
    assert mut.bumpiness(np.array([1.0, 3.0, 2.0, 2.0])) == pytest.approx(3.0)
    assert mut.bumpiness(np.array([0.0, -1.0, 1.0])) == pytest.approx(3.0)
    assert mut.bumpiness(np.array([5.0])) == 0.0
    assert mut.bumpiness(np.zeros(0)) == 0.0


def test_samples_off_the_garment_are_left_out():
    D = np.full((5, 5), np.nan)
    D[:, :3] = 1.0
    s = mut.sample_depth(D, np.array([[0.0, 0.0], [2.0, 2.4], [2.0, 3.0], [9.0, 9.0]]))
    np.testing.assert_array_equal(s, [1.0, 1.0])


def test_path_bumpiness_counts_each_step_crossed():
    D = np.zeros((20, 40))
    D[:, 10:20] = 0.005  # a 5 mm plateau between columns 10 and 19
    start = np.array([10.0, 2.0])
    assert mut.path_bumpiness(D, start, np.array([10.0, 8.0]), 1.0) == 0.0  # stays low
    assert mut.path_bumpiness(D, start, np.array([10.0, 15.0]), 1.0) == pytest.approx(0.005)
    assert mut.path_bumpiness(D, start, np.array([10.0, 35.0]), 1.0) == pytest.approx(0.010)


def test_the_start_is_the_first_sample():
    """eq. 3, i = 0: s_0 = D(path(0)). A path that starts on the edge of a plateau and leaves
    it within the first spacing l still crosses its step."""
    D = np.zeros((20, 40))
    D[:, :11] = 0.005  # a plateau up to column 10
    start = np.array([10.0, 10.0])
    assert mut.path_bumpiness(D, start, np.array([10.0, 30.0]), 2.0) == pytest.approx(0.005)
    assert mut.path_bumpiness(D, start, np.array([10.0, 0.0]), 2.0) == 0.0

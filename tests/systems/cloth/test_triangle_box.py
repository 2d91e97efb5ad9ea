"""The separating-axis triangle–box test against sampling and simple cases."""

import numpy as np
import pytest

from systems.cloth.triangle_box import triangles_overlapping_box


def _sampled_overlap(tri: np.ndarray, center: np.ndarray, half: np.ndarray, n: int = 120
                     ) -> bool:
    """Whether any of ~n²/2 points spread over the triangle lies in the box."""
    a, b = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    keep = a + b <= 1
    w = np.column_stack([1 - a[keep] - b[keep], a[keep], b[keep]])
    points = w @ tri
    return bool(np.any(np.all(np.abs(points - center) <= half, axis=1)))


def test_a_sheet_crossing_the_box_between_its_corners_overlaps():
    # Corners 25 mm out on both sides of a 20 x 12 x 35 mm box: none is inside.
    tri = np.array([[[-0.025, -0.02, 0.002], [0.025, -0.02, 0.002], [0.0, 0.03, 0.002]]])
    half = np.array([0.01, 0.006, 0.0175])
    center = np.array([0.0, 0.0, 0.0175])
    assert triangles_overlapping_box(tri, center, half).tolist() == [True]
    below = tri - np.array([0.0, 0.0, 0.003])  # 1 mm under the box's floor
    assert triangles_overlapping_box(below, center, half).tolist() == [False]
    grown = triangles_overlapping_box(below, center, half + 0.001)
    assert grown.tolist() == [True], "touching counts"


def test_a_triangle_beside_the_box_diagonally_does_not_overlap():
    # Its edge passes the box's corner outside (only an edge-cross-product axis separates).
    tri = np.array([[[0.03, 0.0, 0.0], [0.0, 0.03, 0.0], [0.03, 0.03, 0.0]]])
    half = np.array([0.01, 0.01, 0.01])
    assert not triangles_overlapping_box(tri, np.zeros(3), half)[0]
    assert triangles_overlapping_box(tri, np.zeros(3), np.full(3, 0.016))[0]


def test_agrees_with_sampling_on_random_triangles():
    rng = np.random.default_rng(7)
    tris = rng.uniform(-0.05, 0.05, size=(400, 3, 3))
    center, half = np.array([0.0, 0.005, 0.01]), np.array([0.01, 0.006, 0.0175])
    exact = triangles_overlapping_box(tris, center, half)
    sampled = np.array([_sampled_overlap(t, center, half) for t in tris])
    assert 40 < exact.sum() < 360, "the draw has both kinds"
    # Sampling can only miss an overlap (a sliver), never invent one.
    assert np.all(exact[sampled])
    assert np.mean(exact == sampled) > 0.98


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match=r"\(T, 3, 3\)"):
        triangles_overlapping_box(np.zeros((3, 3)), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match="half_extents"):
        triangles_overlapping_box(np.zeros((1, 3, 3)), np.zeros(3), -np.ones(3))

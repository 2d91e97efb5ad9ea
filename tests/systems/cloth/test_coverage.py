"""Coverage: top-view area of a garment over its spread area."""

import numpy as np
import pytest

from systems.cloth.coverage import coverage, top_view_area_m2
from systems.cloth.garments import GARMENTS
from systems.cloth.scenes import lay_flat


def test_flat_garment_covers_its_area_and_each_fold_about_halves_it():
    flat = lay_flat(GARMENTS["towel"], 0.75, (0.5, 0.0), folds=0, seed=3)
    assert coverage(flat.model, flat.state.positions) == pytest.approx(1.0, abs=0.02)
    once = lay_flat(GARMENTS["towel"], 0.75, (0.5, 0.0), folds=1, seed=3)
    c1 = coverage(once.model, once.state.positions)
    assert 0.4 < c1 < 0.7  # folded near its middle (± 12 % of its size)
    twice = lay_flat(GARMENTS["towel"], 0.75, (0.5, 0.0), folds=2, seed=3)
    assert coverage(twice.model, twice.state.positions) < c1


def test_top_view_area_of_a_unit_square_and_bad_input():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.3]], float)
    triangles = np.array([[0, 1, 2], [0, 2, 3]])
    assert top_view_area_m2(square, triangles, pixel_m=0.01) == pytest.approx(1.0, rel=0.03)
    lifted = square + np.array([0, 0, 1.0])  # height does not matter, only the projection
    assert top_view_area_m2(lifted, triangles, 0.01) == pytest.approx(
        top_view_area_m2(square, triangles, 0.01))
    with pytest.raises(ValueError, match="positions"):
        top_view_area_m2(np.full((4, 3), np.nan), triangles)
    with pytest.raises(ValueError, match="triangles"):
        top_view_area_m2(square, np.array([[0, 1, 7]]))
    with pytest.raises(ValueError, match="pixel_m"):
        top_view_area_m2(square, triangles, 0.0)


def test_overlapping_layers_cover_their_union_not_the_even_odd_of_it():
    """A square lying twice on itself (a fold's two layers) covers the square once."""
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    two_layers = np.vstack([square, square + np.array([0, 0, 0.01])])
    triangles = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    assert top_view_area_m2(two_layers, triangles, 0.01) == pytest.approx(
        top_view_area_m2(square, triangles[:2], 0.01))

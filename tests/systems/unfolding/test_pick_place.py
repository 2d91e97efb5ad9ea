"""§3.3 on a hand-made clustered depth image: candidate paths, their validity, the
unfolding direction, the pick point on the highest region's contour and its mirror."""

from __future__ import annotations

import numpy as np
import pytest

from systems.unfolding import pick_place as mut


def _square_with_band():
    """A 60 × 60 garment (polygon at its pixel boundary) with a 12-pixel high band along
    its top edge (rows 0…11) 10 mm above the rest: a flap folded over the top edge."""
    D = np.full((60, 60), 0.005)
    band = np.zeros((60, 60), bool)
    band[:12, :] = True
    D[band] = 0.015
    polygon = np.array([[-0.5, -0.5], [-0.5, 59.5], [59.5, 59.5], [59.5, -0.5]])
    return D, band, polygon


def test_the_path_to_the_fold_edge_is_the_least_bumpy():
    D, band, polygon = _square_with_band()
    c = mut.region_centroid(band)
    np.testing.assert_allclose(c, [5.5, 29.5])
    paths = mut.candidate_paths(c, polygon, D, 1.0)
    assert all(p.valid for p in paths)
    by_edge = {p.edge: p.B for p in paths}
    assert by_edge[0] == 0.0  # the top edge (row −0.5): inside the band only
    for k in (1, 2, 3):
        assert by_edge[k] == pytest.approx(0.010)
    chosen = mut.unfolding_direction(paths)
    assert paths[chosen].edge == 0


def test_pick_is_the_far_contour_point_and_place_its_mirror():
    D, band, polygon = _square_with_band()
    paths = mut.candidate_paths(mut.region_centroid(band), polygon, D, 1.0)
    path = paths[mut.unfolding_direction(paths)]
    pick = mut.pick_point(path, band)
    np.testing.assert_allclose(pick, [11.0, 29.5])  # the band's lower border, not row 0
    edge = np.array([polygon[0], polygon[1]])
    np.testing.assert_allclose(mut.place_point(pick, edge), [-12.0, 29.5])


def test_paths_that_leave_the_outline_are_invalid():
    """An L-shaped garment: from a centroid in its foot, the path to the far end of the
    upright's top edge crosses the inner corner's edges."""
    polygon = np.array([[0.0, 0.0], [0.0, 10.0], [40.0, 10.0], [40.0, 50.0], [50.0, 50.0],
                        [50.0, 0.0]])
    D = np.full((60, 60), 0.005)
    paths = mut.candidate_paths(np.array([45.0, 45.0]), polygon, D, 1.0)
    valid = {p.edge: p.valid for p in paths}
    assert valid[0] is False  # to (0, 5): crosses the edge (40, 10)–(40, 50)
    assert valid[3] is True and valid[4] is True  # its own neighbours
    assert np.isnan(paths[0].B)


def test_no_valid_path_gives_no_direction_and_ties_go_to_the_shorter_path():
    assert mut.unfolding_direction([]) is None
    a = mut.CandidatePath(0, np.zeros(2), np.array([0.0, 10.0]), True, 0.0)
    b = mut.CandidatePath(1, np.zeros(2), np.array([0.0, 4.0]), True, 0.0)
    c = mut.CandidatePath(2, np.zeros(2), np.array([0.0, 1.0]), False, float("nan"))
    assert mut.unfolding_direction([a, b, c]) == 1
    assert mut.unfolding_direction([c]) is None


def test_pick_on_the_largest_part_of_a_split_region():
    _, band, _ = _square_with_band()
    region = band.copy()
    region[50:52, 50:52] = True  # a stray speck of the same label
    np.testing.assert_allclose(mut.region_centroid(region), [5.5, 29.5])


def test_place_is_mirrored_about_the_fold_edge_line_not_its_midpoint():
    """§3.3: "the pick point is mirrored using the fold edge as the mirroring axis"."""
    edge = np.array([[-0.5, -0.5], [-0.5, 59.5]])
    np.testing.assert_allclose(mut.place_point(np.array([11.0, 10.0]), edge), [-12.0, 10.0])
    oblique = np.array([[0.0, 0.0], [10.0, 10.0]])
    np.testing.assert_allclose(mut.place_point(np.array([2.0, 8.0]), oblique), [8.0, 2.0])


def test_tied_paths_go_to_the_edge_that_lies_highest():
    """A flap larger than what it covers: its two layers reach the outline along its sides
    too, so several paths have B ≈ 0; the fold edge is the one along the raised hinge."""
    side = mut.CandidatePath(0, np.zeros(2), np.array([0.0, 4.0]), True, 0.0)
    fold = mut.CandidatePath(1, np.zeros(2), np.array([0.0, 10.0]), True, 0.0005)
    step = mut.CandidatePath(2, np.zeros(2), np.array([0.0, 2.0]), True, 0.004)
    heights = np.array([0.008, 0.014, 0.020])
    assert mut.unfolding_direction([side, fold, step], 0.001, heights) == 1
    # Beyond the tie, the lowest bumpiness still decides; without heights, the shorter.
    assert mut.unfolding_direction([side, fold, step], 0.0001, heights) == 0
    assert mut.unfolding_direction([side, fold, step], 0.001) == 0


def test_edge_height_is_the_median_along_the_edge():
    H = np.full((20, 20), 0.005)
    H[:3, :] = 0.012  # a raised band along the top edge
    mask = np.ones((20, 20), bool)
    top = mut.edge_height(H, mask, np.array([-0.5, -0.5]), np.array([-0.5, 19.5]), 2.0)
    left = mut.edge_height(H, mask, np.array([-0.5, -0.5]), np.array([19.5, -0.5]), 2.0)
    assert top == pytest.approx(0.012)
    assert left == pytest.approx(0.005)
    assert np.isnan(mut.edge_height(H, np.zeros_like(mask), H[0, :2] * 0, H[0, :2] * 0, 2.0))


def _square_with_l_region():
    """A 60 × 60 garment whose highest region (10 mm above the rest) is an L: a band along
    the top edge (rows 0…5) and one down the left edge (columns 0…5, rows 0…35), like a
    fold's raised hinge running into a collar. Its centroid, about (11, 17), lies on the
    lower layer."""
    D = np.full((60, 60), 0.005)
    region = np.zeros((60, 60), bool)
    region[:6, :] = True
    region[:36, :6] = True
    D[region] = 0.015
    polygon = np.array([[-0.5, -0.5], [-0.5, 59.5], [59.5, 59.5], [59.5, -0.5]])
    return D, region, polygon


def test_paths_start_on_a_highest_region_that_does_not_hold_its_centroid():
    """§3.3: the paths leave the highest region; from a centroid off it (on the lower
    layer) the path to the top edge climbs onto the band (B = 10 mm) while those to the
    right and bottom edges stay low (B = 0), and the bottom edge would be chosen."""
    D, region, polygon = _square_with_l_region()
    c = mut.region_centroid(region)
    assert not region[tuple(np.rint(c).astype(int))]
    origin = mut.path_origin(region)
    assert region[tuple(np.rint(origin).astype(int))]
    assert np.linalg.norm(origin - c) < 7.0  # the region's pixel nearest the centroid
    paths = mut.candidate_paths(origin, polygon, D, 1.0)
    by_edge = {p.edge: p.B for p in paths}
    assert by_edge[0] == 0.0  # along the band to the top edge
    assert by_edge[1] == pytest.approx(0.010)  # off the band (s_0 on it) to the right edge
    assert by_edge[2] == pytest.approx(0.010)
    assert paths[mut.unfolding_direction(paths)].edge == 0
    # A compact region keeps its centroid.
    _, band, _ = _square_with_band()
    np.testing.assert_allclose(mut.path_origin(band), mut.region_centroid(band))

"""§3.1 building blocks: plane geometry, the height map's frame and bucket grid, the mask,
its outline and the approximated polygon."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from systems.unfolding import geometry2d as geo
from systems.unfolding import height_map as hm
from systems.unfolding import outline as ol
from systems.unfolding.garment_points import GarmentPoints, WorkingPlane


def test_segments_cross_detects_crossing_touching_and_collinear_overlap():
    edges = np.array([
        [[0.0, 2.0], [4.0, 2.0]],  # crossed
        [[0.0, 4.0], [4.0, 4.0]],  # touched at the segment's end
        [[0.0, 5.0], [4.0, 5.0]],  # beyond it
        [[1.0, 0.0], [1.0, 9.0]],  # parallel, apart
        [[2.0, 3.0], [2.0, 7.0]],  # collinear, overlapping
        [[2.0, 6.0], [2.0, 9.0]],  # collinear, disjoint
    ])
    got = geo.segments_cross(np.array([2.0, 0.0]), np.array([2.0, 4.0]), edges)
    np.testing.assert_array_equal(got, [True, True, False, False, True, False])


def test_line_meets_a_square_at_both_sides():
    square = np.array([[0.0, 0.0], [0.0, 4.0], [4.0, 4.0], [4.0, 0.0]])
    t = geo.line_polyline_params(np.array([2.0, 1.0]), np.array([0.0, 1.0]), square)
    np.testing.assert_allclose(np.unique(np.round(t, 9)), [-1.0, 3.0])
    miss = geo.line_polyline_params(np.array([9.0, 1.0]), np.array([0.0, 1.0]), square)
    assert miss.size == 0


def test_reflection_about_a_line():
    a, b = np.array([0.0, 0.0]), np.array([1.0, 1.0])
    np.testing.assert_allclose(geo.reflect_about_line(np.array([2.0, 0.0]), a, b), [0.0, 2.0],
                               atol=1e-12)
    pts = np.array([[3.0, 1.0], [1.0, 1.0]])
    np.testing.assert_allclose(geo.reflect_about_line(pts, a, b), [[1.0, 3.0], [1.0, 1.0]],
                               atol=1e-12)


def test_inertia_axes_follow_the_elongation_and_are_right_handed():
    rng = np.random.default_rng(0)
    ang = np.radians(30)
    local = rng.normal(size=(2000, 2)) * [0.3, 0.05]
    R = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    axes = hm.inertia_axes(local @ R.T + [5.0, -2.0])
    assert abs(axes[0] @ [np.cos(ang), np.sin(ang)]) > 0.999
    assert axes[0][0] >= 0
    assert axes[0][0] * axes[1][1] - axes[0][1] * axes[1][0] == pytest.approx(1.0)


def test_point_spacing_of_a_regular_grid():
    x, y = np.meshgrid(np.arange(0, 0.2, 0.002), np.arange(0, 0.1, 0.002))
    xy = np.column_stack([x.ravel(), y.ravel()])
    assert hm.point_spacing(xy) == pytest.approx(0.002, rel=1e-6)
    assert hm.point_spacing(np.vstack([xy, xy])) == pytest.approx(0.002, rel=1e-6)  # dups
    assert np.isnan(hm.point_spacing(xy[:1]))


def _garment(points_W: np.ndarray) -> GarmentPoints:
    plane = WorkingPlane(np.array([0.0, 0.0, 1.0]), np.zeros(3), 100)
    return GarmentPoints(np.arange(len(points_W)) + 10, points_W, points_W[:, 2], plane,
                         "geometry")


def test_map_frame_round_trip_and_top_down_orientation():
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0, 0.4, 500), rng.uniform(0, 0.2, 500),
                           rng.uniform(0, 0.02, 500)])
    frame = hm.map_frame(_garment(pts), 0.004, 3, 10**6)
    rc, h = frame.to_map(pts)
    np.testing.assert_allclose(frame.to_world(rc, h), pts, atol=1e-12)
    np.testing.assert_allclose(h, pts[:, 2], atol=1e-12)
    assert (rc >= 0).all() and (rc[:, 0] < frame.shape[0]).all() and (
        rc[:, 1] < frame.shape[1]).all()
    # Columns × rows = −up: the map looks like a camera's image from above (not mirrored).
    assert np.cross(frame.axes_W[0], frame.axes_W[1]) @ [0, 0, 1.0] == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="metres"):
        hm.map_frame(_garment(pts), 0.004, 3, 100)


def test_each_bucket_records_its_highest_point():
    pts = np.array([[0.0, 0.0, 0.010], [0.001, 0.001, 0.020], [0.3, 0.1, 0.005],
                    [0.301, 0.1, 0.001]])
    hmap = hm.bucket_height_map(_garment(pts), hm.map_frame(_garment(pts), 0.01, 1, 10**6))
    assert hmap.occupancy.sum() == 2
    heights = np.sort(hmap.height[hmap.occupancy])
    np.testing.assert_allclose(heights, [0.005, 0.020])
    top = hmap.top_index[hmap.occupancy]
    assert sorted(top.tolist()) == [11, 12]  # the input indices (offset by 10) of the tops
    assert np.isnan(hmap.height[~hmap.occupancy]).all()
    assert (hmap.top_index[~hmap.occupancy] == -1).all()


def test_closing_fills_sampling_gaps_and_the_largest_blob_is_kept_filled():
    occ = np.zeros((40, 60), bool)
    occ[5:35:2, 5:45] = True  # every other row sampled
    occ[20, 50:55] = True  # a speck
    closed = ol.close_mask(occ, 2)
    blob = ol.largest_blob(closed)
    assert blob[5:34, 5:45].all()
    assert not blob[20, 50:55].any()
    ring = np.zeros((30, 30), bool)
    ring[5:25, 5:25] = True
    ring[10:15, 10:15] = False  # an unseen patch inside
    assert ol.largest_blob(ring)[10:15, 10:15].all()
    assert not ol.largest_blob(np.zeros((5, 5), bool)).any()


def test_rectangle_mask_gives_its_four_corners_and_true_boundary():
    mask = np.zeros((50, 80), bool)
    mask[10:40, 20:70] = True  # pixels 10…39 × 20…69: the boundary at 9.5 / 39.5 / 19.5 / 69.5
    contour = ol.outer_contour(mask)
    poly = ol.approximate_polygon(contour, 0.01)
    assert len(poly) == 4
    poly = ol.fit_polygon_edges(contour, poly)
    poly = ol.offset_polygon(poly, ol.pixel_boundary_offsets(poly))
    corners = np.array([(9.5, 19.5), (9.5, 69.5), (39.5, 19.5), (39.5, 69.5)])
    for c in corners:  # cv2.fitLine works in float32
        assert np.min(np.linalg.norm(poly - c, axis=1)) < 1e-4


def test_polygon_edges_are_refit_to_the_contour_between_rounded_corners():
    """A rectangle with rounded corners: RDP keeps contour points (on the arcs) as vertices,
    the least-squares edges cross at the true corners."""
    mask = np.zeros((80, 120), np.uint8)
    r = 8
    cv2.rectangle(mask, (10 + r, 10), (109 - r, 69), 1, -1)
    cv2.rectangle(mask, (10, 10 + r), (109, 69 - r), 1, -1)
    for centre in ((10 + r, 10 + r), (109 - r, 10 + r), (10 + r, 69 - r), (109 - r, 69 - r)):
        cv2.circle(mask, centre, r, 1, -1)
    contour = ol.outer_contour(mask.astype(bool))
    poly = ol.approximate_polygon(contour, 0.01)
    assert len(poly) == 4
    fitted = ol.fit_polygon_edges(contour, poly)
    corners = np.array([[10, 10], [10, 109], [69, 109], [69, 10]], float)
    for c in corners:
        assert np.min(np.linalg.norm(fitted - c, axis=1)) < 0.1
        assert np.min(np.linalg.norm(poly - c, axis=1)) > 2.0  # RDP alone was off


def test_offset_polygon_moves_every_edge_outwards():
    square = np.array([[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]])
    for poly in (square, square[::-1]):  # either orientation
        out = ol.offset_polygon(poly, 1.0)
        assert out.min() == pytest.approx(-1.0) and out.max() == pytest.approx(3.0)
    np.testing.assert_allclose(ol.pixel_boundary_offsets(square), 0.5)
    diamond = np.array([[0.0, 2.0], [2.0, 4.0], [4.0, 2.0], [2.0, 0.0]])
    np.testing.assert_allclose(ol.pixel_boundary_offsets(diamond), 0.5 / np.sqrt(2))

"""Z-buffer projection, the closing, eq. 8 and region selection."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.ironing import projection as mut


def _tilted_frame(tilt: float, yaw: float) -> np.ndarray:
    """Rows (u, v, n) of a plane frame tilted from horizontal."""
    ct, st_, cy, sy = np.cos(tilt), np.sin(tilt), np.cos(yaw), np.sin(yaw)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, ct, -st_], [0, st_, ct]])
    return (Rz @ Rx).T


def test_z_buffer_keeps_the_highest_point_of_each_cell():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 0.2, (4000, 2))
    low = np.c_[xy, np.full(4000, 0.01)]
    high = np.c_[xy[:2000], np.full(2000, 0.03)]
    pts = np.concatenate([low, high])
    proj = mut.project_to_plane(pts, np.zeros(3), (0, 0, 1), 0.005)
    occ = proj.occupancy
    # Every cell with a high point shows the high layer; the others the low one.
    high_cells = np.zeros(proj.shape, bool)
    high_cells[proj.point_pixel[4000:, 0], proj.point_pixel[4000:, 1]] = True
    np.testing.assert_allclose(proj.height[high_cells], 0.03)
    np.testing.assert_allclose(proj.height[occ & ~high_cells], 0.01)
    assert np.all(proj.winner[high_cells] >= 4000)
    # image_of reads the winner's value.
    img = proj.image_of(np.arange(len(pts), dtype=float))
    np.testing.assert_array_equal(img[occ], proj.winner[occ])
    assert np.all(np.isnan(img[~occ]))


@settings(max_examples=30, deadline=None)
@given(tilt=st.floats(0, 1.2), yaw=st.floats(-3.2, 3.2), seed=st.integers(0, 2**31),
       cell=st.floats(0.002, 0.02))
def test_pixels_and_world_points_round_trip(tilt, yaw, seed, cell):
    rng = np.random.default_rng(seed)
    F = _tilted_frame(tilt, yaw)
    origin = rng.uniform(-1, 1, 3)
    ab = rng.uniform(-0.3, 0.3, (500, 2))
    h = rng.uniform(0, 0.05, 500)
    pts = origin + ab @ F[:2] + np.outer(h, F[2])
    proj = mut.project_to_plane(pts, origin, F[2], cell)
    px = proj.world_to_pixel(pts)
    np.testing.assert_array_equal(np.floor(px + 0.5).astype(int), proj.point_pixel)
    back = proj.pixel_to_world(px, h)
    np.testing.assert_allclose(back, pts, atol=1e-9)
    # u and v lie in the plane, with the normal completing a right-handed frame.
    np.testing.assert_allclose(np.cross(proj.u, proj.v), proj.normal, atol=1e-12)


@pytest.mark.parametrize("width_m", [0.03, 0.047, 0.08])
def test_band_mask_of_a_strip_of_known_width_has_that_width(width_m):
    """Points on a tilted plane whose descriptor is inside the eq. 8 band on a strip of
    known width: the thresholded mask has that width within one cell (median over the
    rows; a row is off by less than two, as each cell shows one point somewhere in it)."""
    cell = 0.005
    F = _tilted_frame(0.3, 0.4)
    rng = np.random.default_rng(int(width_m * 1000))
    ab = rng.uniform(-0.2, 0.2, (200_000, 2))
    pts = ab @ F[:2] + np.outer(rng.uniform(0, 1e-4, len(ab)), F[2])
    value = np.where(np.abs(ab[:, 0]) < width_m / 2, 0.7, 1.0)
    proj = mut.project_to_plane(pts, np.zeros(3), F[2], cell, u_hint=F[0])
    garment = mut.close_garment_mask(proj.occupancy, 5, 11)
    band = mut.wrinkle_band(proj.image_of(value), garment, 0.4, 0.95)
    rows = np.flatnonzero(garment.sum(axis=1) > garment.shape[1] // 2)
    widths = band[rows].sum(axis=1)
    assert len(rows) > 40
    assert abs(np.median(widths) - width_m / cell) <= 1.0, (widths, width_m / cell)
    assert abs(np.mean(widths) - width_m / cell) <= 0.5, (widths, width_m / cell)
    assert np.all(np.abs(widths - width_m / cell) < 2.0), (widths, width_m / cell)


def test_closing_fills_gaps_and_drops_the_border():
    mask = np.zeros((60, 80), bool)
    mask[10:50, 10:70] = True
    mask[30, 40] = False  # a gap of the discretisation
    mask[20:22, 30] = False
    out = mut.close_garment_mask(mask, 5, 11)
    assert out[30, 40] and out[20, 30]
    # Border removed by about (11 − 5) / 2 = 3 pixels on each side.
    rows = np.flatnonzero(out.any(axis=1))
    cols = np.flatnonzero(out.any(axis=0))
    assert rows[0] - 10 in (2, 3, 4) and 49 - rows[-1] in (2, 3, 4)
    assert cols[0] - 10 in (2, 3, 4) and 69 - cols[-1] in (2, 3, 4)
    assert not out[:10].any() and not out[:, :10].any()
    # A mask touching the image edge is eroded from the edge too.
    full = mut.close_garment_mask(np.ones((30, 30), bool), 5, 11)
    assert not full[0].any() and full[15, 15]


def test_eq8_band_is_open_and_ignores_nan():
    d = np.array([[0.4, 0.41, 0.94, 0.95, np.nan, 0.2, 1.0]])
    m = np.ones_like(d, bool)
    np.testing.assert_array_equal(mut.wrinkle_band(d, m, 0.4, 0.95),
                                  [[False, True, True, False, False, False, False]])
    m[0, 1] = False
    assert not mut.wrinkle_band(d, m, 0.4, 0.95)[0, 1]
    with pytest.raises(ValueError):
        mut.wrinkle_band(d, m[:, :3], 0.4, 0.95)


def test_regions_are_ranked_by_area_and_the_largest_is_selected():
    m = np.zeros((20, 20), bool)
    m[1:3, 1:3] = True  # 4 px
    m[10:15, 5:7] = True  # 10 px
    m[16, 16] = m[17, 17] = True  # 2 px, diagonal: one 8-connected region
    labels, areas = mut.label_regions(m)
    np.testing.assert_array_equal(areas, [10, 4, 2])
    assert labels[12, 5] == 1 and labels[1, 1] == 2 and labels[17, 17] == 3
    np.testing.assert_array_equal(mut.largest_region(m), labels == 1)
    labels, areas = mut.label_regions(m, min_region_px=5)
    np.testing.assert_array_equal(areas, [10])
    assert not mut.largest_region(m, min_region_px=11).any()


def test_contour_distance_is_distance_to_the_outer_contour():
    m = np.zeros((21, 41), bool)
    m[1:20, 1:40] = True
    m[10, 20] = False  # an inner hole is not the outer contour
    d = mut.contour_distance(m)
    assert d[10, 1] == 1.0 and d[1, 20] == 1.0
    assert d[10, 20] == 10.0 and d[0, 0] == 0.0


def test_projection_input_checks():
    with pytest.raises(ValueError):
        mut.project_to_plane(np.zeros((0, 3)), np.zeros(3), (0, 0, 1))
    with pytest.raises(ValueError, match="NaN"):
        mut.project_to_plane(np.array([[np.nan, 0, 0]]), np.zeros(3), (0, 0, 1))
    with pytest.raises(ValueError, match="too large"):
        mut.project_to_plane(np.array([[0, 0, 0], [1000.0, 1000.0, 0]]), np.zeros(3),
                             (0, 0, 1), 0.005)
    with pytest.raises(ValueError):
        mut.ProjectionParams(wild_low=0.9, wild_high=0.5)

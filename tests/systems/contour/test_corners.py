"""Curvature θ_i (Osawa 2014 eq. 4) and corner edges (§4.1) on traced outlines."""

from __future__ import annotations

import numpy as np
import pytest

from systems.contour import corners as mut

from .synthetic import circle, rectangle, traced_outline, triangle_460_330_330

S = 0.075e-3  # the paper's resolution, m/px


def _turns_deg(vertices):
    """Deflection angles of a clockwise polygon (y up): 180° − the interior angle."""
    v = np.asarray(vertices)
    a = np.roll(v, 1, axis=0) - v
    b = np.roll(v, -1, axis=0) - v
    cos = np.sum(a * b, axis=1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    return 180.0 - np.degrees(np.arccos(cos))


@pytest.mark.parametrize("varsigma", [50, 200])
@pytest.mark.parametrize("rotation_deg", [0.0, 17.0, 45.0])
def test_square_has_four_right_angle_corners_at_its_vertices(varsigma, rotation_deg):
    pts, vert = traced_outline(rectangle(0.23, 0.23), S, rotation_deg)
    found = mut.detect_corners(pts, mut.CornerParams(varsigma_px=varsigma), closed=True)
    assert found.count == 4
    np.testing.assert_allclose(np.degrees(found.theta_rad), 90.0, atol=2.0)
    dist = np.linalg.norm(found.points[:, None] - vert[None], axis=2)
    assert np.all(dist.min(axis=1) <= 3.0)  # px
    assert sorted(dist.argmin(axis=1)) == [0, 1, 2, 3]  # one corner per vertex


@pytest.mark.parametrize("varsigma", [50, 200])
def test_triangle_460_330_330(varsigma):
    tri = triangle_460_330_330()
    pts, vert = traced_outline(tri, S, rotation_deg=10.0)
    found = mut.detect_corners(pts, mut.CornerParams(varsigma_px=varsigma), closed=True)
    assert found.count == 3
    dist = np.linalg.norm(found.points[:, None] - vert[None], axis=2)
    nearest = dist.argmin(axis=1)
    assert sorted(nearest) == [0, 1, 2] and np.all(dist.min(axis=1) <= 3.0)
    # Deflections 180° − interior: 134.2°, 91.6° (apex), 134.2°.
    np.testing.assert_allclose(np.degrees(found.theta_rad), _turns_deg(vert)[nearest],
                               atol=2.0)


def test_rectangle_230_215():
    pts, _ = traced_outline(rectangle(), S, rotation_deg=-8.0)
    found = mut.detect_corners(pts, mut.CornerParams(), closed=True)
    assert found.count == 4
    np.testing.assert_allclose(np.degrees(found.theta_rad), 90.0, atol=2.0)


@pytest.mark.parametrize("varsigma", [50, 200])
def test_circle_180_has_no_corner(varsigma):
    pts, _ = traced_outline(circle(0.18), S)
    theta = mut.curvature(pts, varsigma, closed=True)
    # A convex curve never turns left; on average θ_i is the turn over ς of n steps, 2πς/n,
    # and at most well below 30° (Ø180 mm at 0.075 mm/px).
    assert np.nanmin(theta) >= 0 and np.nanmax(theta) < np.radians(30)
    assert np.mean(theta) == pytest.approx(2 * np.pi * varsigma / len(pts), rel=0.01)
    found = mut.detect_corners(pts, mut.CornerParams(varsigma_px=varsigma), closed=True)
    assert found.count == 0 and "no θ_i in [30°, 150°]" in found.reason


def test_curvature_of_lines_and_known_turns():
    line = np.stack([np.arange(100.0), 0.5 * np.arange(100.0)], 1)
    th = mut.curvature(line, 10)
    assert np.all(np.isnan(th[:10])) and np.all(np.isnan(th[-10:]))
    np.testing.assert_allclose(th[10:-10], 0.0, atol=1e-12)
    # A right turn (clockwise) of 60° at index 50; a left turn is negative.
    a = np.radians(-60)
    right = np.vstack([np.stack([np.arange(-50.0, 0), np.zeros(50)], 1),
                       np.arange(0, 50.0)[:, None] * [np.cos(a), np.sin(a)]])
    th = mut.curvature(right, 20)
    assert np.degrees(th[50]) == pytest.approx(60.0)
    assert np.degrees(mut.curvature(right * [1, -1], 20)[50]) == pytest.approx(-60.0)
    # A turn through ±180° (a spike back along itself) is resolved by atan2, not ATAN.
    back = np.vstack([np.stack([np.arange(-50.0, 0), np.zeros(50)], 1),
                      np.stack([-np.arange(1.0, 50.0) * 0.999, np.arange(1.0, 50.0) * 0.04], 1)])
    assert abs(np.degrees(mut.curvature(back, 20)[50])) > 170


def test_window_keeps_the_highest_of_close_corners():
    def two_turns(gap):
        seg1 = np.stack([np.arange(-100.0, 0), np.zeros(100)], 1)
        a1, a2 = np.radians(-40), np.radians(-40 - 50)
        seg2 = np.arange(1, gap + 1.0)[:, None] * [np.cos(a1), np.sin(a1)]
        seg3 = seg2[-1] + np.arange(1, 101.0)[:, None] * [np.cos(a2), np.sin(a2)]
        return np.vstack([seg1, [[0, 0]], seg2, seg3])

    params = mut.CornerParams(varsigma_px=10, window_px=50)
    near = mut.detect_corners(two_turns(30), params)
    assert near.count == 1 and np.degrees(near.theta_rad[0]) == pytest.approx(50, abs=1)
    far = mut.detect_corners(two_turns(80), params)
    assert far.count == 2
    np.testing.assert_allclose(np.degrees(far.theta_rad), [40, 50], atol=1)
    assert far.indices[1] - far.indices[0] == pytest.approx(80, abs=1)


def test_averaging_alpha_suppresses_false_corners_on_a_rough_edge():
    rng = np.random.default_rng(0)
    x = np.arange(600.0)
    rough = np.stack([x, np.round(rng.normal(0, 1.0, x.size))], 1)  # ±1 px jitter
    sharp = mut.CornerParams(varsigma_px=3, alpha_px=0, theta_min_deg=30, window_px=10)
    smooth = mut.CornerParams(varsigma_px=3, alpha_px=3, theta_min_deg=30, window_px=10)
    assert mut.detect_corners(rough, sharp).count > 5
    assert mut.detect_corners(rough, smooth).count < mut.detect_corners(rough, sharp).count
    # Averaging leaves a true corner where it is.
    pts, _ = traced_outline(rectangle(0.05, 0.05), S)
    a = mut.detect_corners(pts, mut.CornerParams(varsigma_px=100), closed=True)
    b = mut.detect_corners(pts, mut.CornerParams(varsigma_px=100, alpha_px=5), closed=True)
    assert a.count == b.count == 4
    np.testing.assert_allclose(b.points, a.points, atol=3)


def test_nothing_found_and_bad_inputs():
    assert "too short" in mut.detect_corners(np.zeros((10, 2)) + np.arange(10)[:, None],
                                             mut.CornerParams(varsigma_px=50)).reason
    assert mut.detect_corners(np.zeros((0, 2))).reason == "empty contour"
    with pytest.raises(ValueError, match=r"points must be an \(n, 2\) array"):
        mut.detect_corners(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="NaN"):
        mut.curvature(np.full((5, 2), np.nan), 1)
    with pytest.raises(ValueError, match="varsigma_px"):
        mut.CornerParams(varsigma_px=0)
    with pytest.raises(ValueError, match="theta_min_deg"):
        mut.CornerParams(theta_min_deg=160)
    with pytest.raises(ValueError, match="params must be a CornerParams"):
        mut.detect_corners(np.zeros((5, 2)), params=3)

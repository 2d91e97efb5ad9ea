"""Local contour image processing (Osawa 2014 §3.3) on synthetic finger images."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from systems.contour import corners as corners_mod
from systems.contour import local_image as mut

from .synthetic import BRIGHT, DARK, half_plane_c, render, render_rows

CAM = mut.FingerCameraGeometry()
PARAMS = mut.LocalImageParams()
H, W = CAM.height_px, CAM.width_px
MARGIN = PARAMS.axis_margin_px


def _expected_g_h(row: float, cam: mut.FingerCameraGeometry = CAM) -> float:
    """g_h of a contour pixel in ``row``: the fingertip line is fingertip_offset_m below the
    image centre (independent of the code's helper)."""
    return cam.fingertip_offset_m - (row - (cam.height_px - 1) / 2) * cam.m_per_px_row


def _check_consistent(lc: mut.LocalContour) -> None:
    p = lc.points_px.astype(int)
    assert np.abs(np.diff(p, axis=0)).max() <= 1  # 8-connected pixel row
    np.testing.assert_array_equal(mut.freeman_chain(p), lc.chain)
    assert 0 <= lc.k_index < lc.m_index < len(p)


@pytest.mark.parametrize("row", [150, 300, 437])
def test_straight_edge_gives_straight_chain_and_grip_depth(row):
    rng = np.random.default_rng(row)
    lc = mut.extract_local_contour(render_rows(lambda c: np.full_like(c, row), CAM, rng))
    assert lc.ok, lc.reason
    _check_consistent(lc)
    assert np.all(lc.points_px[:, 0] == row)
    assert np.all(lc.segment_chain == 0)  # due east, one code per column
    np.testing.assert_array_equal(lc.P_k_px, [row, MARGIN])
    np.testing.assert_array_equal(lc.P_m_px, [row, W - 1 - MARGIN])
    assert len(lc.segment_chain) == W - 1 - 2 * MARGIN
    assert lc.entry_edge == "left" and lc.exit_edge == "right" and lc.m_at_axis_end
    assert lc.grip_depth_m == pytest.approx(_expected_g_h(row), abs=1e-12)
    # P_k, P_m in Σ_c: x_c up from the centre, y_c right of it.
    np.testing.assert_allclose(lc.P_k_c, [((H - 1) / 2 - row) * 0.075e-3,
                                          (MARGIN - (W - 1) / 2) * 0.075e-3])
    assert lc.threshold_gray > DARK and lc.threshold_gray < BRIGHT


@pytest.mark.parametrize("rise_px", [-90, -13, 7, 120])
def test_inclined_edge(rise_px):
    rng = np.random.default_rng(abs(rise_px))
    r0 = 240.0

    def line(c):
        return r0 - rise_px * c / (W - 1)

    lc = mut.extract_local_contour(render_rows(line, CAM, rng, noise=10.0))
    assert lc.ok, lc.reason
    _check_consistent(lc)
    seg = lc.segment_chain
    up = rise_px > 0
    assert set(np.unique(seg)) <= ({0, 1, 2} if up else {0, 7, 6})
    # Net rise of the segment = the line's rise between the two columns (±1 px).
    dk = lc.P_m_px - lc.P_k_px
    assert dk[1] == W - 1 - 2 * MARGIN
    expected_rows = np.ceil(line(np.array([lc.P_k_px[1], lc.P_m_px[1]])) - 1e-9)
    assert abs(lc.P_k_px[0] - expected_rows[0]) <= 1
    assert abs(lc.P_m_px[0] - expected_rows[1]) <= 1
    # Every contour pixel is the top cloth pixel of its column (or on the vertical run).
    cols = lc.points_px[:, 1]
    top = np.ceil(line(cols.astype(float)) - 1e-9)
    steep_extra = int(np.ceil(abs(rise_px) / (W - 1))) + 1
    assert np.all(np.abs(lc.points_px[:, 0] - top) <= steep_extra)
    # g_h at the centre column.
    c_axis = CAM.grip_axis_col
    assert lc.points_px[lc.grip_index, 1] == c_axis
    assert lc.grip_depth_m == pytest.approx(_expected_g_h(np.ceil(line(c_axis) - 1e-9)),
                                            abs=1.5 * CAM.m_per_px_row)


def test_curved_edge_follows_the_arc():
    rng = np.random.default_rng(3)
    R_px, c_row, c_col = 900.0, 1150.0, 300.0  # a convex arc across the image

    def arc(c):
        return c_row - np.sqrt(R_px**2 - (c - c_col) ** 2)

    lc = mut.extract_local_contour(render_rows(arc, CAM, rng))
    assert lc.ok, lc.reason
    _check_consistent(lc)
    d = np.hypot(lc.points_px[:, 0] - c_row, lc.points_px[:, 1] - c_col)
    assert np.all(np.abs(d - R_px) <= 1.5)
    # The arc's top is at col 300: rows decrease then increase along the trace.
    i_top = int(np.argmin(lc.points_px[:, 0]))
    assert abs(lc.points_px[i_top, 1] - c_col) <= 25


def test_corner_in_view_exits_toward_the_fingertips_and_measures_90_degrees():
    rng = np.random.default_rng(4)
    corner = np.array([200, 420])  # [row, col]
    img = np.full((H, W), BRIGHT, np.float64)
    img[corner[0]:, : corner[1] + 1] = DARK
    img = np.clip(img + rng.normal(0, 8, img.shape), 0, 255).astype(np.uint8)
    lc = mut.extract_local_contour(img)
    assert lc.ok, lc.reason
    _check_consistent(lc)
    assert lc.entry_edge == "left" and lc.exit_edge == "bottom"
    assert not lc.m_at_axis_end
    assert lc.P_m_px[0] == H - 2  # last border pixel before the image frame
    assert lc.P_m_px[1] == corner[1]
    # Curvature (eq. 4) on the local pixel row: one corner of 90° ± 2° at the corner pixel.
    p = lc.points_px
    xy = np.stack([p[:, 1], -p[:, 0]], 1).astype(float)  # frame D: x right, y up
    found = corners_mod.detect_corners(xy, corners_mod.CornerParams(varsigma_px=50))
    assert found.count == 1
    assert np.degrees(found.theta_rad[0]) == pytest.approx(90.0, abs=2.0)
    np.testing.assert_allclose(p[found.indices[0]], corner, atol=2)


def test_rgba_and_grey_give_the_same_contour():
    rng = np.random.default_rng(5)
    cloth = half_plane_c([-0.004, 0.0], np.radians(12))
    rgba = render(cloth, CAM, np.random.default_rng(5), rgba=True)
    a = mut.extract_local_contour(rgba)
    b = mut.extract_local_contour(rgba[:, :, 0].copy())
    c = mut.extract_local_contour(rgba[:, :, :3].astype(np.float32))
    assert a.ok and b.ok and c.ok
    for other in (b, c):
        np.testing.assert_array_equal(a.points_px, other.points_px)
        np.testing.assert_array_equal(a.chain, other.chain)
    del rng


def test_largest_region_is_kept_and_noise_blobs_ignored():
    rng = np.random.default_rng(6)
    clean = render_rows(lambda c: np.full_like(c, 330), CAM, rng, noise=4)
    noisy = clean.copy()
    for r, c in [(40, 40), (100, 500), (200, 300), (60, 320)]:  # dark specks on the panel
        cv2.circle(noisy, (c, r), 6, DARK, -1)
    a, b = mut.extract_local_contour(clean), mut.extract_local_contour(noisy)
    assert a.ok and b.ok
    np.testing.assert_array_equal(a.points_px, b.points_px)
    assert b.region_area_px == a.region_area_px


@pytest.mark.parametrize(
    ("image", "reason"),
    [
        (np.full((H, W), BRIGHT, np.uint8), "no cloth"),
        (np.full((H, W), DARK, np.uint8), "cloth fills the whole view"),
        (np.zeros((0, 0), np.uint8), "empty image"),
        (np.zeros((0, W, 4), np.uint8), "empty image"),
        (np.full((H, W), np.nan), "non-finite"),
    ],
)
def test_uniform_empty_and_nan_images_are_lost(image, reason):
    if image.size and image.dtype == np.uint8:
        rng = np.random.default_rng(7)
        image = np.clip(image + rng.normal(0, 8, image.shape), 0, 255).astype(np.uint8)
    lc = mut.extract_local_contour(image)
    assert not lc.ok
    assert reason in lc.reason
    assert len(lc.chain) == 0 and len(lc.points_px) == 0 and lc.grip_depth_m is None


def test_some_nan_pixels_are_lost():
    img = render_rows(lambda c: np.full_like(c, 300), CAM, np.random.default_rng(8))
    img = img.astype(np.float64)
    img[10, 10] = np.nan
    lc = mut.extract_local_contour(img)
    assert not lc.ok and "1 non-finite" in lc.reason


def test_cloth_filling_the_view_around_a_bright_hole_is_lost():
    img = np.full((H, W), DARK, np.uint8)
    cv2.circle(img, (320, 240), 60, BRIGHT, -1)  # a gap in the weave, not an edge
    lc = mut.extract_local_contour(img)
    assert not lc.ok and "fills the whole view" in lc.reason


def test_cloth_island_and_speck_are_lost():
    img = np.full((H, W), BRIGHT, np.uint8)
    cv2.circle(img, (320, 240), 100, DARK, -1)
    lc = mut.extract_local_contour(img)
    assert not lc.ok and "does not reach the image border" in lc.reason
    img = np.full((H, W), BRIGHT, np.uint8)
    img[H - 8:, 300:310] = DARK  # 80 px at the fingertip border
    lc = mut.extract_local_contour(img)
    assert not lc.ok and "largest dark region 80 px" in lc.reason


def test_bad_inputs_raise_value_errors_naming_the_problem():
    with pytest.raises(ValueError, match="image must be"):
        mut.extract_local_contour(np.zeros(10))
    with pytest.raises(ValueError, match="channels"):
        mut.extract_local_contour(np.zeros((H, W, 5), np.uint8))
    with pytest.raises(ValueError, match=r"params\.camera expects 480×640"):
        mut.extract_local_contour(np.zeros((100, 100), np.uint8))
    with pytest.raises(ValueError, match="dtype"):
        mut.extract_local_contour(np.zeros((H, W), dtype=object))
    with pytest.raises(ValueError, match="numpy array"):
        mut.extract_local_contour([[0, 1], [2, 3]])
    with pytest.raises(ValueError, match="params must be"):
        mut.extract_local_contour(np.zeros((H, W), np.uint8), params=CAM)
    with pytest.raises(ValueError, match="m_per_px_col"):
        mut.FingerCameraGeometry(m_per_px_col=0.0)
    with pytest.raises(ValueError, match="axis_margin_px"):
        mut.LocalImageParams(axis_margin_px=0)
    with pytest.raises(ValueError, match="not consecutive"):
        mut.freeman_chain(np.array([[0, 0], [0, 2]]))


def test_field_of_view_geometry():
    cam = mut.FingerCameraGeometry.from_field_of_view()
    assert cam.m_per_px_col == pytest.approx(0.097 / 640)
    assert cam.m_per_px_row == pytest.approx(0.047 / 480)
    rc = np.array([[10.0, 600.0], [479.0, 0.0]])
    np.testing.assert_allclose(cam.c_to_px(cam.px_to_c(rc)), rc)


@settings(max_examples=40, deadline=None)
@given(offset=st.floats(-0.02, 0.02), tilt_deg=st.floats(-35, 35),
       noise=st.floats(0, 20), seed=st.integers(0, 2**16))
@example(offset=0.018475095898894584, tilt_deg=2.0, noise=0.0, seed=0)  # an 8.8 mm chord
def test_random_edges_give_consistent_contours_or_lost(offset, tilt_deg, noise, seed):
    rng = np.random.default_rng(seed)
    img = render(half_plane_c([offset, 0.0], np.radians(tilt_deg)), CAM, rng, noise=noise)
    lc = mut.extract_local_contour(img)
    if not lc.ok:
        assert lc.reason
        return
    _check_consistent(lc)
    # Contour pixels lie on the line (cv2.fillPoly also fills pixels the edge only touches).
    pc = CAM.px_to_c(lc.points_px)
    t = np.radians(tilt_deg)
    n = np.array([np.cos(t), -np.sin(t)])
    dist = (pc - [offset, 0.0]) @ n / CAM.m_per_px_row
    assert np.all(np.abs(dist) <= 2.0)
    # A straight edge does not bend. Its pixels stray up to half a pixel δ from the line, and
    # a least-squares parabola over a chord of length L bends by 2aL ≤ 23.1 δ / L for such a
    # staircase (360 δ ∫₀¹ |x² − x + 1/6| dx / L): 1.4° at the full 47.5 mm width, 7.2° at
    # 9 mm (Hypothesis found 0.74° at 8.8 mm). Chords of 30 mm and more are held to 0.5°
    # (the worst of 1478 random edges of that length: 0.1°).
    seg = CAM.px_to_c(lc.points_px[lc.k_index:lc.m_index + 1])
    chord_m = float(np.hypot(*(seg[-1] - seg[0])))
    staircase = 23.1 * 0.5 * CAM.m_per_px_row / chord_m
    assert abs(lc.chord_turn_rad) < (np.radians(0.5) if chord_m >= 0.03 else
                                     max(np.radians(0.5), staircase))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**16), blobs=st.integers(0, 6))
def test_arbitrary_images_never_crash(seed, blobs):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (H, W), dtype=np.uint8) if blobs == 0 else \
        np.full((H, W), BRIGHT, np.uint8)
    for _ in range(blobs):
        cv2.circle(img, (int(rng.integers(0, W)), int(rng.integers(0, H))),
                   int(rng.integers(5, 300)), DARK, -1)
    lc = mut.extract_local_contour(img)
    if lc.ok:
        _check_consistent(lc)
    else:
        assert lc.reason

"""One tracing cycle with corners and regrasps (Osawa 2014 §3.2–3.3, §4.1), the kinematic
trace and the finger view renderer."""

from __future__ import annotations

import numpy as np
import pytest

from systems.contour import tracing_cycle as mut
from systems.contour.acquisition import acquire_shape, osawa_outline
from systems.contour.finger_view import PinholeIntrinsics, render_flat_cloth
from systems.contour.kinematic_trace import AXIS_MARGIN_PX, station_camera, trace_outline
from systems.contour.local_image import LocalImageParams, extract_local_contour
from systems.contour.tracing_law import TracingParams

GEOMETRY, K = station_camera()
LOCAL = LocalImageParams(camera=GEOMETRY, axis_margin_px=AXIS_MARGIN_PX)
X_REF = TracingParams().g_h_ref_m - GEOMETRY.fingertip_offset_m  # ^c x of the edge at g_h^ref


def _image(poly_c, noise=4.0, seed=0):
    """The finger image of a cloth polygon given in Σ_c (x_c toward the palm, y_c along the
    tracing direction), the cloth at the working distance."""
    X = np.eye(4)
    X[:2, :2] = [[0.0, 1.0], [-1.0, 0.0]]  # (x_c, y_c) → (x_C, y_C) = (y_c, −x_c)
    X[2, 3] = GEOMETRY.working_distance_m
    return render_flat_cloth(np.asarray(poly_c, float), X, K,
                             np.random.default_rng(seed), noise)


def _corner_c(corner_y, turn_deg):
    """Cloth below an edge at the reference depth that turns clockwise by ``turn_deg``
    toward the fingertips at ^c y = ``corner_y``."""
    t = np.radians(turn_deg)
    b = np.array([X_REF, corner_y])
    c = b + 0.3 * np.array([-np.sin(t), np.cos(t)])
    return np.array([[X_REF, -0.3], b, c, c - np.array([0.4, 0.4]), [X_REF - 0.5, -0.3]])


def test_straight_edge_is_traced_not_a_corner():
    lc = extract_local_contour(_image([[X_REF, -1], [X_REF, 1], [-1, 1], [-1, -1]]), LOCAL)
    d = mut.plan_cycle(lc, GEOMETRY)
    assert d.kind == "trace" and d.command.ok
    assert np.all(d.chain == 0)  # straight east along the image row
    assert d.start_index == lc.k_index and d.end_index == lc.m_index


@pytest.mark.parametrize("turn_deg", [90.0, 134.2])
def test_corner_in_the_pinch_is_found_with_its_angle_and_regrasped(turn_deg):
    lc = extract_local_contour(_image(_corner_c(0.004, turn_deg)), LOCAL)
    d = mut.plan_cycle(lc, GEOMETRY)
    assert d.kind == "corner"
    assert np.degrees(d.corner_theta_rad) == pytest.approx(turn_deg, abs=2.5)
    np.testing.assert_allclose(GEOMETRY.px_to_c(d.corner_px), [X_REF, 0.004], atol=0.4e-3)
    # The regrasp motion puts the corner at the y_c axis start, at the reference depth,
    # and turns the hand by θ.
    assert d.command.turn_rad == pytest.approx(d.corner_theta_rad)
    np.testing.assert_allclose(d.resume_px[1], lc.P_k_px[1], atol=0.5)
    assert GEOMETRY.grip_depth_of_row(d.resume_px[0]) == pytest.approx(
        TracingParams().g_h_ref_m, abs=1e-9)


def test_lost_contour_stops_with_the_reason():
    bright = np.full((480, 640), 225, np.uint8)
    d = mut.plan_cycle(extract_local_contour(bright, LOCAL), GEOMETRY)
    assert d.kind == "stop" and "no cloth" in d.reason and not d.command.ok
    dark = np.full((480, 640), 30, np.uint8)
    d = mut.plan_cycle(extract_local_contour(dark, LOCAL), GEOMETRY)
    assert d.kind == "stop" and "fills" in d.reason
    assert len(d.chain) == 0
    with pytest.raises(ValueError, match="contour must be a LocalContour"):
        mut.plan_cycle("image", GEOMETRY)


def test_kinematic_trace_of_the_rectangle_closes_with_four_corners():
    tr = trace_outline(osawa_outline("rectangle"))
    assert tr.closed, tr.reason
    assert tr.regrasps == 4  # the start lies mid-side, so all four corners are passed
    acq = acquire_shape(tr.points_m)
    assert acq.ok and acq.corners_detected == 4
    np.testing.assert_allclose(np.sort(acq.raw.side_lengths_m), [0.215, 0.215, 0.23, 0.23],
                               atol=1e-3)
    assert np.median(tr.local_image_times_s) < 0.05


def test_renderer_rejects_cloth_behind_the_camera_and_bad_outlines():
    X = np.eye(4)
    with pytest.raises(ValueError, match="behind the camera"):
        render_flat_cloth(np.array([[0, 0], [1, 0], [0, 1.0]]), X, K)
    with pytest.raises(ValueError, match="outline_P must be"):
        render_flat_cloth(np.zeros((2, 2)), X, K)
    with pytest.raises(ValueError, match="fx must be positive"):
        PinholeIntrinsics(640, 480, 0.0, 1.0, 320, 240)

"""Tracing motions (Osawa 2014 §3.2, eqs. 1–3) and chain-code joining (§3.3)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from systems.contour import tracing_law as mut
from systems.contour.local_image import (
    FingerCameraGeometry,
    LocalContour,
    LocalImageParams,
    extract_local_contour,
    freeman_chain,
)

from .synthetic import BRIGHT, DARK, half_plane_c, render, rot, world_to_c

CAM = FingerCameraGeometry()
H, W = CAM.height_px, CAM.width_px


def _body_twist_in_c(cmd: mut.TracingCommand) -> tuple[float, np.ndarray]:
    """(ω, v) about / along Σ_c from V_C = [ω_C; v_C] (C = Drake camera frame)."""
    return cmd.V_C[2], np.array([-cmd.V_C[4], cmd.V_C[3]])


def simulate(cloth_w, params, cycles, seed=0, camera=CAM, margin=3, substeps=40):
    """Kinematic tracing: the camera pose (o, β) in the plane W follows the commanded body
    twist exactly (midpoint integration), one finger image per cycle."""
    rng = np.random.default_rng(seed)
    o, beta = np.zeros(2), 0.0
    log = []
    for _ in range(cycles):
        lc = extract_local_contour(render(world_to_c(cloth_w, o, beta), camera, rng),
                                   LocalImageParams(camera=camera, axis_margin_px=margin))
        cmd = mut.tracing_command(lc, params)
        log.append((lc, cmd, o.copy(), beta))
        if not cmd.ok:
            break
        w, v = _body_twist_in_c(cmd)
        dt = params.cycle_s / substeps
        for _ in range(substeps):
            o = o + rot(beta + 0.5 * w * dt) @ v * dt
            beta += w * dt
    return log


def test_aligned_edge_command_is_eq1_plus_eq2():
    lc = extract_local_contour(render(half_plane_c([-0.006, 0.0], 0.0), CAM,
                                      np.random.default_rng(0)))
    params = mut.TracingParams()
    cmd = mut.tracing_command(lc, params)
    assert cmd.ok and cmd.turn_rad == 0.0
    r1 = np.array([lc.grip_depth_m - params.g_h_ref_m, 0.0, 0.0])  # eq. 1
    r2 = np.array([*(lc.P_m_c - lc.P_k_c), 0.0])  # eq. 2
    np.testing.assert_allclose(cmd.r_c, r1 + r2, atol=1e-15)
    assert cmd.grip_depth_error_m == pytest.approx(r1[0])
    # Camera frame C: x_C = y_c, y_C = −x_c; constant over cycle_s.
    np.testing.assert_allclose(cmd.V_C, np.array([0, 0, 0, cmd.r_c[1], -cmd.r_c[0], 0])
                               / params.cycle_s)
    assert cmd.grip_width_m == params.grip_width_m > params.cloth_thickness_m  # eq. 3
    np.testing.assert_allclose(cmd.as_vector(), [*cmd.V_C, params.grip_width_m])


@pytest.mark.parametrize("tilt_deg", [0.0, 12.0, -25.0, 40.0])
@pytest.mark.parametrize("gain", [1.0, 0.5])
def test_straight_edge_g_h_converges_and_posture_aligns(tilt_deg, gain):
    params = mut.TracingParams(depth_gain=gain, posture_gain=gain)
    t = np.radians(tilt_deg)
    log = simulate(half_plane_c([0.004, 0.0], t, size_m=3.0), params, cycles=12,
                   seed=int(10 * gain + abs(tilt_deg)))
    assert all(c.ok for _, c, _, _ in log), [c.reason for _, c, _, _ in log]
    g = np.array([lc.grip_depth_m for lc, _, _, _ in log])
    assert abs(g[0] - params.g_h_ref_m) > 0.003  # starts 4 mm too deep
    px = CAM.m_per_px_row
    if gain == 1.0:  # one cycle, even while turning by up to 40°
        assert np.all(np.abs(g[1:] - params.g_h_ref_m) <= 4 * px)
    else:
        assert np.all(np.abs(g[-4:] - params.g_h_ref_m) <= 4 * px)
        assert abs(g[1] - g[0]) > 0.001  # half of the 4 mm error in the first cycle
    # The hand's heading converges to the edge's direction: β → −tilt.
    betas = np.array([b for _, _, _, b in log])
    assert betas[-1] == pytest.approx(-t, abs=np.radians(0.5))
    # And it moved along the edge, one image width (P_k → P_m) per cycle.
    along = log[-1][2] @ np.array([np.sin(t), np.cos(t)])
    span = (W - 1 - 2 * 3) * CAM.m_per_px_col
    assert along == pytest.approx((len(log) - 1) * span, rel=0.03)
    # The joined contour, with the dead-reckoned headings, is the straight edge.
    lcs = [lc for lc, _, _, _ in log]
    chain = mut.join_chain_codes(lcs)
    pts = mut.chain_to_points_m(chain, CAM, headings_rad=mut.segment_headings(lcs, betas))
    d = pts[-1] - pts[0]
    # D = (y_c, x_c): the edge's direction (sin t, cos t) in Σ_c is (cos t, sin t) in D.
    assert np.degrees(np.arctan2(d[1], d[0])) == pytest.approx(tilt_deg, abs=0.2)
    u = d / np.linalg.norm(d)
    off_line = (pts - pts[0]) @ np.array([-u[1], u[0]])
    assert np.abs(off_line).max() < 0.5e-3


@pytest.mark.parametrize(("radius_m", "camera", "margin"), [
    (0.09, CAM, 3),  # the paper's Ø180 mm circle at its 0.075 mm/px
    (0.15, CAM, 3),
    (0.09, FingerCameraGeometry.from_field_of_view(), 170),  # 97 mm field: shorter steps
])
def test_curved_edge_is_tracked(radius_m, camera, margin):
    params = mut.TracingParams()
    a = np.linspace(-np.pi, np.pi, 4000)
    # Disc centred below the camera so that its top edge starts 4 mm too deep.
    centre = np.array([0.004 - radius_m, 0.0])
    disc = centre + radius_m * np.stack([np.cos(a), -np.sin(a)], 1)
    log = simulate(disc, params, cycles=10, seed=2, camera=camera, margin=margin)
    assert all(c.ok for _, c, _, _ in log)
    g = np.array([lc.grip_depth_m for lc, _, _, _ in log])
    assert np.all(np.abs(g[1:] - params.g_h_ref_m) < 0.5e-3)
    # The pinch point stays on the edge: its distance from the centre is the radius.
    for lc, _, o, beta in log[1:]:
        grip_w = o + rot(beta) @ camera.px_to_c(lc.points_px[lc.grip_index])
        assert np.linalg.norm(grip_w - centre) == pytest.approx(radius_m, abs=0.5e-3)
    # It went round (clockwise seen from the camera), one step of P_k → P_m per cycle.
    travelled = sum(np.linalg.norm(lc.P_m_c - lc.P_k_c) for lc, _, _, _ in log[:-1])
    o_end = log[-1][2]
    arc = radius_m * (np.arctan2(o_end[1] - centre[1], o_end[0] - centre[0]) % (2 * np.pi))
    assert arc == pytest.approx(travelled, rel=0.05)


def _edge_image(rng):
    """A large panel image with a gently wavy cloth edge (cloth below)."""
    BH, BW = 1500, 2600
    big = np.full((BH, BW), BRIGHT, np.uint8)
    xs = np.arange(-5, BW + 6, dtype=float)
    ys = 750 + 0.08 * (xs - 1300) + 60 * np.sin(2 * np.pi * xs / 1100 + rng.uniform(0, 6))
    poly = np.concatenate([np.stack([xs, ys], 1), [[BW + 5, BH + 5], [-5, BH + 5]]])
    cv2.fillPoly(big, [np.round(poly * 16).astype(np.int32)], DARK, shift=4)
    return np.clip(big + rng.normal(0, 6, big.shape), 0, 255).astype(np.uint8), ys


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_joined_chain_of_overlapping_images_equals_one_big_image(seed):
    rng = np.random.default_rng(seed)
    big, ys = _edge_image(rng)
    # Image 1 at (r, c); each next image displaced by P_m − P_k (motion 2).
    r, c = int(ys[5 + 100 + W // 2]) - H // 2, 100
    lcs, offsets = [], []
    for _ in range(3):
        lc = extract_local_contour(big[r:r + H, c:c + W])
        assert lc.ok and lc.entry_edge == "left" and lc.m_at_axis_end, lc.reason
        lcs.append(lc)
        offsets.append(np.array([r, c]))
        dr, dc = lc.P_m_px - lc.P_k_px
        r, c = r + int(dr), c + int(dc)
    for j in range(1, 3):  # p_m^{j−1} = p_k^j in the big image's pixels
        np.testing.assert_array_equal(lcs[j - 1].P_m_px + offsets[j - 1],
                                      lcs[j].P_k_px + offsets[j])
    joined = mut.join_chain_codes(lcs)
    # The big image's own border, clockwise, from image 1's P_k to image 3's P_m.
    _, binary = cv2.threshold(big, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
    mask = (labels == 1 + np.argmax(stats[1:, cv2.CC_STAT_AREA])).astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    ring = max(contours, key=len)[::-1, 0, ::-1]
    start = lcs[0].P_k_px + offsets[0]
    end = lcs[-1].P_m_px + offsets[-1]
    ring = np.roll(ring, -int(np.flatnonzero((ring == start).all(1))[0]), axis=0)
    i_end = int(np.flatnonzero((ring == end).all(1))[0])
    np.testing.assert_array_equal(joined, freeman_chain(ring[: i_end + 1]))
    # Mapped back to pixels from the start, the joined chain retraces the big border.
    np.testing.assert_array_equal(mut.chain_to_pixels(joined, start), ring[: i_end + 1])


def test_chain_to_points_m_scales_and_turns():
    cam = FingerCameraGeometry.from_field_of_view()
    chain = np.array([0, 0, 2, 2, 2, 1], np.uint8)  # E, E, N, N, N, NE
    p = mut.chain_to_points_m(chain, cam, start_m=(1.0, 2.0))
    sx, sy = cam.m_per_px_col, cam.m_per_px_row
    np.testing.assert_allclose(p[-1] - p[0], [3 * sx, 4 * sy])
    np.testing.assert_allclose(p[0], [1.0, 2.0])
    # A camera turned by +H about z_c sees a step turned by −H in D … so it maps back by +H
    # in Σ_c, i.e. −H in D: one east step imaged at H = 90° lies along −y_D.
    q = mut.chain_to_points_m(np.array([0], np.uint8), cam, headings_rad=[np.pi / 2])
    np.testing.assert_allclose(q[1], [0.0, -sx], atol=1e-15)
    pts = np.array([[5, 5], [5, 6], [4, 7], [3, 7], [3, 6], [4, 5], [5, 5]])
    np.testing.assert_array_equal(mut.chain_to_pixels(freeman_chain(pts), pts[0]), pts)


def test_se2_body_velocity_reaches_the_target():
    for beta, o in [(0.0, [0.01, 0.05]), (0.4, [-0.02, 0.03]), (-1e-8, [0.0, 0.1])]:
        w, v = mut.se2_body_velocity(beta, np.array(o), 2.0)
        p, b, dt = np.zeros(2), 0.0, 2.0 / 4000
        for _ in range(4000):
            p = p + rot(b + 0.5 * w * dt) @ v * dt
            b += w * dt
        assert b == pytest.approx(beta, abs=1e-12)
        np.testing.assert_allclose(p, o, atol=1e-9)


def test_lost_contour_stops_and_says_why():
    lc = extract_local_contour(np.full((H, W), BRIGHT, np.uint8))
    cmd = mut.tracing_command(lc)
    assert not cmd.ok and "lost contour" in cmd.reason and "no cloth" in cmd.reason
    assert np.all(cmd.V_C == 0) and np.all(cmd.r_c == 0)
    assert cmd.grip_width_m == mut.TracingParams().grip_width_m


def test_bad_inputs_raise_value_errors():
    with pytest.raises(ValueError, match=r"eq\. 3"):
        mut.TracingParams(grip_width_m=0.5e-3, cloth_thickness_m=0.89e-3)
    with pytest.raises(ValueError, match="stroke"):
        mut.TracingParams(grip_width_m=0.05)
    with pytest.raises(ValueError, match="cycle_s"):
        mut.TracingParams(cycle_s=0.0)
    with pytest.raises(ValueError, match="contour must be a LocalContour"):
        mut.tracing_command(np.zeros(3))
    ok = extract_local_contour(render(half_plane_c([0.0, 0.0], 0.0), CAM,
                                      np.random.default_rng(0)))
    with pytest.raises(ValueError, match=r"contours\[1\] is a lost contour"):
        mut.join_chain_codes([ok, LocalContour.lost("no cloth")])
    with pytest.raises(ValueError, match="sequence"):
        mut.join_chain_codes(ok)
    with pytest.raises(ValueError, match="Freeman codes"):
        mut.chain_to_points_m(np.array([0, 8]))
    with pytest.raises(ValueError, match="headings_rad"):
        mut.chain_to_points_m(np.array([0, 1]), headings_rad=[0.0])
    with pytest.raises(ValueError, match="start_rc"):
        mut.chain_to_pixels(np.array([0]), [1, 2, 3])
    with pytest.raises(ValueError, match="image_headings_rad"):
        mut.segment_headings([ok], [0.0, 1.0])
    assert len(mut.join_chain_codes([])) == 0

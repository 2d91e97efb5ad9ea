"""Algorithm 1 (wrinkle curves) and the step-4 grasp frame on constructed point sets."""

import math

import numpy as np
import pytest

from systems.grasp import wrinkles as mut

UP = np.array([0.0, 0.0, 1.0])


def band(angle, length=0.3, width=0.02, spacing=0.004, centre=(0.0, 0.0), height=0.05,
         rng=None):
    """Points of a straight high-entropy band (a wrinkle's area) in the z = height plane,
    entropy peaking on its centre line."""
    d = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-d[1], d[0]])
    s, t = np.meshgrid(np.arange(-length / 2, length / 2, spacing),
                       np.arange(-width / 2, width / 2 + 1e-9, spacing))
    xy = np.asarray(centre) + s.ravel()[:, None] * d + t.ravel()[:, None] * n
    z = height * np.exp(-0.5 * (t.ravel() / (width / 2)) ** 2)
    pts = np.column_stack([xy, z])
    if rng is not None:
        pts[:, :2] += rng.normal(0, 0.001, (pts.shape[0], 2))
    ent = np.exp(-0.5 * (t.ravel() / (width / 3)) ** 2) * (1 - 0.3 * np.abs(s.ravel()) / length)
    return pts, ent


def _axis_angle_deg(u, v):
    u = u[:2] / np.linalg.norm(u[:2])
    v = v[:2] / np.linalg.norm(v[:2])
    return math.degrees(math.acos(min(1.0, abs(float(u @ v)))))


@pytest.mark.parametrize("seed", range(6))
def test_curve_follows_a_band_of_random_direction(seed):
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, math.pi)
    pts, ent = band(angle, rng=rng)
    curves = mut.fit_wrinkle_curves(pts, ent)
    assert len(curves) == 1
    c = curves[0].points
    _, _, vt = np.linalg.svd(c[:, :2] - c[:, :2].mean(axis=0))
    assert _axis_angle_deg(vt[0], np.array([math.cos(angle), math.sin(angle)])) < 5.0
    # It spans most of the band (0.3 m) and stays on its centre line.
    extent = np.ptp(c[:, :2] @ np.array([math.cos(angle), math.sin(angle)]))
    assert extent > 0.2
    across = c[:, :2] @ np.array([-math.sin(angle), math.cos(angle)])
    assert np.abs(across).max() < 0.005
    # Grows from the global maximum, which is its seed.
    assert curves[0].seed_index == int(np.argmax(ent))


def test_two_wrinkles_two_curves_strongest_first():
    a, ea = band(0.3, centre=(0.0, 0.1))
    b, eb = band(1.6, centre=(0.0, -0.15), length=0.2)
    curves = mut.fit_wrinkle_curves(np.vstack([a, b]), np.concatenate([ea, 0.8 * eb]))
    assert len(curves) == 2
    assert np.all(curves[0].points[:, 1] > 0.0) and np.all(curves[1].points[:, 1] < -0.02)
    assert curves[0].seed_entropy > curves[1].seed_entropy
    for c, ang in zip(curves, (0.3, 1.6), strict=True):
        _, _, vt = np.linalg.svd(c.points[:, :2] - c.points[:, :2].mean(axis=0))
        assert _axis_angle_deg(vt[0], np.array([math.cos(ang), math.sin(ang)])) < 5.0


def test_isolated_points_give_no_curve():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.5, 0.5, (20, 3))  # ~ 0.35 m apart: no P_NN of 5 points
    assert mut.fit_wrinkle_curves(pts, rng.random(20)) == []
    assert mut.fit_wrinkle_curves(np.zeros((0, 3)), np.zeros(0)) == []


@pytest.mark.parametrize("angle_deg", [0.0, 37.0, 90.0, 151.0])
def test_grasp_frame_along_the_wrinkle(angle_deg):
    a = math.radians(angle_deg)
    t = np.linspace(-0.1, 0.1, 21)
    curve = np.column_stack([t * math.cos(a), t * math.sin(a), 0.05 + 0.02 * t])  # climbs
    pose = mut.wrinkle_pose(curve, UP)
    R = pose.rotation
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1)
    assert _axis_angle_deg(R[:, 0], np.array([math.cos(a), math.sin(a)])) < 0.5
    assert abs(R[2, 0]) < 1e-12 and abs(R[2, 1]) < 1e-12  # x and y in the ground plane
    assert np.allclose(R[:, 2], -UP)  # z = x × y: the vertical picking motion
    assert np.allclose(np.cross(R[:, 0], R[:, 1]), R[:, 2])
    assert pose.section == (0, 21)
    assert np.allclose(pose.position, curve[10])  # middle of the section, on the 3-D curve


def test_most_linear_section_of_an_l_shaped_curve():
    long_arm = np.column_stack([np.linspace(0, 0.2, 21), np.zeros(21)])
    short_arm = np.column_stack([np.full(8, 0.2), np.linspace(0.01, 0.08, 8)])
    curve = np.vstack([long_arm, short_arm])
    curve3 = np.column_stack([curve, np.zeros(len(curve))])
    pose = mut.wrinkle_pose(curve3, UP)
    a, b = pose.section
    assert a == 0 and 20 <= b <= 22
    assert abs(pose.rotation[1, 0]) < 0.02  # x along the long (x-direction) arm
    assert pose.position[0] == pytest.approx(0.1, abs=0.011)


def test_bad_inputs():
    with pytest.raises(ValueError, match="points"):
        mut.fit_wrinkle_curves(np.zeros((5, 2)), np.zeros(5))
    with pytest.raises(ValueError, match="step_m"):
        mut.CurveParams(step_m=0.0)
    with pytest.raises(ValueError, match="at least 2"):
        mut.wrinkle_pose(np.zeros((1, 3)), UP)

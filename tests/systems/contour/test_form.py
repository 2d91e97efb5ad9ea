"""Form acquisition and correction (Osawa 2014 §3.4, eqs. 5–9) and E_H (eq. 11)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.contour import form as mut
from systems.contour.corners import CornerParams, detect_corners

from .synthetic import rectangle, rot, traced_outline, triangle_460_330_330

SHAPES = {"square": rectangle(0.23, 0.23), "rectangle": rectangle(),
          "triangle": triangle_460_330_330()}


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(0)
    q = rng.uniform(-2, 2, 6)
    L = rng.uniform(0.05, 0.3, 6)
    J = mut.end_point_jacobian(q, L)
    assert J.shape == (2, 6)
    h = 1e-7
    fd = np.stack([(mut.end_point(q + h * e, L) - mut.end_point(q - h * e, L)) / (2 * h)
                   for e in np.eye(6)], axis=1)
    np.testing.assert_allclose(J, fd, atol=1e-8)


def test_shape_of_a_polygon_reproduces_it():
    poly = SHAPES["triangle"] @ rot(0.3).T + [0.1, -0.2]
    shape = mut.DevelopedShape.from_vertices(poly)
    assert shape.num_nodes == 4 and shape.gap_m < 1e-12
    np.testing.assert_allclose(shape.side_lengths_m, [0.33, 0.33, 0.46], atol=1e-12)
    # Clockwise: all turns are right turns (θ > 0) and add up to 360°.
    assert np.all(shape.deflection_rad[1:] > 0)
    v = shape.vertices_m()
    np.testing.assert_allclose(v[:-1], (poly - poly[0]), atol=1e-12)
    np.testing.assert_allclose(mut.end_point(shape.deflection_rad, shape.side_lengths_m),
                               v[-1], atol=1e-15)


@pytest.mark.parametrize("name", sorted(SHAPES))
@pytest.mark.parametrize("length_noise", [0.0, 0.02])
def test_correction_closes_noisy_polygons_and_lowers_E_H(name, length_noise):
    poly = SHAPES[name]
    true = mut.DevelopedShape.from_vertices(poly)
    e_before, e_after = [], []
    for seed in range(12):
        rng = np.random.default_rng(seed)
        L = true.side_lengths_m * (1 + rng.normal(0, length_noise, len(true.side_lengths_m)))
        q = true.deflection_rad + np.radians(rng.normal(0, 1.0, len(L)))
        noisy = mut.DevelopedShape(L, q)
        assert noisy.gap_m > 1e-4
        fc = mut.correct_form(noisy)
        assert fc.converged and fc.iterations <= 5, fc.reason  # the paper: 3
        assert fc.shape.gap_m <= mut.FormParams().alpha_m
        assert fc.gaps_m[0] == pytest.approx(noisy.gap_m) and fc.gaps_m[-1] <= 1e-9
        np.testing.assert_allclose(fc.shape.side_lengths_m, L)  # lengths are kept
        e_before.append(mut.shape_discrepancy(poly, noisy.polygon_m()).E_H)
        e_after.append(mut.shape_discrepancy(poly, fc.shape.polygon_m()).E_H)
    e_before, e_after = np.array(e_before), np.array(e_after)
    if length_noise == 0:
        # The paper's premise: lengths accurate, angles not. Correction fixes most of it.
        assert e_after.mean() < 0.5 * e_before.mean() and e_after.max() < 0.015
        assert np.mean(e_after < e_before) >= 0.75
    else:
        assert e_after.mean() < e_before.mean()


def test_paper_rectangle_table_3():
    """Table 3: sides 233 / 193.2 / 225.9 / 202.4 mm, corners 87.5 / 96.5 / 96.4°; the paper
    reports a 37.1 mm gap, 1.5e-7 mm after 3 iterations, E_H 0.22 → 0.13."""
    L = np.array([233.0, 193.2, 225.9, 202.4]) * 1e-3
    q = np.radians([0.0, 180 - 87.5, 180 - 96.5, 180 - 96.4])
    shape = mut.DevelopedShape(L, q)
    assert shape.gap_m == pytest.approx(0.0371, abs=0.002)
    fc = mut.correct_form(shape)
    assert fc.converged and fc.iterations == 3 and fc.gaps_m[-1] < 1.5e-10
    actual = rectangle()
    e0 = mut.shape_discrepancy(actual, shape.polygon_m()).E_H
    e1 = mut.shape_discrepancy(actual, fc.shape.polygon_m()).E_H
    assert e1 < 0.7 * e0


def test_developed_shape_from_a_traced_square():
    s = 0.075e-3
    pts, vert = traced_outline(rectangle(0.23, 0.23), s, rotation_deg=7.0)
    start = int(np.argmin(np.linalg.norm(pts - vert[0], axis=1)))
    pts = np.vstack([np.roll(pts, -start, axis=0), pts[start:start + 1]])  # P_1 … P_1′
    pts_m = pts * s
    corners = detect_corners(pts_m, CornerParams(varsigma_px=200))
    assert corners.count == 3  # P_2, P_3, P_4 (P_1 is where the trace starts and ends)
    shape = mut.developed_shape_from_contour(pts_m, corners.indices, corners.theta_rad)
    assert shape.num_nodes == 5
    np.testing.assert_allclose(shape.side_lengths_m, 0.23, atol=1e-3)
    np.testing.assert_allclose(np.degrees(shape.deflection_rad[1:]), 90, atol=2)
    fc = mut.correct_form(shape)
    assert fc.converged
    e = mut.shape_discrepancy(rectangle(0.23, 0.23), fc.shape.polygon_m()).E_H
    assert e < 0.02
    # Without measured angles the nodes' own polygon is used: its gap is the trace's.
    plain = mut.developed_shape_from_contour(pts_m, corners.indices)
    assert plain.gap_m == pytest.approx(np.linalg.norm(pts_m[-1] - pts_m[0]), abs=1e-12)


def test_discrepancy_properties():
    tri = SHAPES["triangle"]
    moved = tri @ rot(np.radians(33)).T + [1.0, -2.0]
    d = mut.shape_discrepancy(tri, moved)
    assert d.E_H < 0.005
    assert np.degrees(d.rotation_rad) == pytest.approx(360 - 33, abs=0.1)
    scaled = mut.shape_discrepancy(tri, tri * 1.02).E_H
    assert scaled == pytest.approx(1.02**2 - 1, abs=0.003)
    square = SHAPES["square"]
    assert mut.shape_discrepancy(square, square[::-1]).E_H < 0.005  # orientation-free
    # A scalene triangle and its mirror image differ, unless reflection is allowed.
    scalene = np.array([[0.0, 0.0], [0.05, 0.3], [0.4, 0.0]])
    mirror = scalene * [-1, 1]
    assert mut.shape_discrepancy(scalene, mirror).E_H > 0.1
    d = mut.shape_discrepancy(scalene, mirror, mut.DiscrepancyParams(allow_reflection=True))
    assert d.E_H < 0.005 and d.reflected


def test_nothing_to_correct_and_bad_inputs():
    empty = mut.DevelopedShape.empty("no contour traced yet")
    fc = mut.correct_form(empty)
    assert not fc.converged and "no contour traced yet" in fc.reason
    one = mut.DevelopedShape(np.array([0.1]), np.array([0.0]))
    assert "one side" in mut.correct_form(one).reason
    impossible = mut.DevelopedShape(np.array([0.5, 0.1, 0.1]), np.zeros(3))
    fc = mut.correct_form(impossible)
    assert not fc.converged and "longest side" in fc.reason
    with pytest.raises(ValueError, match="side_lengths_m contains NaN"):
        mut.DevelopedShape(np.array([np.nan, 0.1]), np.zeros(2))
    with pytest.raises(ValueError, match="side_lengths_m must have 2 entries"):
        mut.DevelopedShape(np.array([0.1]), np.zeros(2))
    with pytest.raises(ValueError, match="shape must be a DevelopedShape"):
        mut.correct_form(np.zeros(3))
    with pytest.raises(ValueError, match="alpha_m"):
        mut.FormParams(alpha_m=0.0)
    with pytest.raises(ValueError, match=r"actual_m must be an \(n, 2\) array"):
        mut.shape_discrepancy(np.zeros(4), SHAPES["square"])
    with pytest.raises(ValueError, match="developed_m needs at least 3 points"):
        mut.shape_discrepancy(SHAPES["square"], SHAPES["square"][:2])
    with pytest.raises(ValueError, match="node_indices"):
        mut.developed_shape_from_contour(np.zeros((10, 2)) + np.arange(10)[:, None], [0])


@settings(max_examples=25, deadline=None)
@given(n=st.integers(3, 9), seed=st.integers(0, 2**16), noise_deg=st.floats(0.1, 8.0))
def test_correction_converges_on_random_convex_polygons(n, seed, noise_deg):
    rng = np.random.default_rng(seed)
    ang = -np.sort(rng.uniform(0, 2 * np.pi, n))  # clockwise
    if np.min(np.diff(np.concatenate([ang, [ang[0] - 2 * np.pi]])) * -1) < 0.2:
        ang = -np.linspace(0, 2 * np.pi, n, endpoint=False)
    poly = 0.2 * np.stack([np.cos(ang), np.sin(ang)], 1)
    true = mut.DevelopedShape.from_vertices(poly)
    q = true.deflection_rad + np.radians(rng.normal(0, noise_deg, n))
    fc = mut.correct_form(mut.DevelopedShape(true.side_lengths_m, q))
    assert fc.converged, fc.reason
    assert fc.iterations <= 8

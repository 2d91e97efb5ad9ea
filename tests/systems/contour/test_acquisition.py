"""Form acquisition of a closed trace (Osawa 2014 §3.4, §4.2–4.3): corners, developed and
converged shapes, the figures of ARCHITECTURE §10."""

from __future__ import annotations

import numpy as np
import pytest

from systems.contour import acquisition as mut
from systems.contour.corners import CornerParams

from .synthetic import circle, rectangle, traced_outline, triangle_460_330_330

M_PER_PX = 0.15e-3


def _trace(poly, rotation_deg=17.0, start_fraction=0.37, overlap=40):
    """A clockwise traced outline in metres that starts mid-side and runs past its start."""
    pts, _ = traced_outline(poly, M_PER_PX, rotation_deg=rotation_deg)
    pts = np.roll(pts, -int(start_fraction * len(pts)), axis=0) * M_PER_PX
    return np.vstack([pts, pts[:overlap]])


@pytest.mark.parametrize("name, poly, sides", [
    ("rectangle", rectangle(), (0.23, 0.215, 0.23, 0.215)),
    ("triangle", triangle_460_330_330(), (0.46, 0.33, 0.33)),
])
def test_polygon_trace_gives_its_corners_sides_and_a_closed_corrected_shape(name, poly, sides):
    acq = mut.acquire_shape(_trace(poly))
    assert acq.ok, acq.reason
    assert acq.corners_detected == len(sides)
    assert acq.raw.num_nodes == len(sides) + 1
    true = mut.true_side_lengths(name, acq.raw.side_lengths_m)
    np.testing.assert_allclose(np.sort(true), np.sort(sides))
    np.testing.assert_allclose(acq.raw.side_lengths_m, true, atol=1.5e-3)
    assert acq.corrected.converged and acq.corrected.iterations <= 5
    assert acq.corrected.shape.gap_m < 1e-6
    report = mut.shape_report(acq, name)
    assert report.E_H_after < 0.03
    angles = np.sort(report.corner_angles_deg)
    want = np.sort(mut.interior_angles_deg(mut.osawa_outline(name)))
    np.testing.assert_allclose(angles, want, atol=1.5)
    assert set(report.as_metrics()) >= {"side_lengths_m", "true_side_lengths_m",
                                        "corner_angles_deg", "gap_before_m", "gap_after_m",
                                        "E_H_before", "E_H_after", "corners_detected"}


def test_a_circle_has_no_corners_and_is_developed_on_four_nodes_with_its_curves():
    acq = mut.acquire_shape(_trace(circle(), rotation_deg=0.0),
                            mut.AcquisitionParams(corners=CornerParams(varsigma_px=50)))
    assert acq.ok and acq.corners_detected == 0
    assert acq.raw.num_nodes == 5
    # The sides keep their traced arcs, so the developed outline covers the disc.
    assert mut.shape_report(acq, "circle").E_H_after < 0.03


def test_perturbed_corner_angles_open_the_shape_and_the_correction_closes_it():
    acq = mut.acquire_shape(_trace(rectangle()))
    bent = mut.DevelopedShape(acq.raw.side_lengths_m,
                              acq.raw.deflection_rad + np.radians([0, 3.0, -2.0, 2.5]))
    assert bent.gap_m > 3e-3
    fc = mut.correct_form(bent)
    assert fc.converged and fc.shape.gap_m < 1e-6 and fc.iterations <= 5


def test_a_trace_that_does_not_come_back_is_reported():
    pts = _trace(rectangle())[: 2000]
    acq = mut.acquire_shape(pts)
    assert not acq.ok and "did not return" in acq.reason
    assert not acq.raw.ok and acq.corners_detected == 0
    with pytest.raises(ValueError, match="no shape was acquired"):
        mut.shape_report(acq, "rectangle")


def test_bad_inputs_name_the_problem():
    with pytest.raises(ValueError, match=r"points_m must be an \(n, 2\) array"):
        mut.acquire_shape(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="NaN"):
        mut.close_loop(np.full((20, 2), np.nan))
    with pytest.raises(ValueError, match="fallback_nodes"):
        mut.AcquisitionParams(fallback_nodes=2)
    with pytest.raises(ValueError, match="shape must be triangle, rectangle or circle"):
        mut.osawa_outline("hexagon")


def test_interior_angles_of_a_clockwise_square_are_right_angles():
    np.testing.assert_allclose(mut.interior_angles_deg(rectangle(0.1, 0.1)), 90.0)

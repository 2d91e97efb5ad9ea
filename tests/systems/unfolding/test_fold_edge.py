"""The fold edge refit to the whole hinge (ours, ``outline.fit_fold_edge``): a fold is a
straight line, so every outline point on the chosen edge's line belongs to it."""

from __future__ import annotations

import numpy as np

from systems.unfolding import outline as mut


def _angle_deg(edge: np.ndarray) -> float:
    d = edge[1] - edge[0]
    return float(np.degrees(np.arctan2(abs(d[0]), abs(d[1]))))  # against the rows


def test_a_hinge_cut_in_two_is_refit_along_its_whole_length():
    """Trousers folded across both legs: the hinge (row 0) runs over two legs 20 columns
    wide with a 10-column gap between them, so RDP gives each leg its own short edge, here
    tilted by 6° as a leg's corners tilt it. Fitted to the outline points of both legs it
    lies along row 0 again."""
    mask = np.zeros((60, 60), bool)
    mask[:50, 5:25] = True
    mask[:50, 35:55] = True
    mask[40:50, 5:55] = True  # the waist joins the legs
    contour = mut.outer_contour(mask)
    # The left leg's outline, its top edge (edge 0) 6° off by a corner.
    polygon = np.array([[-1.0, 4.5], [1.0, 24.5], [49.5, 24.5], [49.5, 4.5]])
    assert _angle_deg(polygon[:2]) > 5.0
    edge = mut.fit_fold_edge(contour, polygon, 0, 3.0)
    assert _angle_deg(edge) < 1.0
    # Near the top pixels' outer boundary (row −0.5), as the polygon's edges are; the legs'
    # sides, within 3 px of the line for their top 3 rows, pull it up to half a pixel in.
    np.testing.assert_allclose(edge[:, 0], [-0.5, -0.5], atol=0.6)
    np.testing.assert_allclose(edge[:, 1], polygon[:2, 1], atol=0.2)  # the edge's extent


def test_the_fold_edge_stays_when_no_outline_lies_on_it():
    polygon = np.array([[0.0, 0.0], [0.0, 10.0], [10.0, 10.0], [10.0, 0.0]])
    far = np.array([[20.0, 0.0], [20.0, 5.0], [20.0, 10.0], [30.0, 10.0]])
    np.testing.assert_allclose(mut.fit_fold_edge(far, polygon, 0, 2.0), polygon[:2])


def test_rdp_tolerance_is_the_fraction_of_the_perimeter():
    square = np.array([[0.0, 0.0], [0.0, 10.0], [10.0, 10.0], [10.0, 0.0]])
    assert mut.rdp_tolerance(square, 0.01) == 0.4

"""The working plane's visible extent and how far a place may go on it."""

import numpy as np
import pytest

from systems.unfolding.support import place_fraction_within, support_outline

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_the_outline_is_the_table_top_not_the_floor_or_a_pedestal_at_its_height():
    rng = np.random.default_rng(0)
    x, y = np.meshgrid(np.linspace(0.2, 0.9, 141), np.linspace(-0.5, 0.5, 201))  # 5 mm
    table = np.column_stack([x.ravel(), y.ravel(), 0.75 + rng.normal(0, 0.001, x.size)])
    # a garment on the table, hanging 10 cm over its far edge (x = 0.9)
    garment = np.column_stack([rng.uniform([0.6, -0.1], [1.0, 0.1], (500, 2)),
                               np.full(500, 0.77)])
    floor = np.column_stack([rng.uniform(-1, 2, (800, 2)), np.zeros(800)])
    x, y = np.meshgrid(np.linspace(-0.1, 0.1, 21), np.linspace(-0.1, 0.1, 21))
    pedestal = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 0.751)])  # 10 cm off
    points = np.vstack([table, garment, floor, pedestal])
    outline = support_outline(points, points[:, 2] - 0.75, 0.005)
    assert outline.min(axis=0) == pytest.approx([0.2, -0.5], abs=1e-9)
    assert outline.max(axis=0) == pytest.approx([0.9, 0.5], abs=1e-9)
    x, y = outline[:, 0], outline[:, 1]
    area = 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    assert area == pytest.approx(0.7 * 1.0, rel=1e-6)  # counter-clockwise, the whole top


def test_a_table_split_by_the_garment_keeps_both_parts():
    x, y = np.meshgrid(np.linspace(0.2, 0.9, 141), np.linspace(-0.5, 0.5, 201))
    table = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 0.75)])
    table[np.abs(table[:, 1]) < 0.1, 2] = 0.77  # a garment lies across it, 20 cm wide
    outline = support_outline(table, table[:, 2] - 0.75, 0.005)
    assert outline.min(axis=0) == pytest.approx([0.2, -0.5], abs=1e-9)
    assert outline.max(axis=0) == pytest.approx([0.9, 0.5], abs=1e-9)


def test_too_few_or_collinear_points_give_no_outline():
    assert support_outline(np.zeros((2, 3)), np.zeros(2), 0.005).shape == (0, 2)
    line = np.column_stack([np.linspace(0, 0.1, 10), np.zeros(10), np.zeros(10)])
    assert support_outline(line, np.zeros(10), 0.005).shape == (0, 2)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        support_outline(np.zeros((5, 2)), np.zeros(5), 0.005)
    with pytest.raises(ValueError, match="heights"):
        support_outline(np.zeros((5, 3)), np.zeros(4), 0.005)
    with pytest.raises(ValueError, match="cell_m"):
        support_outline(np.zeros((5, 3)), np.zeros(5), 0.005, cell_m=0.0)


@pytest.mark.parametrize("outline", [SQUARE, SQUARE[::-1]], ids=["ccw", "cw"])
def test_the_place_fraction_stops_the_margin_inside_the_edge(outline):
    pick = np.array([0.5, 0.5, 0.76])
    assert place_fraction_within(pick, [0.7, 0.5, 0.75], outline, 0.1) == 1.0
    # 1 m toward +x: the shrunk edge x = 0.9 is 0.4 of the way
    assert place_fraction_within(pick, [1.5, 0.5, 0.75], outline, 0.1) == pytest.approx(0.4)
    # diagonally out: the nearer bound (y = 0.9 at 0.4 / 0.8 of the way) wins
    assert place_fraction_within(pick, [1.0, 1.3, 0.75], outline, 0.1) == pytest.approx(0.5)
    # a pick already past the shrunk edge, moving farther out: no way at all
    assert place_fraction_within([0.95, 0.5], [1.2, 0.5], outline, 0.1) == 0.0
    # ... moving back in: the whole way
    assert place_fraction_within([0.95, 0.5], [0.5, 0.5], outline, 0.1) == 1.0


def test_a_repeated_vertex_changes_nothing():
    twice = np.vstack([SQUARE[:2], SQUARE[1:]])
    assert place_fraction_within([0.5, 0.5], [1.5, 0.5], twice, 0.1) == pytest.approx(0.4)


def test_no_outline_puts_no_bound_on_the_place():
    assert place_fraction_within([0, 0], [5, 5], np.zeros((0, 2)), 0.02) == 1.0

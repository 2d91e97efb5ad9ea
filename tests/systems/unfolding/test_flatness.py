"""The relief of a garment's surface (systems.unfolding.flatness): how far it departs from a
plane, which tells a spread garment from a crumpled heap when no layer step is found."""

from __future__ import annotations

import numpy as np
import pytest

from systems.unfolding.flatness import surface_relief

ROWS, COLS = np.mgrid[0:80, 0:120].astype(float)
MASK = np.ones((80, 120), bool)


def test_a_plane_has_no_relief_whatever_its_slope():
    assert surface_relief(np.full((80, 120), 0.004), MASK) == pytest.approx(0.0, abs=1e-12)
    sloped = 0.004 + 0.0005 * ROWS - 0.0002 * COLS  # a 12 cm rise over the rows
    assert surface_relief(sloped, MASK) == pytest.approx(0.0, abs=1e-12)


def test_white_noise_gives_its_95th_percentile():
    """|N(0, σ)| has its 95th percentile at 1.96 σ."""
    rng = np.random.default_rng(0)
    h = 0.003 + 0.0002 * COLS + rng.normal(0.0, 0.002, ROWS.shape)
    assert surface_relief(h, MASK) == pytest.approx(1.96 * 0.002, rel=0.05)


def test_a_dome_stands_out_and_masked_or_nan_cells_are_skipped():
    r2 = (ROWS - 40) ** 2 + (COLS - 60) ** 2
    dome = 0.004 + 0.05 * np.exp(-r2 / (2 * 15.0**2))
    assert surface_relief(dome, MASK) > 0.02
    holes = dome.copy()
    holes[:, :30] = np.nan  # the dome stays in view
    assert surface_relief(holes, MASK) > 0.02
    corner = MASK & (ROWS < 10) & (COLS < 10)  # only the flat corner of the dome's garment
    assert surface_relief(dome, corner) < 1e-4


def test_too_few_cells_give_nan():
    mask = np.zeros_like(MASK)
    mask[0, :2] = True
    assert np.isnan(surface_relief(np.zeros((80, 120)), mask))

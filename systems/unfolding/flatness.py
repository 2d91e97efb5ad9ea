"""Is a garment whose height map shows no layer step really flat? (ours; §3.2 ends with "no
region rises a layer" for a spread garment, and for a crumpled heap too.)

A heap rises smoothly, so the clustering merges it into one layer and finds no fold on top,
but it is not unfolded. A spread garment's surface lies in a plane (the table's, or a
sloping support's); a heap's does not. The relief is how far the garment's surface departs
from its least-squares plane,

    relief = P95_i |h_i − (a + b·r_i + c·c_i)|,   (a, b, c) = argmin Σ_i (h_i − a − b·r_i − c·c_i)²,

over the garment's height-map cells i (row r_i, column c_i, height h_i). On the unfolding
benchmark's 100 flat captures it is 1.2–1.5 mm; on its folded first captures 1.3–31 mm.
"""

from __future__ import annotations

import numpy as np


def surface_relief(height: np.ndarray, mask: np.ndarray) -> float:
    """The relief [m] (module docstring) of the garment cells ``mask`` of the height map
    ``height`` (NaN cells are skipped); NaN with fewer than 3 finite cells."""
    rows, cols = np.nonzero(np.asarray(mask, bool) & np.isfinite(height))
    if rows.size < 3:
        return float("nan")
    A = np.column_stack([np.ones(rows.size), rows, cols]).astype(np.float64)
    h = height[rows, cols].astype(np.float64)
    coef, *_ = np.linalg.lstsq(A, h, rcond=None)
    return float(np.percentile(np.abs(h - A @ coef), 95))

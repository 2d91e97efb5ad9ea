"""Bag-of-Features histograms over boxes, §II-A: "a Bag of Features descriptor can be
constructed by accumulating in a histogram all the visual words present in a local
neighborhood defined by a bounding box".

Per word, an integral image over the grid (``S[k, i, j]`` = number of grid points of word k
with index < (i, j)) gives any box's count of that word from four look-ups, so the tens of
thousands of sliding windows of §II-B cost a few array reads each.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def word_integral_images(words: NDArray[np.integer], vocabulary_size: int) -> NDArray[np.int32]:
    """``(K, Gh + 1, Gw + 1)`` per-word cumulative counts of a ``(Gh, Gw)`` word grid
    (−1 = no word there)."""
    w = np.asarray(words)
    if w.ndim != 2:
        raise ValueError(f"words must be a 2-D grid, got shape {w.shape}")
    if w.size and int(w.max()) >= vocabulary_size:
        raise ValueError(f"word {int(w.max())} outside a vocabulary of {vocabulary_size}")
    onehot = np.zeros((vocabulary_size, w.shape[0] + 1, w.shape[1] + 1), np.int32)
    ii, jj = np.nonzero(w >= 0)
    onehot[w[ii, jj], ii + 1, jj + 1] = 1
    return onehot.cumsum(axis=1, dtype=np.int32).cumsum(axis=2, dtype=np.int32)


def box_word_counts(integral: NDArray[np.int32], ranges: ArrayLike) -> NDArray[np.int32]:
    """``(n, K)`` word counts of the grid-index rectangles ``(i0, i1, j0, j1)`` (half-open;
    :meth:`systems.collar.grid.DenseGrid.index_ranges`)."""
    rg = np.asarray(ranges, dtype=np.int64).reshape(-1, 4)
    i0, i1, j0, j1 = rg.T
    counts = integral[:, i1, j1] - integral[:, i0, j1] - integral[:, i1, j0] + integral[:, i0, j0]
    return np.ascontiguousarray(counts.T)


def l1_normalise(counts: NDArray[np.number]) -> NDArray[np.float64]:
    """Rows scaled to sum 1 (rows of zeros stay zero): a box's BoF as a word distribution,
    independent of the box's area."""
    c = np.asarray(counts, dtype=np.float64)
    total = c.sum(axis=-1, keepdims=True)
    return np.divide(c, total, out=np.zeros_like(c), where=total > 0)

"""The dense grid of interest points, §II-A: "a point of interest p, that in our case
corresponds to every point of a grid that densely covers the image".

Grid points lie every ``grid_step_px`` pixels, at least the patch radius inside the image so
that every patch is whole. A box holds the grid points whose pixel lies inside it; with the
grid regular, that set is a rectangle of grid indices, which is what makes the per-word
integral images of :mod:`systems.collar.bof` work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from systems.collar.params import FeatureParams


@dataclass(frozen=True, eq=False)
class DenseGrid:
    """Grid point (i, j) sits at pixel ``(rows[i], cols[j])``; ``rows`` and ``cols`` are
    ``origin + step · k``. ``image_hw`` is the image's (height, width)."""

    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    step: int
    image_hw: tuple[int, int]

    @property
    def shape(self) -> tuple[int, int]:
        """(number of grid rows, number of grid columns)."""
        return len(self.rows), len(self.cols)

    @property
    def size(self) -> int:
        return len(self.rows) * len(self.cols)

    def points_rc(self) -> NDArray[np.int64]:
        """(N, 2) pixel [row, col] of every grid point, row-major (i, j)."""
        rr, cc = np.meshgrid(self.rows, self.cols, indexing="ij")
        return np.stack([rr.ravel(), cc.ravel()], axis=1)

    def index_ranges(self, boxes: ArrayLike) -> NDArray[np.int64]:
        """For an ``(n, 4)`` box array, the half-open grid index ranges ``(i0, i1, j0, j1)``
        of the grid points inside each box (empty ranges have i0 == i1 or j0 == j1)."""
        b = np.asarray(boxes, dtype=np.int64).reshape(-1, 4)
        out = np.empty_like(b)
        for k, axis in ((0, self.rows), (2, self.cols)):
            if len(axis) == 0:
                out[:, k] = out[:, k + 1] = 0
                continue
            origin = int(axis[0])
            lo = -((origin - b[:, k]) // self.step)  # ceil((x0 − origin) / step)
            hi = -((origin - b[:, k + 1]) // self.step)  # first index with pixel ≥ x1
            out[:, k] = np.clip(lo, 0, len(axis))
            out[:, k + 1] = np.clip(hi, 0, len(axis))
        out[:, 1] = np.maximum(out[:, 1], out[:, 0])
        out[:, 3] = np.maximum(out[:, 3], out[:, 2])
        return out


def dense_grid(image_hw: tuple[int, int], params: FeatureParams) -> DenseGrid:
    """The grid for an image of ``image_hw``: points from the patch radius r to H − 1 − r
    (and W − 1 − r) every ``grid_step_px``, centred so the margins left over are even.
    Empty (no rows or no columns) when the image is smaller than one patch."""
    r, step = params.patch_radius_px, params.grid_step_px

    def axis(n: int) -> NDArray[np.int64]:
        span = n - 1 - 2 * r
        if span < 0:
            return np.zeros(0, dtype=np.int64)
        count = span // step + 1
        origin = r + (span - (count - 1) * step) // 2
        return origin + step * np.arange(count, dtype=np.int64)

    return DenseGrid(axis(int(image_hw[0])), axis(int(image_hw[1])), step,
                     (int(image_hw[0]), int(image_hw[1])))

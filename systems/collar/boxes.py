"""Bounding boxes of the collar detector and their overlap, the Jaccard index (Ramisa et al.
2012, ``../shared/papers/ramisa2012_collar_bof_wrinkledness.md``, §II-B eq. 3).

A box is ``(row0, row1, col0, col1)`` in pixels, half-open (rows ``row0 … row1 − 1``), the
convention of :func:`systems.grasp.wrinkledness.highest_wrinkledness_point`'s window. Arrays
of boxes are ``(n, 4)`` integer arrays in the same column order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Box = tuple[int, int, int, int]  # (row0, row1, col0, col1), half-open, pixels
IntArray = NDArray[np.int64]


def as_box(box: ArrayLike, name: str = "box") -> Box:
    """A validated ``(row0, row1, col0, col1)`` tuple of ints with row0 < row1, col0 < col1.

    Raises:
        ValueError: not four finite integers or an empty box.
    """
    arr = np.asarray(box)
    if arr.shape != (4,) or not np.issubdtype(arr.dtype, np.number) or not np.all(
        np.isfinite(arr)
    ):
        raise ValueError(f"{name} must be four numbers (row0, row1, col0, col1), got {box!r}")
    if not np.all(arr == np.round(arr)):
        raise ValueError(f"{name} must hold whole pixel coordinates, got {box!r}")
    r0, r1, c0, c1 = (int(v) for v in arr)
    if not (r0 < r1 and c0 < c1):
        raise ValueError(f"{name} {box!r} is empty: need row0 < row1 and col0 < col1")
    return r0, r1, c0, c1


def as_box_array(boxes: Sequence[ArrayLike] | ArrayLike, name: str = "boxes") -> IntArray:
    """``(n, 4)`` int64 array of validated boxes (n may be 0).

    Raises:
        ValueError: any box malformed (the message names ``name[i]``).
    """
    arr = np.asarray(boxes, dtype=float) if len(boxes) else np.zeros((0, 4))
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise ValueError(f"{name} must be a list of (row0, row1, col0, col1) boxes, "
                         f"got shape {arr.shape}")
    return np.array([as_box(b, f"{name}[{i}]") for i, b in enumerate(arr)],
                    dtype=np.int64).reshape(-1, 4)


def box_area(boxes: ArrayLike) -> NDArray[np.float64]:
    """Areas [px²] of an ``(n, 4)`` box array (or one box → shape ())."""
    b = np.asarray(boxes, dtype=float)
    return np.clip(b[..., 1] - b[..., 0], 0, None) * np.clip(b[..., 3] - b[..., 2], 0, None)


def jaccard_matrix(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Eq. 3, ``I = area(A ∩ B) / area(A ∪ B)``, for every pair: ``(n, m)`` for ``(n, 4)``
    and ``(m, 4)`` box arrays."""
    A = np.asarray(a, dtype=float).reshape(-1, 4)
    B = np.asarray(b, dtype=float).reshape(-1, 4)
    rows = np.minimum(A[:, None, 1], B[None, :, 1]) - np.maximum(A[:, None, 0], B[None, :, 0])
    cols = np.minimum(A[:, None, 3], B[None, :, 3]) - np.maximum(A[:, None, 2], B[None, :, 2])
    inter = np.clip(rows, 0, None) * np.clip(cols, 0, None)
    union = box_area(A)[:, None] + box_area(B)[None, :] - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, inter / union, 0.0)


def jaccard(a: ArrayLike, b: ArrayLike) -> float:
    """Eq. 3 for two boxes."""
    return float(jaccard_matrix(a, b)[0, 0])


def box_centered(center_rc: tuple[float, float], size_hw: tuple[int, int]) -> Box:
    """The box of ``size_hw`` = (height, width) whose :func:`box_center` is ``center_rc``,
    rounded to the pixel grid (row0 = ⌊r − (h − 1) / 2 + ½⌋; even sizes land ½ px low)."""
    h, w = int(size_hw[0]), int(size_hw[1])
    r0 = math.floor(center_rc[0] - (h - 1) / 2.0 + 0.5)
    c0 = math.floor(center_rc[1] - (w - 1) / 2.0 + 0.5)
    return r0, r0 + h, c0, c0 + w


def boxes_inside(boxes: ArrayLike, shape_hw: tuple[int, int]) -> NDArray[np.bool_]:
    """True for the boxes of an ``(n, 4)`` array that lie wholly inside an image of
    ``shape_hw``."""
    b = np.asarray(boxes).reshape(-1, 4)
    return (b[:, 0] >= 0) & (b[:, 2] >= 0) & (b[:, 1] <= shape_hw[0]) & (b[:, 3] <= shape_hw[1])


def box_center(box: ArrayLike) -> tuple[float, float]:
    """(row, col) centre of a box (half-open: the mean of its first and last pixel)."""
    r0, r1, c0, c1 = (float(v) for v in np.asarray(box).reshape(4))
    return (r0 + r1 - 1.0) / 2.0, (c0 + c1 - 1.0) / 2.0

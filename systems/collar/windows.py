"""Windows of the detector: the sliding windows and probability map of the first layer
(§II-B), its local peaks, and the windows cast about each peak for the second layer
(§II-C).

§II-B: "the logistic regression model is used in a sliding window approach covering the
whole image, with different sizes and shapes of bounding boxes drawn from the distribution of
those annotated in the training set ... the probabilities of all windows are combined in a
probability map ... Local peaks of this probability map are then selected". §II-C: "for each
selected candidate point, we cast a set of windows of different shapes and offsets with
respect to the original point".
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from sklearn.cluster import KMeans
from threadpoolctl import threadpool_limits

from systems.collar.boxes import box_centered, boxes_inside, jaccard_matrix
from systems.collar.grid import DenseGrid

IntArray = NDArray[np.int64]


def window_shapes(boxes: ArrayLike, n_shapes: int, rng: np.random.Generator) -> IntArray:
    """(S, 2) window (height, width) [px] summarising the training boxes' sizes: the boxes'
    own distinct sizes when there are at most ``n_shapes``, else the k-means centres of
    their (log h, log w) (ours), sorted by area.

    Raises:
        ValueError: no boxes.
    """
    b = np.asarray(boxes, dtype=float).reshape(-1, 4)
    if len(b) == 0:
        raise ValueError("window shapes need at least one training box")
    hw = np.stack([b[:, 1] - b[:, 0], b[:, 3] - b[:, 2]], axis=1)
    distinct = np.unique(hw, axis=0)
    if len(distinct) <= n_shapes:
        shapes = distinct
    else:
        km = KMeans(n_clusters=n_shapes, n_init=4, random_state=int(rng.integers(2**31 - 1)))
        with threadpool_limits(1):
            km.fit(np.log(hw))
        shapes = np.exp(km.cluster_centers_)
    shapes = np.unique(np.maximum(np.round(shapes), 1).astype(np.int64), axis=0)
    return shapes[np.argsort(shapes[:, 0] * shapes[:, 1], kind="stable")]


def sliding_windows(grid: DenseGrid, shapes: ArrayLike, stride_cells: int = 1,
                    mask: NDArray[np.bool_] | None = None
                    ) -> tuple[IntArray, IntArray, IntArray]:
    """Windows of every shape centred on every ``stride_cells``-th grid point, kept when
    wholly inside the image (and, with a cloth ``mask``, centred on the cloth).

    Returns:
        boxes (M, 4), the flat grid index of each window's centre (M,), its shape index (M,).
    """
    shapes = np.asarray(shapes, dtype=np.int64).reshape(-1, 2)
    gh, gw = grid.shape
    ii, jj = np.meshgrid(np.arange(0, gh, stride_cells), np.arange(0, gw, stride_cells),
                         indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    rows, cols = grid.rows[ii], grid.cols[jj]
    if mask is not None and len(rows):
        on = mask[rows, cols]
        ii, jj, rows, cols = ii[on], jj[on], rows[on], cols[on]
    all_boxes, all_centre, all_shape = [], [], []
    for s, (h, w) in enumerate(shapes):
        r0 = np.floor(rows - (h - 1) / 2.0 + 0.5).astype(np.int64)
        c0 = np.floor(cols - (w - 1) / 2.0 + 0.5).astype(np.int64)
        boxes = np.stack([r0, r0 + h, c0, c0 + w], axis=1)
        inside = boxes_inside(boxes, grid.image_hw)
        all_boxes.append(boxes[inside])
        all_centre.append((ii * gw + jj)[inside])
        all_shape.append(np.full(int(inside.sum()), s, np.int64))
    if not all_boxes:
        return np.zeros((0, 4), np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(all_boxes), np.concatenate(all_centre), np.concatenate(all_shape)


def probability_map(grid: DenseGrid, centre_index: ArrayLike,
                    probability: ArrayLike) -> NDArray[np.float64]:
    """(Gh, Gw) map: at each grid point the highest probability of the windows centred there
    (our combination of §II-B's windows), NaN where no window is centred."""
    out = np.full(grid.size, -np.inf)
    np.maximum.at(out, np.asarray(centre_index, dtype=np.int64), np.asarray(probability, float))
    out[~np.isfinite(out)] = np.nan
    return out.reshape(grid.shape)


def local_peaks(pmap: NDArray[np.float64], grid: DenseGrid, *, min_distance_px: int,
                max_peaks: int, min_value: float = 0.0) -> IntArray:
    """(k, 2) grid indices (i, j) of the local maxima of a probability map, best first, at
    least ``min_distance_px`` apart (greedy: a peak next to a better one is dropped), at most
    ``max_peaks``, each ≥ ``min_value``."""
    if pmap.size == 0 or not np.isfinite(pmap).any():
        return np.zeros((0, 2), np.int64)
    filled = np.where(np.isfinite(pmap), pmap, -np.inf)
    radius = max(1, math.ceil(min_distance_px / grid.step))
    local_max = ndimage.maximum_filter(filled, size=2 * radius + 1, mode="constant",
                                       cval=-np.inf)
    cand = np.argwhere((filled == local_max) & np.isfinite(filled) & (filled >= min_value))
    cand = cand[np.argsort(-filled[cand[:, 0], cand[:, 1]], kind="stable")]
    picked: list[tuple[int, int]] = []
    for i, j in cand:
        p = (grid.rows[i], grid.cols[j])
        if all(math.hypot(p[0] - grid.rows[a], p[1] - grid.cols[b]) >= min_distance_px
               for a, b in picked):
            picked.append((int(i), int(j)))
            if len(picked) == max_peaks:
                break
    return np.array(picked, dtype=np.int64).reshape(-1, 2)


def shift_inside(boxes: ArrayLike, image_hw: tuple[int, int]) -> IntArray:
    """Boxes moved (not resized) the least to lie wholly inside the image; those larger than
    the image are dropped."""
    b = np.asarray(boxes, dtype=np.int64).reshape(-1, 4).copy()
    h, w = b[:, 1] - b[:, 0], b[:, 3] - b[:, 2]
    b = b[(h <= image_hw[0]) & (w <= image_hw[1])]
    for lo, hi, n in ((0, 1, image_hw[0]), (2, 3, image_hw[1])):
        shift = np.maximum(0, -b[:, lo]) - np.maximum(0, b[:, hi] - n)
        b[:, lo] += shift
        b[:, hi] += shift
    return b


def refinement_windows(center_rc: tuple[float, float], shapes: ArrayLike,
                       offset_fraction: float, offset_steps: int,
                       image_hw: tuple[int, int]) -> IntArray:
    """§II-C: windows of every shape about a peak, shifted by k · ``offset_fraction`` of the
    window's height / width, k = −steps … steps, in each direction; moved inside the image
    where they stick out (:func:`shift_inside`), without duplicates. ``offset_steps`` 0
    gives one window per shape, centred on the peak."""
    shapes = np.asarray(shapes, dtype=np.int64).reshape(-1, 2)
    ks = np.arange(-offset_steps, offset_steps + 1)
    boxes = []
    for h, w in shapes:
        for kr in ks:
            for kc in ks:
                c = (center_rc[0] + kr * offset_fraction * h,
                     center_rc[1] + kc * offset_fraction * w)
                boxes.append(box_centered(c, (int(h), int(w))))
    arr = shift_inside(boxes, image_hw)
    if len(arr) == 0:
        return arr
    _, first = np.unique(arr, axis=0, return_index=True)
    return arr[np.sort(first)]


def non_max_suppression(boxes: ArrayLike, scores: ArrayLike, max_jaccard: float) -> IntArray:
    """Indices of the boxes kept, best score first: a box is dropped when it overlaps a kept,
    better one by Jaccard (eq. 3) > ``max_jaccard``."""
    b = np.asarray(boxes).reshape(-1, 4)
    order = np.argsort(-np.asarray(scores, dtype=float), kind="stable")
    if len(order) == 0:
        return np.zeros(0, np.int64)
    J = jaccard_matrix(b, b)
    keep: list[int] = []
    for k in order:
        if all(J[k, m] <= max_jaccard for m in keep):
            keep.append(int(k))
    return np.array(keep, dtype=np.int64)

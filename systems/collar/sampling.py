"""Negative training boxes, §II-B: "negatives are random bounding boxes, sampled from the
cloth area, that do not have more than 50% overlap with the annotated bounding box according
to the Jaccard index" (eq. 3).

Their sizes are drawn from the annotated boxes' sizes (ours). Two kinds (the split is
ours): *far* negatives, placed uniformly on the image (centred on the cloth mask when there
is one), and *near* negatives, an annotated box shifted by up to its own size and rescaled by
up to ×1.5, kept when it overlaps the annotation (Jaccard > 0.1) but not more than allowed —
the misplaced windows the refinement layer must learn to rank below the right one.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from systems.collar.boxes import boxes_inside, jaccard_matrix

IntArray = NDArray[np.int64]

_NEAR_MIN_JACCARD = 0.1
_MAX_TRIES_PER_BOX = 200


def _acceptable(box: IntArray, gt: IntArray, image_hw: tuple[int, int], max_jaccard: float,
                mask: NDArray[np.bool_] | None) -> tuple[bool, float]:
    if not boxes_inside(box, image_hw)[0]:
        return False, 0.0
    if mask is not None:
        r = min((box[0] + box[1] - 1) // 2, image_hw[0] - 1)
        c = min((box[2] + box[3] - 1) // 2, image_hw[1] - 1)
        if not mask[r, c]:
            return False, 0.0
    overlap = float(jaccard_matrix(box, gt).max()) if len(gt) else 0.0
    return overlap <= max_jaccard, overlap


def sample_negative_boxes(gt_boxes: ArrayLike, image_hw: tuple[int, int], sizes_hw: ArrayLike,
                          count: int, rng: np.random.Generator, *, max_jaccard: float = 0.5,
                          near_fraction: float = 0.25,
                          mask: NDArray[np.bool_] | None = None) -> IntArray:
    """Up to ``count`` (row0, row1, col0, col1) negatives for one image (fewer when the image
    leaves no room: each box gets a bounded number of tries).

    Args:
        gt_boxes: the image's annotated boxes (n, 4); none → only far negatives.
        sizes_hw: (m, 2) (height, width) pool the sizes are drawn from.
        near_fraction: share of near negatives (see the module docstring).
    """
    gt = np.asarray(gt_boxes, dtype=np.int64).reshape(-1, 4)
    sizes = np.asarray(sizes_hw, dtype=np.int64).reshape(-1, 2)
    H, W = image_hw
    n_near = math.floor(count * near_fraction + 0.5) if len(gt) else 0
    out: list[IntArray] = []
    for k in range(count):
        near = k < n_near
        for _ in range(_MAX_TRIES_PER_BOX):
            if near:
                g = gt[rng.integers(len(gt))]
                h0, w0 = g[1] - g[0], g[3] - g[2]
                h = max(1, math.floor(h0 * np.exp(rng.uniform(-0.4, 0.4)) + 0.5))
                w = max(1, math.floor(w0 * np.exp(rng.uniform(-0.4, 0.4)) + 0.5))
                r0 = math.floor(g[0] + rng.uniform(-1.0, 1.0) * h0 + (h0 - h) / 2 + 0.5)
                c0 = math.floor(g[2] + rng.uniform(-1.0, 1.0) * w0 + (w0 - w) / 2 + 0.5)
            else:
                h, w = (int(v) for v in sizes[rng.integers(len(sizes))])
                if h > H or w > W:
                    continue
                r0 = int(rng.integers(0, H - h + 1))
                c0 = int(rng.integers(0, W - w + 1))
            box = np.array([r0, r0 + h, c0, c0 + w], dtype=np.int64)
            ok, overlap = _acceptable(box, gt, image_hw, max_jaccard, mask)
            if ok and (not near or overlap > _NEAR_MIN_JACCARD):
                out.append(box)
                break
    return np.array(out, dtype=np.int64).reshape(-1, 4)

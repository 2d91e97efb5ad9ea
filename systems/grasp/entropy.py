"""Step 2 of the point-cloud paper (§II-B.3–5): depth map against the reference plane, the
weighted entropy filter (eq. 2) and the entropy-threshold segmentation."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from systems.grasp import kernels
from systems.grasp.cloud import FloatArray


def window_half_from_neighborhood(neighborhood_px: int) -> int:
    """Half side of the square pixel window holding about ``neighborhood_px`` pixels (the
    odd side nearest √neighborhood_px; Table I's 500 px → 23 × 23 = 529 px, half 11).

    Raises:
        ValueError: ``neighborhood_px`` < 9.
    """
    if isinstance(neighborhood_px, bool) or not neighborhood_px >= 9:
        raise ValueError(f"neighborhood_px must be an integer ≥ 9, got {neighborhood_px!r}")
    root = math.sqrt(neighborhood_px)
    lo = int(root) if int(root) % 2 == 1 else int(root) - 1
    side = lo if abs(lo * lo - neighborhood_px) <= abs((lo + 2) ** 2 - neighborhood_px) else lo + 2
    return side // 2


def reference_plane_offset(
    heights: FloatArray, *, band_m: float, inlier_m: float, low_percentile: float = 0.5
) -> float:
    """The reference level of §II-B.3: a plane parallel to the top plane, at the height of the
    point farthest below it, fitted by (1-D) RANSAC.

    ``heights`` are the points' heights along the top plane's normal. Every point within
    ``band_m`` of the lowest (robust: the ``low_percentile`` percentile) is a hypothesis; the
    level with the most points within ±``inlier_m`` wins, and the median of its inliers is the
    offset. Exhaustive over the hypotheses (sorted heights + ``searchsorted``), so
    deterministic.

    Raises:
        ValueError: no finite height.
    """
    h = np.sort(heights[np.isfinite(heights)])
    if h.size == 0:
        raise ValueError("heights: no finite value")
    lowest = float(np.percentile(h, low_percentile))
    hyp = h[(h >= lowest) & (h <= lowest + band_m)]
    if hyp.size == 0:
        return lowest
    if hyp.size > 4000:
        hyp = hyp[:: hyp.size // 4000 + 1]
    lo = np.searchsorted(h, hyp - inlier_m, side="left")
    hi = np.searchsorted(h, hyp + inlier_m, side="right")
    best = int(np.argmax(hi - lo))
    return float(np.median(h[lo[best] : hi[best]]))


def depth_map(heights: FloatArray, reference_offset: float) -> FloatArray:
    """Distance of each point above the reference plane [m], clipped at 0 (NaN stays NaN)."""
    with np.errstate(invalid="ignore"):
        return np.maximum(heights - reference_offset, 0.0)


def entropy_map(
    labels: NDArray[np.int32],
    *,
    half_window: int,
    n_bins: int,
    evaluate: NDArray[np.bool_] | None = None,
    weights: FloatArray | None = None,
) -> FloatArray:
    """Weighted entropy of eq. 2 at every pixel to evaluate (NaN elsewhere):

    ``H(x) = −w_x Σ_{i=1}^{n} p(x_i) log p(x_i)``

    where ``p(x_i)`` is the share of the window's points whose normal falls into bin i of the
    2-D (φ, θ) histogram (``labels``, −1 = no point) and ``w_x`` the point's weight
    (``weights``; 1 when None, the unweighted form). The window is the (2·half+1)² pixel
    neighbourhood; see :func:`systems.grasp.kernels.window_entropy` for the running-histogram
    evaluation.

    Raises:
        ValueError: shapes disagree or a label is ≥ ``n_bins``.
    """
    if labels.ndim != 2:
        raise ValueError(f"labels must be 2-D, got {labels.shape}")
    if evaluate is None:
        evaluate = labels >= 0
    if evaluate.shape != labels.shape:
        raise ValueError(f"evaluate has shape {evaluate.shape}, labels {labels.shape}")
    if labels.size and int(labels.max()) >= n_bins:
        raise ValueError(f"labels hold bin {int(labels.max())} ≥ n_bins = {n_bins}")
    ent = kernels.window_entropy(
        np.ascontiguousarray(labels, dtype=np.int32),
        np.ascontiguousarray(evaluate & (labels >= 0)),
        int(half_window), int(n_bins),
    )
    if weights is not None:
        if weights.shape != labels.shape:
            raise ValueError(f"weights has shape {weights.shape}, labels {labels.shape}")
        ent = ent * weights
    return ent


def normalize_entropy(ent: FloatArray) -> tuple[FloatArray, float]:
    """Entropy divided by its maximum (the "normalized values" of §II-B.5) and that maximum
    (0 → all zeros)."""
    finite = np.isfinite(ent)
    peak = float(np.max(ent[finite])) if finite.any() else 0.0
    if peak <= 0:
        return np.where(finite, 0.0, np.nan), 0.0
    return ent / peak, peak


def segment_entropy(
    normalized: FloatArray,
    threshold: float,
    *,
    depth: FloatArray | None = None,
    depth_threshold_m: float = 0.0,
) -> NDArray[np.bool_]:
    """The graspable areas of §II-B.5: normalised entropy above ``threshold`` and, when
    ``depth`` is given, depth-map value above ``depth_threshold_m`` (§II-B.3: cloth lying
    flat on the reference plane is not graspable)."""
    with np.errstate(invalid="ignore"):
        mask = normalized > threshold
        if depth is not None:
            mask &= depth > depth_threshold_m
    return mask

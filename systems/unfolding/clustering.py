"""§3.2 Garment depth map clustering: the clustered depth image D and its highest region.

1. "The segmentation mask [...] is then applied to the height map [...]. The resulting values
   are then normalized using the depth range (maximum and minimum values) of the height map,
   and then converted to an 8-bit grayscale image" (:func:`normalise_to_8bit`).
2. "The clustering algorithm used is the Watershed Transform [29]" (:func:`watershed_regions`).
   The paper names the transform, not the relief it floods. Flooding the height image itself
   would put the watershed lines on height ridges, across layers; the relief here is, as in
   Beucher's segmentation by watershed, the morphological gradient of the (total-variation
   denoised) 8-bit image over a small disk, so that the lines fall on height steps — the
   edges of the overlapped regions — and each basin is seeded from a connected flat area
   (the gradient over a larger disk below ``marker_max_step_m``, at least
   ``min_region_area_m2``). Every
   threshold is given in metres and converted with the image's scale 255 / (max − min), so
   that the clusters do not depend on the garment's height range.
3. Ours: the paper's most common clustering failure is "single overlapped regions being
   divided into several clusters" (§5.1), which on noisy single frames happens on every
   capture (a flap's height drifts by a few mm over its area). The clusters stand for layers,
   and two basins of one layer meet without a step in height, so adjacent regions are merged,
   the pair with the smallest step first, while the step across their common border is below
   the layer threshold (one layer, adapted to the measured depth noise, see
   ``UnfoldParams.layer_threshold``; :func:`merge_layer_regions`). The step is the difference
   of the median heights in the bands of width ``step_band_m`` on either side of the border:
   a median over many pixels, so that the depth noise does not count as a step, and local to
   the border, so that a gentle slope across a big region does not either.
4. "The height median for each cluster obtained is computed, and then set on each pixel of
   that cluster, obtaining the clustered depth image D(u, v) [...] The region with the
   highest median value is selected" (:func:`clustered_depth`, :func:`highest_region`).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage as ndi
from skimage.filters.rank import gradient as rank_gradient
from skimage.morphology import disk, remove_small_objects
from skimage.restoration import denoise_tv_chambolle
from skimage.segmentation import watershed


def fill_from_nearest(height: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``height`` with every NaN inside ``mask`` set to the nearest finite value (buckets the
    closing added to the mask have no point of their own), NaN outside the mask."""
    finite = np.isfinite(height)
    out = np.full(height.shape, np.nan)
    if not finite.any():
        return out
    _, (ri, ci) = ndi.distance_transform_edt(~finite, return_indices=True)
    out[mask] = height[ri[mask], ci[mask]]
    return out


def normalise_to_8bit(height: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The masked height map normalised by its range over the mask to 0…255 (uint8, 0
    outside the mask), and that range (min, max) [m]."""
    values = height[mask & np.isfinite(height)]
    if values.size == 0:
        return np.zeros(height.shape, np.uint8), float("nan"), float("nan")
    lo, hi = float(values.min()), float(values.max())
    scaled = np.zeros(height.shape, np.float64)
    if hi > lo:
        scaled[mask] = (height[mask] - lo) * (255.0 / (hi - lo))
    image = np.clip(np.rint(np.nan_to_num(scaled)), 0, 255).astype(np.uint8)
    image[~mask] = 0
    return image, lo, hi


def watershed_regions(image: np.ndarray, mask: np.ndarray, levels_per_m: float,
                      cell_m: float, tv_weight_m: float, gradient_radius_m: float,
                      marker_radius_m: float, marker_max_step_m: float,
                      min_region_area_m2: float) -> np.ndarray:
    """Marker-controlled watershed of the 8-bit height image (see the module docstring):
    labels (int32, 1…K on the mask, 0 outside). The relief flooded is the morphological
    gradient over a disk of ``gradient_radius_m`` (small, so that the watershed lines sit on
    the steps); the basins are seeded where the gradient over the larger disk of
    ``marker_radius_m`` stays below ``marker_max_step_m`` (large, so that the depth noise
    does not seed basins of its own). ``levels_per_m`` = 255 / (max − min) converts metres
    to grey levels, ``cell_m`` metres to pixels. One region when nothing is flat enough to
    seed a basin."""
    labels = np.zeros(image.shape, np.int32)
    if not mask.any():
        return labels
    weight = tv_weight_m * levels_per_m / 255.0  # ROF weights scale with the amplitude
    smooth = image.astype(np.float64) / 255.0
    if weight > 0:
        smooth = denoise_tv_chambolle(smooth, weight=weight)
    smooth8 = np.clip(np.rint(smooth * 255.0), 0, 255).astype(np.uint8)
    # Outside the mask the relief would see the step down to 0: hold it at the nearest
    # garment value so that the outline is no watershed line of its own.
    _, (ri, ci) = ndi.distance_transform_edt(~mask, return_indices=True)
    held = smooth8[ri, ci]
    relief = rank_gradient(held, disk(max(1, round(gradient_radius_m / cell_m))))
    coarse = rank_gradient(held, disk(max(1, round(marker_radius_m / cell_m))))
    flat = (coarse.astype(np.float64) < marker_max_step_m * levels_per_m) & mask
    min_px = max(1, round(min_region_area_m2 / cell_m**2))
    flat = remove_small_objects(flat, max_size=min_px - 1) if min_px > 1 else flat
    markers, n = ndi.label(flat)
    if n == 0:
        labels[mask] = 1
        return labels
    labels = watershed(relief, markers, mask=mask).astype(np.int32)
    labels[mask & (labels == 0)] = 1
    return labels


def border_step(height: np.ndarray, a: np.ndarray, b: np.ndarray, band: np.ndarray
                ) -> float:
    """The step in height across the border of two adjacent regions (bool masks a, b): the
    difference of the median heights of each region within ``band`` (a structuring element)
    of the other; NaN if they do not touch."""
    rows, cols = np.nonzero(a | b)
    if rows.size == 0:
        return float("nan")
    r = band.shape[0] // 2 + 1  # work in the pair's bounding box, padded by the band
    box = (slice(max(rows.min() - r, 0), rows.max() + r + 1),
           slice(max(cols.min() - r, 0), cols.max() + r + 1))
    a, b, height = a[box], b[box], height[box]
    near_b = ndi.binary_dilation(b, band) & a
    near_a = ndi.binary_dilation(a, band) & b
    ha, hb = height[near_b], height[near_a]
    ha, hb = ha[np.isfinite(ha)], hb[np.isfinite(hb)]
    if ha.size == 0 or hb.size == 0:
        return float("nan")
    return float(abs(np.median(ha) - np.median(hb)))


def _neighbours(labels: np.ndarray) -> set[tuple[int, int]]:
    """Pairs (i < j) of 8-adjacent labels > 0."""
    pairs = set()
    for a, b in ((labels[:, :-1], labels[:, 1:]), (labels[:-1, :], labels[1:, :]),
                 (labels[:-1, :-1], labels[1:, 1:]), (labels[:-1, 1:], labels[1:, :-1])):
        touch = (a != b) & (a > 0) & (b > 0)
        lo = np.minimum(a[touch], b[touch])
        hi = np.maximum(a[touch], b[touch])
        pairs.update(zip(lo.tolist(), hi.tolist(), strict=True))
    return pairs


def merge_layer_regions(height: np.ndarray, labels: np.ndarray, max_step_m: float,
                        band_px: int) -> np.ndarray:
    """Greedy merging of adjacent regions whose border step (:func:`border_step`, bands of
    ``band_px``) is below ``max_step_m``, the smallest step first, the steps of a merged
    region recomputed; returns labels renumbered 1…K (0 stays 0)."""
    labels = labels.copy()
    band = disk(max(1, band_px)).astype(bool)
    steps = {pair: border_step(height, labels == pair[0], labels == pair[1], band)
             for pair in _neighbours(labels)}
    while steps:
        pair, step = min(steps.items(), key=lambda kv: (np.inf if np.isnan(kv[1]) else kv[1],
                                                         kv[0]))
        if not step < max_step_m:
            break
        keep, gone = pair
        labels[labels == gone] = keep
        touched = {q for p in steps if gone in p or keep in p for q in p} - {keep, gone}
        steps = {p: v for p, v in steps.items() if gone not in p and keep not in p}
        merged = labels == keep
        for other in touched:
            steps[(min(keep, other), max(keep, other))] = border_step(
                height, merged, labels == other, band)
    _, renumbered = np.unique(labels, return_inverse=True)
    renumbered = renumbered.reshape(labels.shape).astype(np.int32)
    return renumbered if (labels == 0).any() else renumbered + 1


def clustered_depth(height: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The clustered depth image D: each region's median height written over it [m] (NaN
    outside the regions); and the medians (K + 1,), index = label (entry 0 unused, NaN)."""
    k = int(labels.max())
    medians = np.full(k + 1, np.nan)
    if k == 0:
        return np.full(height.shape, np.nan), medians
    ids = np.arange(1, k + 1)
    values = np.where(np.isfinite(height), height, 0.0)
    medians[1:] = ndi.median(values, labels, ids)
    present = np.bincount(labels.ravel(), minlength=k + 1) > 0
    medians[~present] = np.nan
    D = np.where(labels > 0, medians[labels], np.nan)
    return D, medians


def highest_region(medians: np.ndarray) -> int:
    """The label of the region with the highest median (0 when there is none)."""
    if medians.size <= 1 or not np.isfinite(medians[1:]).any():
        return 0
    return 1 + int(np.nanargmax(medians[1:]))


def layer_rise(medians: np.ndarray, labels: np.ndarray, top: int, min_area_px: float
               ) -> float:
    """How far the highest region ``top`` rises above the lowest layer [m]: its median
    minus the lowest median of the other regions at least ``min_area_px`` large (0 when
    there is none).

    Against the lowest region, not the median of all other pixels: a flap that is larger
    than the part it covers overhangs onto the table, and the flap's own parts (split by the
    hinge's bulge or the watershed) then make up most of "the rest", whose median is the
    flap's height again; the layer a fold lies on is the lowest one."""
    areas = np.bincount(labels.ravel(), minlength=len(medians))
    others = [k for k in range(1, len(medians))
              if k != top and areas[k] >= min_area_px and np.isfinite(medians[k])]
    if top == 0 or not others:
        return 0.0
    return float(medians[top] - min(medians[k] for k in others))

"""Geodesic distances on the depth surface by fast marching (§II-A: "for each p_i ∈ P, we
compute the geodesic distance g_i with respect to p, using the Fast Marching algorithm").

The surface is the depth image seen as a height field. A pixel at depth z spans
``s = z / f`` metres, so one pixel step along the image costs ``√(1 + |∇d / s|²)`` pixels of
surface length, with ∇d the depth change per pixel [m/px]. Fast marching
(scikit-fmm's ``travel_time``, Sethian's method) solves ``|∇T| = cost`` with this isotropic
cost — the same embedding Ling and Jacobs use for the geodesic-intensity histogram that the
GDH follows, and, like theirs, it charges the steepest-slope stretch in every direction.
Distances come out in pixels at the patch's depth: on a flat fronto-parallel patch the
geodesic distance is the pixel distance, and a fold of height h adds about ``h · f / z``.

Pixels without depth are impassable (masked for the marching) and get no distance.
"""

from __future__ import annotations

import functools

import numpy as np
import skfmm
from numpy.typing import NDArray
from scipy import ndimage

FloatArray = NDArray[np.float64]


def smooth_depth(depth: FloatArray, sigma_px: float) -> FloatArray:
    """NaN-aware Gaussian smoothing of a depth image [m] (normalised convolution: holes do
    not bleed in and stay NaN); ``sigma_px`` 0 returns the input. Sensor noise of a few
    millimetres between pixels a couple of millimetres apart would otherwise dominate the
    surface metric."""
    if sigma_px <= 0:
        return depth
    valid = np.isfinite(depth)
    num = ndimage.gaussian_filter(np.where(valid, depth, 0.0), sigma_px, mode="nearest")
    den = ndimage.gaussian_filter(valid.astype(float), sigma_px, mode="nearest")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(valid & (den > 1e-6), num / den, np.nan)


def surface_step_cost(depth: FloatArray, focal_px: float) -> FloatArray:
    """Per-pixel cost ``√(1 + |∇d|² / s²)``, s = z / f, of a depth image [m]; NaN where there
    is no depth. The gradient uses central differences (one-sided next to holes: the holes
    are first filled from their nearest valid pixel, for the gradient only)."""
    valid = np.isfinite(depth)
    if not valid.any():
        return np.full(depth.shape, np.nan)
    filled = depth
    if not valid.all():
        idx = ndimage.distance_transform_edt(~valid, return_distances=False,
                                             return_indices=True)
        filled = depth[tuple(idx)]
    if min(depth.shape) >= 2:
        gy, gx = np.gradient(filled)
    else:
        gy = gx = np.zeros_like(filled)
    s = filled / focal_px
    cost = np.sqrt(1.0 + (gx * gx + gy * gy) / (s * s))
    return np.where(valid, cost, np.nan)


def geodesic_distances(cost: FloatArray, center_rc: tuple[int, int]) -> FloatArray:
    """Geodesic distance [px] from ``center_rc`` to every pixel of a cost patch
    (:func:`surface_step_cost`), by fast marching; NaN where the cost is NaN or the pixel
    cannot be reached without crossing one.

    The source is the zero level set of ``‖x − p‖ − ½`` (the circle of half a pixel about
    the centre); its half-pixel radius, times the centre's cost, is added back.

    Raises:
        ValueError: the centre is outside the patch or has no depth.
    """
    cost = np.asarray(cost, dtype=np.float64)
    r, c = int(center_rc[0]), int(center_rc[1])
    if cost.ndim != 2 or not (0 <= r < cost.shape[0] and 0 <= c < cost.shape[1]):
        raise ValueError(f"center_rc {center_rc} is not inside a 2-D patch of {cost.shape}")
    if not np.isfinite(cost[r, c]):
        raise ValueError(f"center_rc {center_rc} has no depth")
    out = np.full(cost.shape, np.nan)
    out[r, c] = 0.0
    if cost.size == 1:
        return out
    phi = _source_level_set(cost.shape, r, c)
    blocked = ~np.isfinite(cost)
    speed = 1.0 / np.where(blocked, 1.0, cost)
    if blocked.any():
        phi = np.ma.MaskedArray(phi, blocked)
    try:
        t = skfmm.travel_time(phi, speed, dx=1.0)
    except ValueError:  # no zero contour reachable (the centre walled in by holes)
        return out
    t_arr = np.ma.filled(np.ma.asarray(t, dtype=np.float64), np.nan)
    dist = t_arr + 0.5 * cost[r, c]
    dist[r, c] = 0.0
    return np.where(blocked, np.nan, dist)


@functools.lru_cache(maxsize=16)
def _source_level_set(shape: tuple[int, int], r: int, c: int) -> FloatArray:
    """``‖x − (r, c)‖ − ½`` on a patch (cached: every dense patch has the same one)."""
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    phi = np.hypot(yy - r, xx - c) - 0.5
    phi.setflags(write=False)
    return phi

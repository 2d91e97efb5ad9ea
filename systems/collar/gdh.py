"""The Geodesic-Depth Histogram (GDH), the depth feature of §II-A: the joint distribution of
geodesic distance and depth within the patch P about a grid point p.

Following the paper's three steps: the joint space (geodesic distance g × depth d) is split
into 11 × 8 intervals; for each p_i ∈ P the geodesic distance g_i to p comes from fast
marching (:mod:`systems.collar.geodesic`); each pair (d_i, g_i) fills its bin; the bins,
concatenated, are the 88-d descriptor. The paper does not spell out the normalisation or the
axes' ranges; ours (see :class:`~systems.collar.params.FeatureParams`): depth relative to the
centre, d_i − d_p, so the descriptor does not change with the camera's height; the geodesic
axis in pixels at the patch's depth up to the corner of a flat patch; the histogram
normalised to sum 1 over the pixels with depth (as a distribution, like Ling and Jacobs'
geodesic-intensity histogram), so holes in the depth do not change its scale.

Bin layout: index ``k = geodesic_bin · depth_bins + depth_bin``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from systems.collar.geodesic import geodesic_distances, smooth_depth, surface_step_cost
from systems.collar.grid import DenseGrid
from systems.collar.params import FeatureParams

FloatArray = NDArray[np.float64]


def geodesic_bin_edges(params: FeatureParams) -> FloatArray:
    """Edges [px] of the geodesic axis: 0 … √2 · r in ``gdh_geodesic_bins`` equal bins."""
    g_max = math.sqrt(2.0) * params.patch_radius_px
    return np.linspace(0.0, g_max, params.gdh_geodesic_bins + 1)


def depth_bin_edges(params: FeatureParams) -> FloatArray:
    """Edges [m] of the relative-depth axis d_i − d_p: bins of ``gdh_depth_bin_m``, the bin
    ``(depth_bins − 1) // 2`` centred on 0 (negative = nearer the camera than the centre)."""
    n, w = params.gdh_depth_bins, params.gdh_depth_bin_m
    zero_bin = (n - 1) // 2
    return (np.arange(n + 1) - zero_bin - 0.5) * w


def _uniform_bin(values: FloatArray, lo: float, width: float, n: int) -> NDArray[np.int64]:
    """Bin of each value in n bins of ``width`` from ``lo``, values beyond the end edges
    clipped into the end bins."""
    return np.clip(np.floor((values - lo) / width), 0, n - 1).astype(np.int64)


def gdh_histogram(relative_depth: FloatArray, geodesic: FloatArray,
                  params: FeatureParams) -> FloatArray:
    """The 88-d GDH of one patch from its relative depths d_i − d_p [m] and geodesic
    distances g_i [px] (NaN = no depth / unreachable, left out), normalised to sum 1; all
    zeros when no pixel has both."""
    d = np.asarray(relative_depth, dtype=float).ravel()
    g = np.asarray(geodesic, dtype=float).ravel()
    ok = np.isfinite(d) & np.isfinite(g)
    n_ok = int(ok.sum())
    if n_ok == 0:
        return np.zeros(params.gdh_dim)
    g_edges, d_edges = geodesic_bin_edges(params), depth_bin_edges(params)
    gi = _uniform_bin(g[ok], 0.0, g_edges[1] - g_edges[0], params.gdh_geodesic_bins)
    di = _uniform_bin(d[ok], d_edges[0], params.gdh_depth_bin_m, params.gdh_depth_bins)
    counts = np.bincount(gi * params.gdh_depth_bins + di, minlength=params.gdh_dim)
    return counts / n_ok


def patch_gdh(depth_patch: FloatArray, cost_patch: FloatArray,
              params: FeatureParams) -> FloatArray | None:
    """GDH of a square patch about its centre pixel, or None when the centre has no depth or
    fewer than ``gdh_min_valid_fraction`` of the patch has depth.

    ``cost_patch`` is :func:`~systems.collar.geodesic.surface_step_cost` of the patch (or the
    matching slice of the whole image's).
    """
    r, c = depth_patch.shape[0] // 2, depth_patch.shape[1] // 2
    d_p = depth_patch[r, c]
    valid = np.isfinite(depth_patch)
    if not np.isfinite(d_p) or valid.mean() < params.gdh_min_valid_fraction:
        return None
    g = geodesic_distances(cost_patch, (r, c))
    return gdh_histogram(depth_patch - d_p, g, params)


def dense_gdh(depth: FloatArray, grid: DenseGrid,
              params: FeatureParams) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """GDHs of every grid point (row-major) of a depth image [m] (NaN = no return), after
    :func:`~systems.collar.geodesic.smooth_depth`: the (N, 88) descriptors (zero rows where
    invalid) and the (N,) validity."""
    n = grid.size
    out = np.zeros((n, params.gdh_dim), np.float32)
    valid = np.zeros(n, bool)
    if n == 0:
        return out, valid
    depth = smooth_depth(depth, params.gdh_depth_smoothing_px)
    cost = surface_step_cost(depth, params.focal_px)
    rad = params.patch_radius_px
    for k, (r, c) in enumerate(grid.points_rc()):
        sl = (slice(r - rad, r + rad + 1), slice(c - rad, c + rad + 1))
        h = patch_gdh(depth[sl], cost[sl], params)
        if h is not None:
            out[k] = h
            valid[k] = True
    return out, valid

"""Surface features of an organized grid: MLS smoothing and normals, spherical angles of the
normals, and the convexity map (point-cloud paper §II-B.1–2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from systems.grasp import kernels
from systems.grasp.cloud import FloatArray, kdtree_neighbors, pixel_footprint, valid_mask


@dataclass(frozen=True, eq=False)
class SurfaceGrid:
    """MLS result on a grid: smoothed points and unit normals (H, W, 3), surface variation
    ``λ0 / (λ0 + λ1 + λ2)`` (H, W); NaN where the input had no point or too few neighbours."""

    points: FloatArray
    normals: FloatArray
    curvature: FloatArray

    @property
    def valid(self) -> NDArray[np.bool_]:
        return valid_mask(self.points) & valid_mask(self.normals)


def mls_smooth(
    grid: FloatArray,
    up: FloatArray,
    *,
    radius_m: float,
    order: int = 2,
    window_px: int | None = None,
    samples_per_side: int = 5,
    neighbors: str = "grid",
    max_step_m: float | None = None,
) -> SurfaceGrid:
    """Moving least squares (Alexa et al. 2003, the paper's ref. [15]) on an organized grid.

    Each point is projected onto a weighted local polynomial surface fitted to its neighbours
    within ``radius_m`` (Gaussian weights ``exp(−d²/r²)``): a plane for ``order`` 1, a quadric
    height field over the local plane for ``order`` 2 (PCL's default); the normal is the
    polynomial surface's normal at the projected point, oriented along ``up``.

    ``neighbors`` "grid" takes the candidates from a pixel window and keeps those within
    ``radius_m`` in 3-D — a radius search that uses the organization. The window has
    ``samples_per_side``² samples spread (every k-th pixel) to span ``radius_m`` at the grid's
    pixel footprint, so a large radius smooths more at the same cost; ``window_px`` instead
    gives a dense window of that side. ``max_step_m`` (grid only) makes the neighbourhood a
    cylinder along ``up``: lateral distance within ``radius_m``, height difference within
    ``max_step_m`` — robust to depth noise along the view, which in a sphere would leave a
    noisy point without neighbours and so unsmoothed (see
    :func:`systems.grasp.kernels.mls_grid`). "kdtree" runs Open3D's KD-tree hybrid search
    (radius ``radius_m``, at most 64 neighbours, a sphere), for clouds whose grid neighbours
    are not their 3-D neighbours.

    Raises:
        ValueError: bad ``radius_m``, ``order``, ``window_px``, ``samples_per_side`` or
            ``neighbors``.
    """
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ValueError(f"radius_m must be finite and positive, got {radius_m!r}")
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order!r}")
    if neighbors not in ("grid", "kdtree"):
        raise ValueError(f"neighbors must be 'grid' or 'kdtree', got {neighbors!r}")
    for name, value in (("window_px", window_px), ("samples_per_side", samples_per_side)):
        if value is not None and (isinstance(value, bool) or value < 3 or value % 2 == 0):
            raise ValueError(f"{name} must be an odd integer ≥ 3, got {value!r}")
    if grid.ndim != 3 or grid.shape[2] != 3:
        raise ValueError(f"grid must be (H, W, 3), got {grid.shape}")
    if max_step_m is not None and not (math.isfinite(max_step_m) and max_step_m > 0):
        raise ValueError(f"max_step_m must be finite and positive, got {max_step_m!r}")
    up = np.ascontiguousarray(up, dtype=np.float64)
    if window_px is not None:
        half, dilation = window_px // 2, 1
    else:
        half = samples_per_side // 2
        fp = pixel_footprint(grid, up)
        dilation = 1 if not (math.isfinite(fp) and fp > 0) else round(radius_m / (half * fp))
        dilation = max(1, int(dilation))
    grid = np.ascontiguousarray(grid, dtype=np.float64)
    if neighbors == "grid":
        step = 0.0 if max_step_m is None else float(max_step_m)
        pts, nrm, curv = kernels.mls_grid(
            grid, half, dilation, float(radius_m), int(order), up, step
        )
        return SurfaceGrid(pts, nrm, curv)
    valid = valid_mask(grid)
    H, W = valid.shape
    flat = grid[valid]
    nbr = kdtree_neighbors(flat, radius_m, 64) if flat.shape[0] else np.zeros((0, 1), np.int64)
    proj, nrm, curv = kernels.mls_neighbors(flat, nbr, float(radius_m), int(order), up)
    out_p = np.full((H, W, 3), np.nan)
    out_n = np.full((H, W, 3), np.nan)
    out_c = np.full((H, W), np.nan)
    out_p[valid] = proj
    out_n[valid] = nrm
    out_c[valid] = curv
    return SurfaceGrid(out_p, out_n, out_c)


def spherical_angles(normals: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The normal's spherical angles (φ, θ) of §II-B.1 [rad]:

    ``φ = atan(n_z / n_y)`` (azimuth), ``θ = atan(√(n_z² + n_y²) / n_x)`` (inclination),

    evaluated with the quadrant-aware ``atan2`` so that φ ∈ (−π, π] and θ ∈ [0, π] cover the
    sphere without the sign folds of ``atan``. The polar axis is x: for a camera looking down
    at cloth (normals near ∓z) the angles stay far from the pole and from the φ = ±π cut.
    """
    nx, ny, nz = normals[..., 0], normals[..., 1], normals[..., 2]
    phi = np.arctan2(nz, ny)
    theta = np.arctan2(np.hypot(nz, ny), nx)
    return phi, theta


def angle_bin_labels(
    a: FloatArray,
    b: FloatArray,
    bins: tuple[int, int],
    ranges: tuple[tuple[float, float], tuple[float, float]],
    offset_half_bin: bool = True,
) -> NDArray[np.int32]:
    """Joint 2-D histogram bin (row-major, ``bins[0] × bins[1]``) of angle pairs, −1 where an
    angle is NaN. ``offset_half_bin`` shifts the bin edges by half a bin, so that the round
    angles of a camera-facing plane (φ = −π/2, θ = π/2) sit at bin centres rather than on
    edges, where sensor noise would split a flat surface over four bins."""
    out = np.full(a.shape, -1, dtype=np.int32)
    ok = np.isfinite(a) & np.isfinite(b)
    idx = []
    for vals, n, (lo, hi) in ((a[ok], bins[0], ranges[0]), (b[ok], bins[1], ranges[1])):
        width = (hi - lo) / n
        shift = 0.5 * width if offset_half_bin else 0.0
        k = np.floor((vals - lo + shift) / width).astype(np.int64)
        periodic = math.isclose(hi - lo, 2 * math.pi)
        k = np.mod(k, n) if periodic else np.clip(k, 0, n - 1)
        idx.append(k)
    out[ok] = (idx[0] * bins[1] + idx[1]).astype(np.int32)
    return out


def convexity_map(
    points: FloatArray,
    normals: FloatArray,
    *,
    angle_threshold_deg: float = 5.0,
) -> NDArray[np.bool_]:
    """Convex points of §II-B.2 (Stein et al. 2014, eq. 1) on an organized grid.

    Each point p1 (normal n1) forms a 9-point patch with its 3 × 3 grid neighbours p2 (n2).
    The connection is checked only when the normals differ by more than
    ``angle_threshold_deg``; it is convex when ``n1 · d̂ − n2 · d̂ > 0`` with
    ``d̂ = (p1 − p2)/‖p1 − p2‖`` (eq. 1). A point is convex when it has at least one checked
    connection and all of them are convex; so a flat (or uniformly tilted) patch, with no
    checked connection, is not convex.

    Raises:
        ValueError: mismatched shapes or a threshold outside (0, 180).
    """
    if points.shape != normals.shape or points.ndim != 3 or points.shape[2] != 3:
        raise ValueError(
            f"points and normals must both be (H, W, 3), got {points.shape} and {normals.shape}"
        )
    if not 0 < angle_threshold_deg < 180:
        raise ValueError(f"angle_threshold_deg must be in (0, 180), got {angle_threshold_deg!r}")
    cos_t = math.cos(math.radians(angle_threshold_deg))
    return kernels.convexity_grid(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(normals, dtype=np.float64), cos_t,
    )

"""Fixed-radius neighbour sums over a point cloud (numba), shared by WiLD, RSD and normals.

The points are sorted into a uniform grid of cubic cells of side h (1 cm by default; one
grid serves every radius r), so every neighbour of a point within r lies in the cells at
most s = ⌈r / h⌉ cells away. Cells that differ only in x have consecutive keys, so each run
of such cells is one contiguous range of the sorted points (``cell_rows``). The kernels run
in parallel over occupied cells (``numba.prange``): for each cell they look up those ranges
once (binary search in the sorted cell keys), then loop over the cell's points × the
ranges' points. Memory is O(N): no neighbour lists are stored, unlike a KD-tree radius
search followed by a sparse matrix, which on a 1 M-point cloud with a few thousand
neighbours per point would need tens of gigabytes.

The inner loops are branch-free (a neighbour's weight is 1 inside the radius and 0 outside)
over coordinates stored as separate rows (``RadiusGrid.xyz``, shape (3, N)). Every kernel
works on the points sorted by cell and returns its results in that order;
``RadiusGrid.unsort`` puts them back in the caller's order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
"""LLVM fast-math flags without "nnan"/"ninf", so that NaN checks keep working. The kernels'
callees are ``inline="always"``, so that their rounding does not depend on what numba's
cache held (see `systems.cloth.kernels.FASTMATH`)."""


@dataclass(frozen=True)
class RadiusGrid:
    """Points bucketed in cubic cells of side ``cell_m``.

    ``xyz`` (3, N) are the input points in cell order, ``order`` maps back (``xyz.T ==
    input[order]``), ``cell_keys`` are the sorted distinct keys of the occupied cells,
    ``cell_starts`` (M + 1) the ranges of each cell's points and ``dims`` the grid size.
    """

    xyz: np.ndarray
    order: np.ndarray
    cell_keys: np.ndarray
    cell_starts: np.ndarray
    dims: np.ndarray
    cell_m: float

    def unsort(self, values_sorted: np.ndarray) -> np.ndarray:
        """Per-point values computed in grid order (first axis), back in input order."""
        out = np.empty_like(values_sorted)
        out[self.order] = values_sorted
        return out

    def sort(self, values: np.ndarray) -> np.ndarray:
        """Per-point values (first axis) in input order, in grid order."""
        return np.ascontiguousarray(np.asarray(values)[self.order])


def cell_rows(cell_m: float, radius_m: float) -> np.ndarray:
    """The runs of cells, relative to a centre cell, that can hold a point within
    ``radius_m`` of one of its points, as rows (o_y, o_z, o_x_max): the cells (o_x, o_y, o_z)
    with |o_x| ≤ o_x_max. A cell qualifies when the gap between it and the centre cell,
    h·√Σ max(|o|−1, 0)² (h = ``cell_m``), is at most the radius. Cells of one row have
    consecutive keys, so their points are one contiguous range of the sorted points."""
    s = int(np.ceil(radius_m / cell_m - 1e-9))
    rows = []
    for oz in range(-s, s + 1):
        for oy in range(-s, s + 1):
            g2 = (max(abs(oy) - 1, 0) ** 2 + max(abs(oz) - 1, 0) ** 2) * cell_m**2
            room = radius_m**2 * (1 + 1e-9) - g2
            if room < 0:
                continue
            ox_max = min(s, int(np.floor(np.sqrt(room) / cell_m + 1e-9)) + 1)
            rows.append((oy, oz, ox_max))
    return np.asarray(rows, dtype=np.int64)


def build_grid(points: np.ndarray, cell_m: float) -> RadiusGrid:
    """Buckets finite (N, 3) points in cubic cells of side ``cell_m``."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    if not cell_m > 0.0:
        raise ValueError(f"the grid cell must be positive, got {cell_m}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points contain NaN or inf; drop them first")
    if len(points) == 0:
        empty = np.zeros(0, np.int64)
        return RadiusGrid(np.zeros((3, 0)), empty, empty, np.zeros(1, np.int64),
                          np.ones(3, np.int64), float(cell_m))
    lo = points.min(axis=0)
    ijk = np.floor((points - lo) / cell_m).astype(np.int64)
    dims = ijk.max(axis=0) + 1
    if float(dims[0]) * float(dims[1]) * float(dims[2]) > 2.0**62:
        raise ValueError(f"cloud extent {np.ptp(points, axis=0)} m is too large for a "
                         f"grid of {cell_m} m cells")
    keys = ijk[:, 0] + dims[0] * (ijk[:, 1] + dims[1] * ijk[:, 2])
    order = np.argsort(keys)
    keys_sorted = keys[order]
    starts = np.flatnonzero(np.diff(keys_sorted)) + 1
    cell_starts = np.concatenate(([0], starts, [len(points)])).astype(np.int64)
    cell_keys = np.ascontiguousarray(keys_sorted[cell_starts[:-1]])
    return RadiusGrid(np.ascontiguousarray(points[order].T), order, cell_keys, cell_starts,
                      dims, float(cell_m))


@njit(cache=True, inline="always")
def _neighbour_ranges(c, cell_keys, cell_starts, dims, rows, lo_out, hi_out):
    """Fills the [lo, hi) point ranges of the cell rows around cell c (see ``cell_rows``);
    returns how many are non-empty."""
    key = cell_keys[c]
    nx, ny, nz = dims[0], dims[1], dims[2]
    iz = key // (nx * ny)
    rem = key - iz * nx * ny
    iy = rem // nx
    ix = rem - iy * nx
    m = 0
    for t in range(rows.shape[0]):
        y = iy + rows[t, 0]
        z = iz + rows[t, 1]
        if y < 0 or y >= ny or z < 0 or z >= nz:
            continue
        base = nx * (y + ny * z)
        k_lo = base + max(ix - rows[t, 2], 0)
        k_hi = base + min(ix + rows[t, 2], nx - 1)
        a = np.searchsorted(cell_keys, k_lo)
        b = np.searchsorted(cell_keys, k_hi, side="right")
        if a < b:
            lo_out[m] = cell_starts[a]
            hi_out[m] = cell_starts[b]
            m += 1
    return m


@njit(cache=True, inline="always")
def smallest_eigenvector(a00, a01, a02, a11, a12, a22):
    """Unit eigenvector of the smallest eigenvalue of a symmetric 3 × 3 matrix and the
    eigenvalues (λ_min, λ_mid, λ_max): trigonometric eigenvalues, then the largest cross
    product of two rows of (A − λ_min I). NaN vector when it is not unique."""
    scale = max(abs(a00), abs(a01), abs(a02), abs(a11), abs(a12), abs(a22))
    if scale == 0.0 or not math.isfinite(scale):
        return np.nan, np.nan, np.nan, 0.0, 0.0, 0.0
    a00 /= scale
    a01 /= scale
    a02 /= scale
    a11 /= scale
    a12 /= scale
    a22 /= scale
    q = (a00 + a11 + a22) / 3.0
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    if p < 1e-15:  # A = q I: every direction is an eigenvector
        return np.nan, np.nan, np.nan, q * scale, q * scale, q * scale
    det = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
           + a02 * (a01 * a12 - b11 * a02)) / (p * p * p)
    r = min(max(0.5 * det, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    l_max = q + 2.0 * p * math.cos(phi)
    l_min = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    l_mid = 3.0 * q - l_max - l_min
    r0x, r0y, r0z = a00 - l_min, a01, a02
    r1x, r1y, r1z = a01, a11 - l_min, a12
    r2x, r2y, r2z = a02, a12, a22 - l_min
    c01x, c01y, c01z = r0y * r1z - r0z * r1y, r0z * r1x - r0x * r1z, r0x * r1y - r0y * r1x
    c02x, c02y, c02z = r0y * r2z - r0z * r2y, r0z * r2x - r0x * r2z, r0x * r2y - r0y * r2x
    c12x, c12y, c12z = r1y * r2z - r1z * r2y, r1z * r2x - r1x * r2z, r1x * r2y - r1y * r2x
    d01 = c01x * c01x + c01y * c01y + c01z * c01z
    d02 = c02x * c02x + c02y * c02y + c02z * c02z
    d12 = c12x * c12x + c12y * c12y + c12z * c12z
    if d01 >= d02 and d01 >= d12:
        vx, vy, vz, d = c01x, c01y, c01z, d01
    elif d02 >= d12:
        vx, vy, vz, d = c02x, c02y, c02z, d02
    else:
        vx, vy, vz, d = c12x, c12y, c12z, d12
    if not d > 1e-24:
        return np.nan, np.nan, np.nan, l_min * scale, l_mid * scale, l_max * scale
    n = math.sqrt(d)
    return vx / n, vy / n, vz / n, l_min * scale, l_mid * scale, l_max * scale


@njit(parallel=True, cache=True, fastmath=FASTMATH)
def normals_kernel(xyz, cell_keys, cell_starts, dims, rows, radius, min_neighbours):
    """PCA normal of each point over its neighbours within ``radius`` (itself included):
    the eigenvector of the smallest eigenvalue of the neighbourhood covariance. Returns
    normals (N, 3) (NaN rows where fewer than ``min_neighbours`` points or degenerate) and
    the neighbour counts (N,)."""
    n_pts = xyz.shape[1]
    X, Y, Z = xyz[0], xyz[1], xyz[2]
    normals = np.full((n_pts, 3), np.nan)
    counts = np.zeros(n_pts, np.int64)
    r2 = radius * radius
    n_rows = rows.shape[0]
    for c in prange(cell_keys.shape[0]):
        lo = np.empty(n_rows, np.int64)
        hi = np.empty(n_rows, np.int64)
        m = _neighbour_ranges(c, cell_keys, cell_starts, dims, rows, lo, hi)
        for i in range(cell_starts[c], cell_starts[c + 1]):
            px, py, pz = X[i], Y[i], Z[i]
            cnt = 0.0
            sx = 0.0
            sy = 0.0
            sz = 0.0
            sxx = 0.0
            sxy = 0.0
            sxz = 0.0
            syy = 0.0
            syz = 0.0
            szz = 0.0
            for b in range(m):
                for j in range(lo[b], hi[b]):
                    dx = X[j] - px
                    dy = Y[j] - py
                    dz = Z[j] - pz
                    w = 1.0 if dx * dx + dy * dy + dz * dz <= r2 else 0.0
                    wx = w * dx
                    wy = w * dy
                    wz = w * dz
                    cnt += w
                    sx += wx
                    sy += wy
                    sz += wz
                    sxx += wx * dx
                    sxy += wx * dy
                    sxz += wx * dz
                    syy += wy * dy
                    syz += wy * dz
                    szz += wz * dz
            counts[i] = int(cnt)
            if cnt < min_neighbours:
                continue
            mx, my, mz = sx / cnt, sy / cnt, sz / cnt
            nx_, ny_, nz_, _, _, _ = smallest_eigenvector(
                sxx / cnt - mx * mx, sxy / cnt - mx * my, sxz / cnt - mx * mz,
                syy / cnt - my * my, syz / cnt - my * mz, szz / cnt - mz * mz)
            normals[i, 0] = nx_
            normals[i, 1] = ny_
            normals[i, 2] = nz_
    return normals, counts


@njit(parallel=True, cache=True, fastmath=FASTMATH)
def wild_kernel(xyz, nrm, valid, cell_keys, cell_starts, dims, rows, radius):
    """Eq. 7 for every point: WiLD(i) = (1/φ) Σ_{j∈Φ} n_i · n_j = n_i · (Σ_{j∈Φ} n_j) / φ,
    Φ the φ other points (j ≠ i) with a valid normal within ``radius`` of i.

    ``nrm`` (3, N) are unit normals with zeros where ``valid`` (N,) is 0. The neighbour sum
    runs over all points within the radius, i included, and i's own term is taken out
    afterwards. Returns WiLD (N,) (NaN where n_i is invalid or Φ is empty) and φ (N,)."""
    n_pts = xyz.shape[1]
    X, Y, Z = xyz[0], xyz[1], xyz[2]
    NX, NY, NZ = nrm[0], nrm[1], nrm[2]
    wild = np.full(n_pts, np.nan)
    phi = np.zeros(n_pts, np.int64)
    r2 = radius * radius
    n_rows = rows.shape[0]
    for c in prange(cell_keys.shape[0]):
        lo = np.empty(n_rows, np.int64)
        hi = np.empty(n_rows, np.int64)
        m = _neighbour_ranges(c, cell_keys, cell_starts, dims, rows, lo, hi)
        for i in range(cell_starts[c], cell_starts[c + 1]):
            if valid[i] == 0.0:
                continue
            px, py, pz = X[i], Y[i], Z[i]
            cnt = 0.0
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for b in range(m):
                for j in range(lo[b], hi[b]):
                    dx = X[j] - px
                    dy = Y[j] - py
                    dz = Z[j] - pz
                    w = valid[j] if dx * dx + dy * dy + dz * dz <= r2 else 0.0
                    cnt += w
                    sx += w * NX[j]
                    sy += w * NY[j]
                    sz += w * NZ[j]
            cnt -= 1.0  # i itself is not in Φ
            sx -= NX[i]
            sy -= NY[i]
            sz -= NZ[i]
            phi[i] = int(cnt + 0.5)
            if cnt > 0.5:
                wild[i] = (NX[i] * sx + NY[i] * sy + NZ[i] * sz) / cnt
    return wild, phi


@njit(parallel=True, cache=True, fastmath=FASTMATH)
def rsd_min_radius_kernel(xyz, nrm, valid, cell_keys, cell_starts, dims, rows, radius,
                          n_bins, plane_radius):
    """Minimum surface radius of the RSD (Marton et al. 2010) for every point.

    For two points on a sphere (or a circle) of radius R at distance d whose normals make
    the angle α, d = √2 · R · √(1 − cos α) = R · x with x = 2 sin(α/2). The other points
    within ``radius`` are put in ``n_bins`` equal distance bins; in each bin the neighbour
    with the largest angle (orientation ignored: cos α = |n_i · n_j|) is kept, and R_min is
    the least-squares slope of d = R · x through those extreme (x, d) pairs, capped at
    ``plane_radius`` (which a plane, or a point without neighbours, gets). NaN where n_i is
    invalid. Returns R_min (N,) and the neighbour counts (N,)."""
    n_pts = xyz.shape[1]
    X, Y, Z = xyz[0], xyz[1], xyz[2]
    NX, NY, NZ = nrm[0], nrm[1], nrm[2]
    r_min = np.full(n_pts, np.nan)
    counts = np.zeros(n_pts, np.int64)
    r2 = radius * radius
    n_rows = rows.shape[0]
    for c in prange(cell_keys.shape[0]):
        lo = np.empty(n_rows, np.int64)
        hi = np.empty(n_rows, np.int64)
        min_cos = np.empty(n_bins)
        bin_d = np.empty(n_bins)
        m = _neighbour_ranges(c, cell_keys, cell_starts, dims, rows, lo, hi)
        for i in range(cell_starts[c], cell_starts[c + 1]):
            if valid[i] == 0.0:
                continue
            for b in range(n_bins):
                min_cos[b] = 2.0
                bin_d[b] = 0.0
            px, py, pz = X[i], Y[i], Z[i]
            nix, niy, niz = NX[i], NY[i], NZ[i]
            cnt = 0
            for b in range(m):
                for j in range(lo[b], hi[b]):
                    dx = X[j] - px
                    dy = Y[j] - py
                    dz = Z[j] - pz
                    dd = dx * dx + dy * dy + dz * dz
                    if dd <= r2 and j != i and valid[j] != 0.0:
                        cnt += 1
                        cs = abs(nix * NX[j] + niy * NY[j] + niz * NZ[j])
                        d = math.sqrt(dd)
                        k = min(int(n_bins * d / radius), n_bins - 1)
                        if cs < min_cos[k]:
                            min_cos[k] = cs
                            bin_d[k] = d
            counts[i] = cnt
            sxx = 0.0
            sxd = 0.0
            for b in range(n_bins):
                if min_cos[b] < 1.0:
                    x = math.sqrt(2.0 * (1.0 - min_cos[b]))
                    sxx += x * x
                    sxd += x * bin_d[b]
            if sxx > 0.0:
                r_min[i] = min(sxd / sxx, plane_radius)
            else:
                r_min[i] = plane_radius
    return r_min, counts


def normals_for_kernels(grid: RadiusGrid, normals: np.ndarray, *, in_grid_order: bool = False
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(3, N) normals in grid order with zeros where undefined, and the (N,) validity
    weights (1.0 / 0.0) that the kernels take. ``normals`` are in the caller's point order,
    or already in grid order with ``in_grid_order``."""
    normals = np.asarray(normals, dtype=np.float64)
    n_sorted = normals if in_grid_order else grid.sort(normals)
    valid = np.all(np.isfinite(n_sorted), axis=1)
    nrm = np.where(valid[:, None], n_sorted, 0.0)
    return np.ascontiguousarray(nrm.T), valid.astype(np.float64)

"""The Radius-based Surface Descriptor baseline (Marton et al. 2010; Estévez et al. §4.1, §5.2).

RSD describes a point by the radii of the surfaces through its neighbourhood. Two points on
a sphere of radius R at distance d whose normals make the angle α satisfy

    d(α) = √2 · R · √(1 − cos α)                       (Marton et al. 2010)

so the neighbours' (distance, angle) pairs bound the local radii: the neighbour with the
largest angle at a given distance lies along the direction of highest curvature. The
neighbours within the search radius are binned by distance, the extreme-angle neighbour of
each bin is kept, and the minimum radius R_min is the least-squares fit of d = R · x,
x = √(2(1 − cos α)), through them (``neighbours.rsd_min_radius_kernel``; we fit the exact
relation, not its small-angle form d ≈ R·α, so no empirical correction factor is needed).
Radii above ``plane_radius_m`` are capped there: a plane's radius is infinite.

The ironing paper compares WiLD against RSD's minimum radius pushed through the same
projection, band threshold (eq. 8) and path extraction; the band (L, H) for R_min is not
given in the paper. Our defaults, 0.01 m < R_min < 0.05 m, match WiLD's band on a cylinder:
there WiLD ≈ 1 − r²/(8 R²) for a neighbourhood of radius r = 0.03 m, so WiLD = 0.95 at
R ≈ 0.047 m and WiLD falls towards 0.4 as R approaches 0.014 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.ironing.neighbours import (
    build_grid,
    cell_rows,
    normals_for_kernels,
    rsd_min_radius_kernel,
)
from systems.ironing.wild import as_points, grid_normals, points_with_normals, unit_vector


@dataclass(frozen=True)
class RsdParams:
    """Parameters of the RSD baseline."""

    normal_radius_m: float = 0.02  # normal estimation radius, as for WiLD (§5.2)
    search_radius_m: float = 0.03  # RSD neighbourhood radius, as WiLD's r (eq. 7)
    n_distance_bins: int = 5  # distance subdivisions of the RSD histogram (Marton et al.)
    plane_radius_m: float = 0.2  # ours: the cap on radii, "plane radius" of Marton et al.
    low_m: float = 0.01  # ours: band lower bound on R_min, the role of L_t in eq. 8
    high_m: float = 0.05  # ours: band upper bound on R_min, the role of H_t in eq. 8
    min_normal_neighbours: int = 3  # ours: fewer points within the radius → no normal
    grid_cell_m: float = 0.01  # ours: cell of the neighbour-search grid (speed only)

    def __post_init__(self) -> None:
        if not (self.normal_radius_m > 0 and self.search_radius_m > 0 and self.grid_cell_m > 0
                and self.plane_radius_m > 0):
            raise ValueError(f"RsdParams radii must be positive: {self}")
        if self.n_distance_bins < 1:
            raise ValueError("n_distance_bins must be ≥ 1")
        if not 0 <= self.low_m < self.high_m:
            raise ValueError(f"RSD band needs 0 ≤ low_m < high_m, got {self.low_m}, "
                             f"{self.high_m}")


@dataclass(frozen=True)
class RsdResult:
    """R_min per point (N,) in metres (NaN where the normal is undefined), the number of
    neighbours used (N,) and the oriented normals (N, 3)."""

    r_min: np.ndarray
    neighbour_counts: np.ndarray
    normals: np.ndarray


def compute_rsd_min_radius(points: np.ndarray, normals: np.ndarray,
                           params: RsdParams = RsdParams()) -> tuple[np.ndarray, np.ndarray]:
    """R_min of the RSD at every point, given unit normals (orientation is ignored)."""
    points, normals = points_with_normals(points, normals)
    if len(points) == 0:
        return np.zeros(0), np.zeros(0, np.int64)
    grid = build_grid(points, params.grid_cell_m)
    nrm, valid = normals_for_kernels(grid, normals)
    r_min, counts = rsd_min_radius_kernel(
        grid.xyz, nrm, valid, grid.cell_keys, grid.cell_starts, grid.dims,
        cell_rows(grid.cell_m, params.search_radius_m), float(params.search_radius_m),
        int(params.n_distance_bins), float(params.plane_radius_m))
    return grid.unsort(r_min), grid.unsort(counts)


def rsd_descriptor(points: np.ndarray, params: RsdParams = RsdParams(),
                   up: np.ndarray = (0.0, 0.0, 1.0)) -> RsdResult:
    """Normals (radius ``normal_radius_m``) then R_min of the RSD on one neighbour grid."""
    points = as_points(points)
    if len(points) == 0:
        return RsdResult(np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3)))
    grid = build_grid(points, params.grid_cell_m)
    normals, _ = grid_normals(grid, params.normal_radius_m, unit_vector(up, "up"),
                               params.min_normal_neighbours)
    nrm, valid = normals_for_kernels(grid, normals, in_grid_order=True)
    r_min, counts = rsd_min_radius_kernel(
        grid.xyz, nrm, valid, grid.cell_keys, grid.cell_starts, grid.dims,
        cell_rows(grid.cell_m, params.search_radius_m), float(params.search_radius_m),
        int(params.n_distance_bins), float(params.plane_radius_m))
    return RsdResult(grid.unsort(r_min), grid.unsort(counts), grid.unsort(normals))

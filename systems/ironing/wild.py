"""The Wrinkleness Local Descriptor, WiLD (Estévez et al., §4.1, eq. 7).

    WiLD(i) = (1/φ) Σ_{j∈Φ} n_i · n_j                                         (eq. 7)

n_i the unit normal at point i (PCA over the neighbours within 0.02 m), Φ the set of φ
neighbouring points within r = 0.03 m. Implemented from the equation (not from the authors'
C++, which has an initialisation bug): the sum is rewritten as n_i · (Σ_{j∈Φ} n_j) / φ, so one
pass over the neighbours accumulates a vector sum per point (``neighbours.wild_kernel``). Φ
excludes i itself (it holds the *neighbouring* points; including i would add a constant
term 1/φ) and the points without a normal.

Normals are oriented to the side of ``up`` (the board normal): eq. 7 compares normal
*directions*, and unoriented PCA normals would give −1 between two points of one plane.
A plane has WiLD = 1; a fold edge tends to 0 (the paper states a range of [0, 1], but two
points whose normals are more than 90° apart give negative terms, so values lie in [−1, 1]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.ironing.neighbours import (
    RadiusGrid,
    build_grid,
    cell_rows,
    normals_for_kernels,
    normals_kernel,
    wild_kernel,
)


@dataclass(frozen=True)
class WildParams:
    """Parameters of the WiLD descriptor (values of §5.2)."""

    normal_radius_m: float = 0.02  # normal estimation radius (§5.2)
    wild_radius_m: float = 0.03  # r in eq. 7: radius of the neighbourhood Φ (§5.2)
    min_normal_neighbours: int = 3  # ours: fewer points within the radius → no normal
    grid_cell_m: float = 0.01  # ours: cell of the neighbour-search grid (speed only)

    def __post_init__(self) -> None:
        if not (self.normal_radius_m > 0 and self.wild_radius_m > 0 and self.grid_cell_m > 0):
            raise ValueError(f"WildParams radii and grid cell must be positive: {self}")
        if self.min_normal_neighbours < 3:
            raise ValueError("min_normal_neighbours must be ≥ 3 (a plane needs 3 points)")


@dataclass(frozen=True)
class WildResult:
    """WiLD per point (N,), NaN where undefined; φ (N,), the number of neighbours that
    entered eq. 7; and the oriented unit normals (N, 3), NaN rows where undefined."""

    wild: np.ndarray
    neighbour_counts: np.ndarray
    normals: np.ndarray


def as_points(points: np.ndarray) -> np.ndarray:
    """(N, 3) float64 view of ``points``; ValueError unless finite with that shape."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points contain NaN or inf; drop them first")
    return points


def unit_vector(v: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64).reshape(3)
    n = np.linalg.norm(v)
    if not (np.isfinite(n) and n > 0):
        raise ValueError(f"{name} must be a finite non-zero 3-vector, got {v}")
    return v / n


def grid_normals(grid: RadiusGrid, radius_m: float, up: np.ndarray, min_neighbours: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Oriented normals and neighbour counts in grid order."""
    normals, counts = normals_kernel(grid.xyz, grid.cell_keys, grid.cell_starts, grid.dims,
                                     cell_rows(grid.cell_m, radius_m), float(radius_m),
                                     int(min_neighbours))
    normals[normals @ up < 0.0] *= -1.0
    return normals, counts


def estimate_normals(
    points: np.ndarray,
    radius_m: float = 0.02,
    up: np.ndarray = (0.0, 0.0, 1.0),
    min_neighbours: int = 3,
    *,
    grid: RadiusGrid | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """PCA normals over all neighbours within ``radius_m`` (a pure radius search, like the
    paper's PCL normal estimation with a 0.02 m radius), flipped so that n · up ≥ 0.

    Returns the normals (N, 3) (NaN rows with fewer than ``min_neighbours`` points in the
    radius, or a degenerate neighbourhood) and the neighbour counts (N,, itself included).
    ``grid`` may be passed to share one neighbour grid between several passes.
    """
    points = as_points(points)
    up = unit_vector(up, "up")
    if len(points) == 0:
        return np.zeros((0, 3)), np.zeros(0, np.int64)
    grid = grid if grid is not None else build_grid(points, radius_m / 2)
    normals, counts = grid_normals(grid, radius_m, up, min_neighbours)
    return grid.unsort(normals), grid.unsort(counts)


def points_with_normals(points: np.ndarray, normals: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) points and their (N, 3) normals as float arrays; ValueError when they differ."""
    points = as_points(points)
    normals = np.asarray(normals, dtype=np.float64)
    if normals.shape != points.shape:
        raise ValueError(f"normals {normals.shape} must match points {points.shape}")
    return points, normals


def compute_wild(points: np.ndarray, normals: np.ndarray, radius_m: float = 0.03, *,
                 grid: RadiusGrid | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7 at every point given oriented unit normals: WiLD (N,) and φ (N,).

    Points whose normal is NaN are neither evaluated (WiLD NaN) nor counted in Φ; a point
    with no neighbour within ``radius_m`` has WiLD NaN.
    """
    points, normals = points_with_normals(points, normals)
    if len(points) == 0:
        return np.zeros(0), np.zeros(0, np.int64)
    grid = grid if grid is not None else build_grid(points, radius_m / 2)
    nrm, valid = normals_for_kernels(grid, normals)
    wild, phi = wild_kernel(grid.xyz, nrm, valid, grid.cell_keys, grid.cell_starts, grid.dims,
                            cell_rows(grid.cell_m, radius_m), float(radius_m))
    return grid.unsort(wild), grid.unsort(phi)


def wild_descriptor(points: np.ndarray, params: WildParams = WildParams(),
                    up: np.ndarray = (0.0, 0.0, 1.0)) -> WildResult:
    """Normals (radius ``normal_radius_m``, oriented to ``up``), then eq. 7 (radius r), on
    one shared neighbour grid."""
    points = as_points(points)
    up = unit_vector(up, "up")
    if len(points) == 0:
        return WildResult(np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3)))
    grid = build_grid(points, params.grid_cell_m)
    normals, _ = grid_normals(grid, params.normal_radius_m, up, params.min_normal_neighbours)
    nrm, valid = normals_for_kernels(grid, normals, in_grid_order=True)
    wild, phi = wild_kernel(grid.xyz, nrm, valid, grid.cell_keys, grid.cell_starts, grid.dims,
                            cell_rows(grid.cell_m, params.wild_radius_m),
                            float(params.wild_radius_m))
    return WildResult(grid.unsort(wild), grid.unsort(phi), grid.unsort(normals))

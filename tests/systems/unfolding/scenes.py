"""Constructed scenes for the unfolding tests: a garment laid on a table and folded
isometrically (``systems.cloth.folding.fold_layout``), seen from straight above as an
organized world-frame grid (the highest point of each cell, like a depth camera), z up,
the table at z = 0."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.cloth.folding import fold_layout
from systems.grasp.cloud import rasterize_top_down

SPACING_M = 0.002  # the camera's footprint on the table and the cloth's particle spacing
LAYER_M = 0.008  # one layer of cloth: its top surface above what it lies on
RECT = (0.40, 0.30)  # the rectangle's size [m], lower-left corner at the origin
FLAP_APEX = np.array([0.20, 0.48])  # the triangular flap on the edge y = 0.30, unfolded


@dataclass(frozen=True)
class Scene:
    grid_W: np.ndarray  # (H, W, 3) world points, NaN = no return
    fold_a: np.ndarray  # the true fold edge of the outline: two points (x, y) on its line
    fold_b: np.ndarray
    flap: np.ndarray  # (3, 2) the folded flap's triangle in (x, y), its tip last
    outline: np.ndarray  # (K, 2) the folded garment's outline in (x, y)


def _grid_points(xmin, xmax, ymin, ymax, spacing=SPACING_M) -> np.ndarray:
    x, y = np.meshgrid(np.arange(xmin, xmax + 1e-9, spacing),
                       np.arange(ymin, ymax + 1e-9, spacing))
    return np.column_stack([x.ravel(), y.ravel()])


def _in_triangle(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    a, b, c = tri

    def side(u, v):
        return (v[0] - u[0]) * (p[:, 1] - u[1]) - (v[1] - u[1]) * (p[:, 0] - u[0])

    s1, s2, s3 = side(a, b), side(b, c), side(c, a)
    return ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))


def _view_from_above(xy: np.ndarray, z: np.ndarray, noise_m: float, seed: int,
                     table: bool = True) -> np.ndarray:
    """The garment's top surface (z + one layer) and the table around it, one highest point
    per camera cell, with Gaussian depth noise."""
    garment = np.column_stack([xy, z + LAYER_M])
    points = [garment]
    if table:
        t = _grid_points(-0.15, RECT[0] + 0.15, -0.15, FLAP_APEX[1] + 0.12)
        points.append(np.column_stack([t, np.zeros(len(t))]))
    grid = rasterize_top_down(np.concatenate(points), np.array([0.0, 0.0, 1.0]), SPACING_M)
    rng = np.random.default_rng(seed)
    grid[..., 2] += rng.normal(0.0, noise_m, grid.shape[:2])
    return grid


def flat_rectangle(noise_m: float = 0.0005, seed: int = 0, table: bool = True) -> np.ndarray:
    """The rectangle lying flat, one layer: nothing to unfold."""
    xy = _grid_points(0.0, RECT[0], 0.0, RECT[1])
    return _view_from_above(xy, np.zeros(len(xy)), noise_m, seed, table)


def empty_table(noise_m: float = 0.0005, seed: int = 0) -> np.ndarray:
    t = _grid_points(-0.15, RECT[0] + 0.15, -0.15, FLAP_APEX[1] + 0.12)
    grid = rasterize_top_down(np.column_stack([t, np.zeros(len(t))]),
                              np.array([0.0, 0.0, 1.0]), SPACING_M)
    grid[..., 2] += np.random.default_rng(seed).normal(0.0, noise_m, grid.shape[:2])
    return grid


def _fold(xy: np.ndarray, point: np.ndarray, normal: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray]:
    return fold_layout(xy, np.zeros(len(xy)), point, normal, LAYER_M / 2)[:2]


def _folded_scene(xy: np.ndarray, point: np.ndarray, normal: np.ndarray, flap: np.ndarray,
                  outline: np.ndarray, noise_m: float, seed: int) -> Scene:
    """Folds the layout over the line through ``point`` ⟂ ``normal``. The folded garment's
    outline at the fold is the hinge's outer edge, the fold line moved a hinge radius (half
    a layer) towards the lifted side; the flap's corners are folded like the particles."""
    new_xy, new_z = _fold(xy, point, normal)
    n = normal / np.linalg.norm(normal)
    edge_point = point + (LAYER_M / 2) * n
    along = np.array([-n[1], n[0]])
    folded_flap, _ = _fold(flap, point, normal)
    return Scene(_view_from_above(new_xy, new_z, noise_m, seed), edge_point,
                 edge_point + along, folded_flap, outline)


def edge_flap(noise_m: float = 0.0005, seed: int = 0) -> Scene:
    """A rectangle with a triangular flap on its edge y = 0.30 (apex at FLAP_APEX), the flap
    folded over that edge onto the rectangle."""
    xy = _grid_points(0.0, RECT[0], 0.0, FLAP_APEX[1])
    tri = np.array([[0.0, RECT[1]], [RECT[0], RECT[1]], FLAP_APEX])
    xy = xy[(xy[:, 1] <= RECT[1]) | _in_triangle(xy, tri)]
    outline = np.array([[0.0, 0.0], [RECT[0], 0.0], [RECT[0], RECT[1]], [0.0, RECT[1]]])
    # The flap's base corners sit on the fold line: nudge them past it so that they fold.
    flap = tri + np.array([[0.0, 1e-9], [0.0, 1e-9], [0.0, 0.0]])
    return _folded_scene(xy, np.array([0.0, RECT[1]]), np.array([0.0, 1.0]), flap, outline,
                         noise_m, seed)


def corner_fold(noise_m: float = 0.0005, seed: int = 0) -> Scene:
    """The rectangle with its corner (0.40, 0.30) folded over the diagonal through
    (0.25, 0.30) and (0.40, 0.15), like ``towel01_1_fold``."""
    xy = _grid_points(0.0, RECT[0], 0.0, RECT[1])
    a, b = np.array([0.25, RECT[1]]), np.array([RECT[0], 0.15])
    normal = np.array([1.0, 1.0]) / np.sqrt(2)
    flap = np.array([a + 1e-9 * normal, b + 1e-9 * normal, RECT])
    outline = np.array([[0.0, 0.0], [RECT[0], 0.0], b, a, [0.0, RECT[1]]])
    return _folded_scene(xy, a, normal, flap, outline, noise_m, seed)


def point_line_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of (K, 2) points to the infinite line through a and b."""
    u = (b - a) / np.linalg.norm(b - a)
    d = np.atleast_2d(p) - a
    return np.abs(d[:, 0] * u[1] - d[:, 1] * u[0])


def mirror(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    u = (b - a) / np.linalg.norm(b - a)
    d = p - a
    return a + 2 * (d @ u) * u - d


def inside(p: np.ndarray, polygon: np.ndarray, tol: float = 0.0) -> bool:
    """Whether (x, y) lies inside the polygon or within ``tol`` of its border."""
    import cv2

    d = cv2.pointPolygonTest(polygon.astype(np.float32)[:, None, :],
                             (float(p[0]), float(p[1])), True)
    return d >= -tol

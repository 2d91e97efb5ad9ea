"""How spread out a garment lies: the area it covers seen from above, over its spread area.

Coverage (Estévez et al. §5's unfolding goal, in the issue's terms) is

    c = A_top / A_spread,

where A_top is the area of the union of the garment's triangles projected on the horizontal
plane (a fold lays part of it over the rest, so that part covers nothing new) and A_spread
the area of its flat pattern (the triangles at rest). A garment spread flat has c = 1; one
folded in half, about 0.5. The union is rasterized at ``pixel_m``, so c carries an error of
about a pixel along the outline (≈ perimeter · pixel / area, under 1 % for 2 mm pixels on a
towel).
"""

from __future__ import annotations

import cv2
import numpy as np

from systems.cloth.model import ClothModel


def fill_triangles(image: np.ndarray, vertices_px: np.ndarray, triangles: np.ndarray,
                   value: int = 1) -> np.ndarray:
    """Sets every pixel of ``image`` covered by a triangle to ``value``: the union of the
    triangles ``triangles`` (T, 3) over integer pixel vertices ``vertices_px`` (N, 2)
    [x, y]. Each triangle is filled on its own: one ``cv2.fillPoly`` call over all of them
    applies the even–odd rule, so where two layers overlap their pixels would cancel."""
    for tri in np.asarray(vertices_px, dtype=np.int32)[np.asarray(triangles)]:
        cv2.fillConvexPoly(image, tri, value)
    return image


def top_view_area_m2(positions: np.ndarray, triangles: np.ndarray, pixel_m: float = 0.002
                     ) -> float:
    """A_top: the area of the union of the triangles ``triangles`` (T, 3) of the particles at
    ``positions`` (N, 3) projected on z = 0, rasterized at ``pixel_m``."""
    x = np.asarray(positions, dtype=float)
    tri = np.asarray(triangles, dtype=np.int64)
    if x.ndim != 2 or x.shape[1] != 3 or not np.all(np.isfinite(x)):
        raise ValueError(f"positions must be finite (N, 3), got shape {x.shape}")
    if tri.ndim != 2 or tri.shape[1] != 3 or (tri.size and (tri.min() < 0
                                                             or tri.max() >= len(x))):
        raise ValueError(f"triangles must be (T, 3) indices into {len(x)} positions")
    if not pixel_m > 0:
        raise ValueError(f"pixel_m must be > 0, got {pixel_m}")
    if tri.size == 0:
        return 0.0
    lo = x[:, :2].min(axis=0) - 2 * pixel_m
    size = np.ceil((x[:, :2].max(axis=0) + 2 * pixel_m - lo) / pixel_m).astype(int) + 1
    image = np.zeros((size[1], size[0]), np.uint8)
    px = np.round((x[:, :2] - lo) / pixel_m).astype(np.int32)
    fill_triangles(image, px, tri)
    return float(image.sum()) * pixel_m**2


def coverage(model: ClothModel, positions: np.ndarray, garment: int = 0,
             pixel_m: float = 0.002) -> float:
    """c = A_top / A_spread of garment ``garment`` of ``model`` at ``positions``."""
    mesh = model.mesh
    if not 0 <= garment < len(model.garments):
        raise ValueError(f"garment {garment}: the model has {len(model.garments)} garments")
    mine = mesh.garment_id[mesh.triangles[:, 0]] == garment
    spread = float(mesh.triangle_areas()[mine].sum())
    return top_view_area_m2(positions, mesh.triangles[mine], pixel_m) / spread

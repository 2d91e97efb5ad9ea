"""Triangulate a flat garment outline into a particle mesh of near-equilateral triangles.

Interior particles lie on a hexagonal lattice of the requested spacing; the outline is
resampled at the same spacing and every corner is kept, so measured side lengths of a flat
piece equal the outline's. The points are joined by a Delaunay triangulation, and triangles
whose centroid falls outside the outline (across a concave notch such as a T-shirt's
armpit or the crotch of trousers) are dropped.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from systems.cloth.mesh import ClothMesh, Part, mesh_from_uv
from systems.cloth.polygon import (
    distance_to_outline,
    points_in_polygon,
    polygon_area,
    resample_outline,
)
from systems.cloth.validation import check_array, check_positive


def polygon_mesh(outline: np.ndarray, spacing_m: float) -> ClothMesh:
    """A mesh of the region inside the closed (K, 2) ``outline`` (m), spacing ``spacing_m``.

    Boundary particles are labelled `Part.EDGE`, the rest `Part.BODY`.
    """
    outline = check_array("outline", outline, (None, 2))
    check_positive("spacing_m", spacing_m)
    if len(outline) < 3 or abs(polygon_area(outline)) <= 0:
        raise ValueError("outline must be a polygon of non-zero area with >= 3 corners")
    if polygon_area(outline) < 0:
        outline = outline[::-1]
    boundary = resample_outline(outline, spacing_m)
    lo, hi = outline.min(0), outline.max(0)
    dy = spacing_m * np.sqrt(3.0) / 2.0
    rows = np.arange(lo[1], hi[1] + dy, dy)
    cols = np.arange(lo[0] - spacing_m, hi[0] + spacing_m, spacing_m)
    gx, gy = np.meshgrid(cols, rows, indexing="xy")
    gx = gx + 0.5 * spacing_m * (np.arange(len(rows))[:, None] % 2)
    lattice = np.column_stack([gx.ravel(), gy.ravel()])
    keep = points_in_polygon(lattice, outline)
    keep[keep] = distance_to_outline(lattice[keep], outline) > 0.55 * spacing_m
    points = np.concatenate([boundary, lattice[keep]])
    # number the particles row by row, so that neighbours are near in memory
    row = np.floor((points[:, 1] - lo[1]) / dy + 0.5)
    points = points[np.lexsort((points[:, 0], row))]
    tri = Delaunay(points).simplices
    centroids = points[tri].mean(axis=1)
    inside = points_in_polygon(centroids, outline)
    p = points[tri]
    cross = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (
        p[:, 1, 1] - p[:, 0, 1]
    ) * (p[:, 2, 0] - p[:, 0, 0])
    tri = tri[inside & (np.abs(cross) > 1e-3 * spacing_m**2)]
    tri = np.where((cross[inside & (np.abs(cross) > 1e-3 * spacing_m**2)] < 0)[:, None],
                   tri[:, [0, 2, 1]], tri)
    used = np.unique(tri)
    remap = -np.ones(len(points), dtype=np.int64)
    remap[used] = np.arange(len(used))
    uv, tri = points[used], remap[tri]
    tri = tri[np.argsort(tri.min(axis=1), kind="stable")]
    mesh = mesh_from_uv(uv, tri)
    part = np.where(mesh.boundary_mask(), int(Part.EDGE), int(Part.BODY))
    return mesh_from_uv(uv, tri, part)

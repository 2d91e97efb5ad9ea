"""Which triangles of a mesh cross an axis-aligned box: the separating-axis test of
Akenine-Möller ("Fast 3D triangle-box overlap testing", J. Graphics Tools 6(1), 2001).

A triangle and a box are disjoint exactly when their projections on one of 13 axes are
disjoint: the box's 3 face normals, the triangle's normal, and the 9 cross products of a box
axis with a triangle edge. On axis a, the box centred at the origin with half-extents h
projects to [−r, r] with r = Σ_k h_k |a_k|; the triangle to [min_i v_i·a, max_i v_i·a].
"""

from __future__ import annotations

import numpy as np


def triangles_overlapping_box(corners: np.ndarray, center: np.ndarray,
                              half_extents: np.ndarray) -> np.ndarray:
    """(T,) bool: whether each triangle (``corners`` (T, 3, 3), in the box's axes) overlaps
    the box at ``center`` with ``half_extents`` (touching counts as overlapping)."""
    corners = np.asarray(corners, dtype=float)
    if corners.ndim != 3 or corners.shape[1:] != (3, 3):
        raise ValueError(f"corners must have shape (T, 3, 3), got {corners.shape}")
    h = np.asarray(half_extents, dtype=float).reshape(3)
    if np.any(h < 0):
        raise ValueError(f"half_extents must be >= 0, got {h}")
    v = corners - np.asarray(center, dtype=float).reshape(1, 1, 3)
    edges = v[:, [1, 2, 0]] - v  # (T, 3 edges, 3)
    unit = np.eye(3)
    axes = [np.broadcast_to(unit[k], (len(v), 3)) for k in range(3)]
    axes.append(np.cross(edges[:, 0], edges[:, 1]))
    axes += [np.cross(unit[k], edges[:, j]) for k in range(3) for j in range(3)]
    overlap = np.ones(len(v), dtype=bool)
    for a in axes:  # a (T, 3); a zero axis projects both to 0 and separates nothing
        p = np.einsum("tij,tj->ti", v, a)
        r = np.abs(a) @ h
        overlap &= (p.min(axis=1) <= r) & (p.max(axis=1) >= -r)
    return overlap

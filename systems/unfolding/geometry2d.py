"""Plane geometry for §3.3: segment crossings, a line against a polyline, a mirror image.

Points are (…, 2) arrays in any one 2-D coordinate system (here map pixels ``[row, col]``).
"""

from __future__ import annotations

import numpy as np


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def segments_cross(p0: np.ndarray, p1: np.ndarray, edges: np.ndarray,
                   tol: float = 1e-9) -> np.ndarray:
    """(E,) bool: whether segment p0–p1 meets each edge (E, 2, 2), touching included."""
    a, b = edges[:, 0], edges[:, 1]
    d = p1 - p0
    e = b - a
    denom = _cross(d, e)
    w = a - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross(w, e) / denom
        s = _cross(w, d) / denom
    proper = (np.abs(denom) > tol) & (t >= -tol) & (t <= 1 + tol) & (s >= -tol) & (s <= 1 + tol)
    # Collinear overlapping segments also meet.
    collinear = (np.abs(denom) <= tol) & (np.abs(_cross(w, d)) <= tol * max(1.0, np.hypot(*d)))
    dd = max(float(d @ d), tol)
    ta = (w @ d) / dd
    tb = ((b - p0) @ d) / dd
    overlap = collinear & (np.maximum(ta, tb) >= -tol) & (np.minimum(ta, tb) <= 1 + tol)
    return proper | overlap


def line_polyline_params(origin: np.ndarray, direction: np.ndarray,
                         polyline: np.ndarray) -> np.ndarray:
    """Parameters t of the points origin + t · direction where the infinite line meets the
    closed polyline (K, 2) (its segments k → k + 1 mod K), sorted; empty if it misses."""
    a = polyline
    b = np.roll(polyline, -1, axis=0)
    e = b - a
    denom = _cross(direction, e)
    w = a - origin
    ok = np.abs(denom) > 1e-12
    t = np.full(len(a), np.nan)
    s = np.full(len(a), np.nan)
    t[ok] = _cross(w[ok], e[ok]) / denom[ok]
    s[ok] = _cross(w[ok], direction) / denom[ok]
    hit = ok & (s >= 0) & (s <= 1)
    return np.sort(t[hit])


def reflect_about_line(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The mirror image of point(s) p about the infinite line through a and b."""
    u = (b - a) / np.linalg.norm(b - a)
    d = np.asarray(p, dtype=np.float64) - a
    along = d @ u
    return a + 2.0 * np.multiply.outer(along, u) - d


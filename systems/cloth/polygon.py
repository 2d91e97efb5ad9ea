"""Plane polygon helpers: point-in-polygon, distance to the outline, boundary resampling."""

from __future__ import annotations

import numpy as np


def points_in_polygon(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """(P,) bool, even-odd ray casting of (P, 2) points against a closed (K, 2) outline."""
    x, y = points[:, 0:1], points[:, 1:2]
    a, b = outline, np.roll(outline, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (np.count_nonzero(crosses & (x < x_at), axis=1) % 2) == 1


def distance_to_outline(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """(P,) m, distance of each point to the closest segment of the closed outline."""
    a, b = outline, np.roll(outline, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("pkd,kd->pk", ap, ab) / np.maximum((ab**2).sum(1), 1e-300), 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1)


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(P,) m, distance of each point to an open (K, 2) polyline."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("pkd,kd->pk", ap, ab) / np.maximum((ab**2).sum(1), 1e-300), 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1)


def resample_outline(outline: np.ndarray, spacing_m: float) -> np.ndarray:
    """Points along the closed outline, every corner kept, no gap longer than ``spacing_m``."""
    out = []
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing_m)))
        t = np.arange(n)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def polygon_area(outline: np.ndarray) -> float:
    """Signed area (m², > 0 when counter-clockwise) by the shoelace formula."""
    x, y = outline[:, 0], outline[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

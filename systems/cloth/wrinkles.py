"""Wrinkle ridges on a flat garment: random centre lines, heights and widths, and their
ground-truth masks.

A ridge k is a curved centre line (a quadratic Bézier in the pattern plane) with height
h_k and width σ_k; the cloth's height above the board is max_k h_k exp(−d_k² / (2 σ_k²)),
d_k the distance to the centre line. A point belongs to ridge k's mask where that ridge
lifts it by at least ``mask_fraction`` · h_k (0.2 → a mask 3.6 σ_k wide).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.cloth.polygon import distance_to_polyline


@dataclass(frozen=True)
class Ridge:
    """Centre line (M, 2) m in the pattern plane, height (m), width σ (m)."""

    path: np.ndarray
    height_m: float
    width_m: float


def random_ridges(rng: np.random.Generator, uv: np.ndarray, count: int,
                  height_range_m: tuple[float, float] = (0.01, 0.025),
                  width_range_m: tuple[float, float] = (0.01, 0.02),
                  min_gap_m: float = 0.05, tries: int = 1000) -> list[Ridge]:
    """``count`` ridges inside the pattern's bounding box whose centre lines are at least
    ``min_gap_m`` + 2 (σ₁ + σ₂) apart, so that ironing one need not touch another."""
    lo, hi = uv.min(0), uv.max(0)
    span = hi - lo
    ridges: list[Ridge] = []
    for _ in range(tries):
        if len(ridges) == count:
            break
        centre = lo + span * rng.uniform(0.2, 0.8, size=2)
        a = rng.uniform(0, np.pi)
        d = np.array([np.cos(a), np.sin(a)])
        half = 0.5 * rng.uniform(0.3, 0.55) * span.min()
        bend = rng.uniform(-0.3, 0.3) * half * np.array([-d[1], d[0]])
        t = np.linspace(0, 1, 24)[:, None]
        p0, p1, p2 = centre - half * d, centre + bend, centre + half * d
        path = (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2
        width = rng.uniform(*width_range_m)
        ridge = Ridge(path, float(rng.uniform(*height_range_m)), float(width))
        if all(distance_to_polyline(path, r.path).min() > min_gap_m + 2.0 * (width + r.width_m)
               for r in ridges):
            ridges.append(ridge)
    if len(ridges) < count:
        raise ValueError(f"could not place {count} separate wrinkles on this garment")
    return ridges


def ridge_heights(points: np.ndarray, ridges: list[Ridge]) -> np.ndarray:
    """(P, K) m, the lift each ridge gives each point."""
    out = np.zeros((len(points), len(ridges)))
    for k, r in enumerate(ridges):
        d = distance_to_polyline(points, r.path)
        out[:, k] = r.height_m * np.exp(-0.5 * (d / r.width_m) ** 2)
    return out


def ridge_masks(points: np.ndarray, ridges: list[Ridge], mask_fraction: float = 0.2
                ) -> np.ndarray:
    """(P,) int, the ridge each point belongs to (−1 for none)."""
    if not ridges:
        return np.full(len(points), -1)
    lift = ridge_heights(points, ridges)
    rel = lift / np.array([r.height_m for r in ridges])
    best = rel.argmax(axis=1)
    return np.where(rel.max(axis=1) >= mask_fraction, best, -1)

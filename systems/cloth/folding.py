"""Fold a flat (possibly already folded) layout over a straight line, isometrically.

A layout is 2-D positions ``xy`` (N, 2) plus heights ``z`` (N,) above the surface. Folding
over the line through ``point`` with unit normal ``normal`` (pointing to the side that is
lifted) turns every particle on that side about a hinge axis above the line, at height
c = top + r over the stack's top: a particle at height z and distance s past the line moves
along a circle of radius ρ = c − z for the first π ρ of s (the rounded fold) and then lies
flat, mirrored, at height c + ρ. Distances along each layer are kept exactly, so the
folded layout is at rest in stretch; the folded part lies 2 r above the stack.
"""

from __future__ import annotations

import numpy as np


def fold_layout(xy: np.ndarray, z: np.ndarray, point: np.ndarray, normal: np.ndarray,
                r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(new xy, new z, (N,) bool mask of the particles in the rounded hinge)."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    s = (xy - point) @ n
    lift = s > 0
    c = z.max() + r
    rho = c - z
    phi = np.where(lift, s / rho, 0.0)
    in_hinge = lift & (phi < np.pi)
    along = np.where(in_hinge, rho * np.sin(phi), -(s - np.pi * rho))
    height = np.where(in_hinge, c - rho * np.cos(phi), c + rho)
    new_xy = np.where(lift[:, None], xy - (s - along)[:, None] * n, xy)
    new_z = np.where(lift, height, z)
    return new_xy, new_z, in_hinge

"""XPBD constraint sets built from a mesh: distance (stretch, shear) and dihedral bending.

Each constraint C(x) has a compliance α (inverse stiffness); XPBD (Macklin, Müller and
Chentanez 2016, eq. 18) updates its multiplier by

    Δλ = (−C − α̃ λ) / (∇C M⁻¹ ∇Cᵀ + α̃),   α̃ = α / Δt²,

and moves the particles by Δx = M⁻¹ ∇Cᵀ Δλ.

* Distance: C = |x_i − x_j| − L (the rest length L is state: ironing can reset it).
  Edges within 22.5° of the warp or weft (u or v) direction are *stretch*, the others
  *shear* constraints, each with the matching fabric compliance.
* Bending (Müller et al. 2007, "Position Based Dynamics", §4.2) on the signed dihedral
  angle θ across an interior edge (0 when flat) with rest value θ₀ (state: ironing resets
  it to 0), as C = 2 sin((θ − θ₀)/2) ≈ θ − θ₀ (`systems.cloth.kernels`). Gradients are
  those of Bridson et al. 2003, which stay well-conditioned at θ = 0 where the arccos form
  of Müller et al. does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STRETCH, SHEAR = 0, 1


@dataclass(frozen=True)
class DistanceConstraints:
    """(E,) edge constraints: ends ``i``, ``j``; ``rest_length`` (m); ``compliance`` α (m/N);
    ``kind`` STRETCH or SHEAR."""

    i: np.ndarray
    j: np.ndarray
    rest_length: np.ndarray
    compliance: np.ndarray
    kind: np.ndarray


@dataclass(frozen=True)
class BendingConstraints:
    """(B,) dihedral constraints: ``quads`` (B, 4) = (a, b, c, d) with the hinge edge a–b,
    triangles (a, b, c) and (b, a, d); ``rest_angle`` θ₀ (rad); ``compliance`` α (1/(N·m));
    ``overlap``, the largest number of constraints any of the quad's particles is in."""

    quads: np.ndarray
    rest_angle: np.ndarray
    compliance: np.ndarray
    overlap: np.ndarray


def _half_edges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = triangles
    src = np.concatenate([t[:, 0], t[:, 1], t[:, 2]])
    dst = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
    tri = np.tile(np.arange(len(t)), 3)
    return src, dst, tri


def dihedral_angles(positions: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """(B,) rad, signed dihedral angle θ of each quad (0 when flat)."""
    a, b, c, d = (positions[quads[:, k]] for k in range(4))
    e = b - a
    n1 = np.cross(e, c - a)
    n2 = np.cross(a - b, d - b)
    e_hat = e / np.linalg.norm(e, axis=1, keepdims=True)
    return np.arctan2(np.einsum("ij,ij->i", np.cross(n1, n2), e_hat),
                      np.einsum("ij,ij->i", n1, n2))


def build_distance_constraints(
    rest_positions: np.ndarray, uv: np.ndarray, triangles: np.ndarray,
    stretch_compliance: np.ndarray, shear_compliance: np.ndarray,
) -> DistanceConstraints:
    """One distance constraint per mesh edge; compliances per particle (N,), averaged per edge.

    α_edge = compliance · 3 L² / (A₁ + A₂), A the rest areas of the triangles at the edge.
    """
    p = rest_positions[triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    src, dst, tri = _half_edges(triangles)
    lo, hi = np.minimum(src, dst), np.maximum(src, dst)
    key = lo * len(rest_positions) + hi
    uniq, inverse = np.unique(key, return_inverse=True)
    edge_area = np.zeros(len(uniq))
    np.add.at(edge_area, inverse, area[tri])
    i, j = uniq // len(rest_positions), uniq % len(rest_positions)
    length = np.linalg.norm(rest_positions[i] - rest_positions[j], axis=1)
    duv = np.abs(uv[i] - uv[j])
    kind = np.where(np.minimum(duv[:, 0], duv[:, 1]) <= np.tan(np.pi / 8) *
                    np.maximum(duv[:, 0], duv[:, 1]), STRETCH, SHEAR)
    c = np.where(kind == STRETCH, 0.5 * (stretch_compliance[i] + stretch_compliance[j]),
                 0.5 * (shear_compliance[i] + shear_compliance[j]))
    alpha = c * 3.0 * length**2 / edge_area
    return DistanceConstraints(i.astype(np.int64), j.astype(np.int64), length, alpha,
                               kind.astype(np.int64))


def build_bending_constraints(
    rest_positions: np.ndarray, triangles: np.ndarray, bending_compliance: np.ndarray,
) -> BendingConstraints:
    """One dihedral constraint per interior edge; α = compliance · (A₁ + A₂) / (3 |e|²)."""
    n = len(rest_positions)
    src, dst, tri = _half_edges(triangles)
    opposite = np.concatenate([triangles[:, 2], triangles[:, 0], triangles[:, 1]])
    key = src * n + dst
    twin_key = dst * n + src
    order = np.argsort(key)
    pos = np.searchsorted(key[order], twin_key)
    pos = np.minimum(pos, len(key) - 1)
    has_twin = (key[order][pos] == twin_key) & (src < dst)
    h = np.nonzero(has_twin)[0]
    t = order[pos[h]]
    quads = np.column_stack([src[h], dst[h], opposite[h], opposite[t]]).astype(np.int64)
    keep_order = np.lexsort((quads[:, 1], quads[:, 0]))
    quads, h, t = quads[keep_order], h[keep_order], t[keep_order]
    p = rest_positions[triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    e2 = ((rest_positions[quads[:, 0]] - rest_positions[quads[:, 1]]) ** 2).sum(1)
    c = 0.5 * (bending_compliance[quads[:, 0]] + bending_compliance[quads[:, 1]])
    alpha = c * (area[tri[h]] + area[tri[t]]) / (3.0 * e2)
    count = np.bincount(quads.ravel(), minlength=n).astype(np.float64)
    return BendingConstraints(quads, dihedral_angles(rest_positions, quads), alpha,
                              count[quads].max(axis=1))

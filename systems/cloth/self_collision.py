"""Self-collision: particles against the triangles of other layers (numba).

A particle p and a triangle (a, b, c) that it is not part of keep the distance D
(`ClothParams` ``self_collision_distance_m``, about the cloth's thickness) on the side of
the triangle where p was at the start of the step: the constraint of Müller et al. 2007,
"Position Based Dynamics", §4.4,

    C = (p − q) · n̂ s − D >= 0,   q = u a + v b + w c,

with q the closest point of the triangle (barycentric u, v, w), n̂ its unit normal and s = ±1
the side. Because the side is fixed per step, a particle that crosses a layer within a
step is pushed back to its own side, so layers do not pass through each other however
thin D is (edges sliding through edges are not caught).

Candidates come from a spatial hash: particles are hashed into cubic cells; each triangle
visits the cells its bounding box (grown by the reach) overlaps and keeps the particles
closer than the reach, in particle order (so that the list, and the order in which the
kernel projects its pairs, do not depend on the hash or on when the list was built). The
candidate list is a Verlet list (Verlet 1967) with a skin per particle: particle p is
listed with reach r_p = 1.25 D + s_p, skin s_p = 2.5 a_p within [max(D, `MIN_SKIN_M`),
`MAX_SKIN_M`] (a_p its motion relative to the mean in one step, to cover that step), a
pair within max(r_p, r_t) (r_t the largest of the triangle's vertices'), and the list is
reused across steps until some particle may have moved s_p / 2 since (`update_pairs`).
A garment's swinging tail has a long reach and is rebuilt every step; the still pile
under it keeps short reaches. Each step only the candidates that can touch within that
step are handed to the kernel (`active_pairs`). Particles of the same garment whose rest
distance to the triangle is below 1.5 × the particle spacing are its mesh neighbours and
are left out: the stretch and bending constraints hold them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _hash(ix, iy, iz, size):
    return ((ix * 92837111) ^ (iy * 689287499) ^ (iz * 283923481)) % size


@njit(cache=True, inline="always")
def closest_point_on_triangle(px, py, pz, x, a, b, c):
    """Barycentric (u, v, w) of the point of triangle (x[a], x[b], x[c]) closest to p
    (Ericson, "Real-Time Collision Detection", §5.1.5)."""
    abx, aby, abz = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
    acx, acy, acz = x[c, 0] - x[a, 0], x[c, 1] - x[a, 1], x[c, 2] - x[a, 2]
    apx, apy, apz = px - x[a, 0], py - x[a, 1], pz - x[a, 2]
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0
    bpx, bpy, bpz = px - x[b, 0], py - x[b, 1], pz - x[b, 2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        t = d1 / (d1 - d3)
        return 1.0 - t, t, 0.0
    cpx, cpy, cpz = px - x[c, 0], py - x[c, 1], pz - x[c, 2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        t = d2 / (d2 - d6)
        return 1.0 - t, 0.0, t
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - t, t
    den = 1.0 / (va + vb + vc)
    v = vb * den
    w = vc * den
    return 1.0 - v - w, v, w


@njit(cache=True, inline="always")
def _distance2(x, p, tri, t):
    a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
    u, v, w = closest_point_on_triangle(x[p, 0], x[p, 1], x[p, 2], x, a, b, c)
    qx = u * x[a, 0] + v * x[b, 0] + w * x[c, 0]
    qy = u * x[a, 1] + v * x[b, 1] + w * x[c, 1]
    qz = u * x[a, 2] + v * x[b, 2] + w * x[c, 2]
    return (x[p, 0] - qx) ** 2 + (x[p, 1] - qy) ** 2 + (x[p, 2] - qz) ** 2


@njit(cache=True, inline="always")
def _rest2(rest, p, v):
    return (rest[p, 0] - rest[v, 0]) ** 2 + (rest[p, 1] - rest[v, 1]) ** 2 + \
        (rest[p, 2] - rest[v, 2]) ** 2


@njit(cache=True)
def point_triangle_pairs(x, tri, rest, garment, exclude, reach, cell, max_pairs_per_particle):
    """(particle, triangle) candidates closer than max(r_p, r_t), r_p = ``reach[p]`` and
    r_t the largest of the triangle's vertices', in (triangle, particle) order; or
    (−1, count) if the buffer of ``max_pairs_per_particle`` × N was too small."""
    n = x.shape[0]
    inv = 1.0 / cell
    size = 2 * n + 1
    cells = np.empty((n, 3), dtype=np.int64)
    keys = np.empty(n, dtype=np.int64)
    r_max = 0.0
    for i in range(n):
        cells[i, 0] = math.floor(x[i, 0] * inv)
        cells[i, 1] = math.floor(x[i, 1] * inv)
        cells[i, 2] = math.floor(x[i, 2] * inv)
        keys[i] = _hash(cells[i, 0], cells[i, 1], cells[i, 2], size)
        r_max = max(r_max, reach[i])
    order = np.argsort(keys)
    sorted_keys = keys[order]
    start = np.full(size + 1, -1, dtype=np.int64)
    for k in range(n - 1, -1, -1):
        start[sorted_keys[k]] = k
    cap = max_pairs_per_particle * n
    pp = np.empty(cap, dtype=np.int64)
    pt = np.empty(cap, dtype=np.int64)
    count = 0
    excl2 = exclude * exclude
    for t in range(tri.shape[0]):
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        r_t = max(reach[a], reach[b], reach[c])
        grow = r_max  # no pair of this triangle reaches farther (r_max >= r_t)
        lo0 = min(x[a, 0], x[b, 0], x[c, 0])
        hi0 = max(x[a, 0], x[b, 0], x[c, 0])
        lo1 = min(x[a, 1], x[b, 1], x[c, 1])
        hi1 = max(x[a, 1], x[b, 1], x[c, 1])
        lo2 = min(x[a, 2], x[b, 2], x[c, 2])
        hi2 = max(x[a, 2], x[b, 2], x[c, 2])
        first = count
        for cx in range(math.floor((lo0 - grow) * inv), math.floor((hi0 + grow) * inv) + 1):
            for cy in range(math.floor((lo1 - grow) * inv), math.floor((hi1 + grow) * inv) + 1):
                for cz in range(math.floor((lo2 - grow) * inv),
                                math.floor((hi2 + grow) * inv) + 1):
                    key = _hash(cx, cy, cz, size)
                    k = start[key]
                    if k < 0:
                        continue
                    while k < n and sorted_keys[k] == key:
                        p = order[k]
                        k += 1
                        if cells[p, 0] != cx or cells[p, 1] != cy or cells[p, 2] != cz:
                            continue
                        if p == a or p == b or p == c:  # noqa: SIM109 (a tuple is slow in numba)
                            continue
                        r = max(reach[p], r_t)
                        if (x[p, 0] < lo0 - r or x[p, 0] > hi0 + r or x[p, 1] < lo1 - r
                                or x[p, 1] > hi1 + r or x[p, 2] < lo2 - r or x[p, 2] > hi2 + r):
                            continue
                        if garment[p] == garment[a] and min(
                                _rest2(rest, p, a), _rest2(rest, p, b), _rest2(rest, p, c)
                        ) < excl2:
                            continue
                        if _distance2(x, p, tri, t) >= r * r:
                            continue
                        if count < cap:
                            pp[count] = p
                            pt[count] = t
                        count += 1
        if count <= cap:  # the triangle's particles in index order (insertion sort)
            for i in range(first + 1, count):
                p = pp[i]
                j = i - 1
                while j >= first and pp[j] > p:
                    pp[j + 1] = pp[j]
                    j -= 1
                pp[j + 1] = p
    if count > cap:
        return np.full(1, -1, dtype=np.int64), np.full(1, count, dtype=np.int64)
    return pp[:count].copy(), pt[:count].copy()


@njit(cache=True, inline="always")
def _relative_speed(v, p, q):
    return math.sqrt((v[p, 0] - v[q, 0]) ** 2 + (v[p, 1] - v[q, 1]) ** 2
                     + (v[p, 2] - v[q, 2]) ** 2)


@njit(cache=True)
def active_pairs(x, v, tri, pp, pt, dist, dt):
    """The candidates that can touch within the step — closer than D plus what the particle
    and the triangle can close in Δt, max_k |v_p − v_k| Δt + g Δt² — with the side s = ±1
    of the triangle each particle is on."""
    m = pp.shape[0]
    keep = np.zeros(m, dtype=np.bool_)
    side = np.zeros(m)
    for k in range(m):
        p, t = pp[k], pt[k]
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        closing = max(_relative_speed(v, p, a), _relative_speed(v, p, b),
                      _relative_speed(v, p, c))
        reach = dist + closing * dt + 10.0 * dt * dt
        if _distance2(x, p, tri, t) >= reach * reach:
            continue
        e1x, e1y, e1z = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        e2x, e2y, e2z = x[c, 0] - x[a, 0], x[c, 1] - x[a, 1], x[c, 2] - x[a, 2]
        nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
        d = (x[p, 0] - x[a, 0]) * nx + (x[p, 1] - x[a, 1]) * ny + (x[p, 2] - x[a, 2]) * nz
        keep[k] = True
        side[k] = 1.0 if d >= 0.0 else -1.0
    return pp[keep], pt[keep], side[keep]


def find_pairs(x: np.ndarray, tri: np.ndarray, rest: np.ndarray, garment: np.ndarray,
               exclude: float, reach: float | np.ndarray, cell: float,
               pairs_per_particle: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (particle, triangle) pairs closer than ``reach`` (one distance, or per
    particle: a pair's is the larger of the particle's and the largest of the triangle's
    vertices'), in (triangle, particle) order, so that the list does not depend on the
    hash; the buffer starts at ``pairs_per_particle`` × N and grows until every pair fits."""
    reach = np.broadcast_to(np.asarray(reach, dtype=np.float64), (len(x),)).copy()
    cap = max(int(pairs_per_particle), 1)
    while True:
        pp, pt = point_triangle_pairs(x, tri, rest, garment, exclude, reach, cell, cap)
        if len(pp) != 1 or pp[0] != -1:
            return pp, pt
        cap = int(pt[0] // len(x)) + 8


MIN_SKIN_M = 0.006
"""Least skin: a list lasts while its particles move less than half their skins, and in a
washer episode (seed 2003, 4 garments, its first 13 s) 6–9 mm skins took the least time
(a list rebuilt at almost every step while the gripper carries a garment, but short)."""
MAX_SKIN_M = 0.02
"""Cap of the skin: layers closing on each other faster than about 2 cm per step (2 m/s at
Δt = 10 ms) can pass through; the cap keeps a free-falling pile from listing every pair."""


@dataclass(frozen=True)
class PairList:
    """A Verlet list: candidate pairs (``pp`` particle, ``pt`` triangle) built at positions
    ``x_built`` for the distance ``dist`` with per-particle skins ``skin`` (N,)."""

    pp: np.ndarray
    pt: np.ndarray
    x_built: np.ndarray
    dist: float
    skin: np.ndarray


def update_pairs(pairs: PairList | None, x: np.ndarray, v: np.ndarray, tri: np.ndarray,
                 rest: np.ndarray, garment: np.ndarray, dist: float, dt: float,
                 spacing: float) -> PairList:
    """The list to use for the coming step: ``pairs`` if still valid, else a new one.

    Only relative motion changes distances, so displacements m_p and the step's reach
    a_p = |v_p − v̄| Δt + g Δt² are measured from their means. Each particle has its own
    skin s_p = 2.5 a_p within [max(D, ``MIN_SKIN_M``), ``MAX_SKIN_M``] and reach
    r_p = 1.25 D + s_p, and a pair is listed within max(r_p, r_t) (r_t the largest of the
    triangle's vertices'): a few fast particles (a garment's swinging tail) no longer widen
    every particle's reach. The list stays valid while m_p + a_p < s_p / 2 for every
    particle and max_k m_k + max_k a_k < s_t / 2 over every triangle's vertices k; then no
    unlisted pair can come within D plus the step's closing, a_p + max_k a_k, as
    max(s_p, s_t) ≥ (s_p + s_t) / 2. The larger, not the mean, keeps the reach of a slow
    particle near a fast triangle what it was with one skin for all: capped at
    ``MAX_SKIN_M``, a fast skin covers less than its own step, and the mean would halve
    the rest."""
    dv = v - v.mean(axis=0)
    ahead = np.sqrt((dv**2).sum(axis=1)) * dt + 10.0 * dt**2
    if pairs is not None and pairs.dist == dist and pairs.x_built.shape == x.shape:
        d = x - pairs.x_built
        d -= d.mean(axis=0)
        moved = np.sqrt((d**2).sum(axis=1))
        if (np.all(moved + ahead < 0.5 * pairs.skin)
                and np.all(moved[tri].max(axis=1) + ahead[tri].max(axis=1)
                           < 0.5 * pairs.skin[tri].max(axis=1))):
            return pairs
    skin = np.clip(2.5 * ahead, max(dist, MIN_SKIN_M), max(dist, MAX_SKIN_M))
    reach = 1.25 * dist + skin
    per_particle = 32 if pairs is None else len(pairs.pp) // max(len(x), 1) + 8
    pp, pt = find_pairs(x, tri, rest, garment, 1.5 * spacing, reach,
                        2.5 * (1.25 * dist + max(dist, MIN_SKIN_M)), per_particle)
    return PairList(pp, pt, x.copy(), dist, skin)

"""Signed distances of the rigid collision shapes, in each shape's own frame (numba).

Shape frames follow Drake's conventions: a box is centred at its frame origin; cylinders
and capsules have their axis along z and are centred at the origin; a half-space is
z <= 0 with outward normal +z; a sphere is centred at the origin. A convex shape is the
intersection of the half-spaces n·p <= o (its distance outside is the largest plane
distance, a lower bound of the true distance, exact on faces).

The hollow cylinder (``inside`` = the washer drum) is a cup: a tube wall of thickness w
around the interior of radius r and length 2·hl, closed at z = −hl and open at z = +hl,
so that cloth can enter through the open end and is then kept inside.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

HALFSPACE, BOX, SPHERE, CYLINDER, CAPSULE, CONVEX = 0, 1, 2, 3, 4, 5


@njit(cache=True, inline="always")
def _box2(px: float, pz: float, cx: float, cz: float, hx: float, hz: float):
    """2-D box distance and unit gradient in the (ρ, z) half-plane."""
    qx = abs(px - cx) - hx
    qz = abs(pz - cz) - hz
    sx = 1.0 if px >= cx else -1.0
    sz = 1.0 if pz >= cz else -1.0
    if qx > 0.0 or qz > 0.0:
        ax = max(qx, 0.0)
        az = max(qz, 0.0)
        d = math.sqrt(ax * ax + az * az)
        return d, sx * ax / d, sz * az / d
    if qx > qz:
        return qx, sx, 0.0
    return qz, 0.0, sz


@njit(cache=True, inline="always")
def shape_sdf(kind: int, params: np.ndarray, planes: np.ndarray, n_planes: int,
              px: float, py: float, pz: float):
    """Signed distance d (m, < 0 inside) and outward unit normal (nx, ny, nz) at a local point."""
    if kind == HALFSPACE:
        return pz, 0.0, 0.0, 1.0
    if kind == SPHERE:
        r = math.sqrt(px * px + py * py + pz * pz)
        if r < 1e-12:
            return -params[0], 0.0, 0.0, 1.0
        return r - params[0], px / r, py / r, pz / r
    if kind == BOX:
        hx, hy, hz = params[0], params[1], params[2]
        qx, qy, qz = abs(px) - hx, abs(py) - hy, abs(pz) - hz
        sx = 1.0 if px >= 0.0 else -1.0
        sy = 1.0 if py >= 0.0 else -1.0
        sz = 1.0 if pz >= 0.0 else -1.0
        if qx > 0.0 or qy > 0.0 or qz > 0.0:
            ax, ay, az = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
            d = math.sqrt(ax * ax + ay * ay + az * az)
            return d, sx * ax / d, sy * ay / d, sz * az / d
        if qx >= qy and qx >= qz:
            return qx, sx, 0.0, 0.0
        if qy >= qz:
            return qy, 0.0, sy, 0.0
        return qz, 0.0, 0.0, sz
    if kind == CAPSULE:
        cz = min(max(pz, -params[1]), params[1])
        dz = pz - cz
        r = math.sqrt(px * px + py * py + dz * dz)
        if r < 1e-12:
            return -params[0], 1.0, 0.0, 0.0
        return r - params[0], px / r, py / r, dz / r
    if kind == CYLINDER:
        rad, hl, wall, inside = params[0], params[1], params[2], params[3]
        rho = math.sqrt(px * px + py * py)
        ux, uy = (px / rho, py / rho) if rho > 1e-12 else (1.0, 0.0)
        if inside < 0.5:
            d, gr, gz = _box2(rho, pz, 0.0, 0.0, rad, hl)
        else:
            d, gr, gz = _box2(rho, pz, rad + 0.5 * wall, -0.5 * wall, 0.5 * wall, hl + 0.5 * wall)
            d2, gr2, gz2 = _box2(rho, pz, 0.0, -hl - 0.5 * wall, rad + wall, 0.5 * wall)
            if d2 < d:
                d, gr, gz = d2, gr2, gz2
        return d, gr * ux, gr * uy, gz
    # CONVEX
    best = -1e300
    bx, by, bz = 0.0, 0.0, 1.0
    for k in range(n_planes):
        dk = planes[k, 0] * px + planes[k, 1] * py + planes[k, 2] * pz - planes[k, 3]
        if dk > best:
            best = dk
            bx, by, bz = planes[k, 0], planes[k, 1], planes[k, 2]
    return best, bx, by, bz

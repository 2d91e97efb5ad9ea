"""Compiled (numba) inner loops of the grasp-selection methods.

Nothing here is public: the typed wrappers in :mod:`systems.grasp.surface` and
:mod:`systems.grasp.entropy` validate their inputs and call these kernels. Every kernel runs
over an *organized* point grid (H × W × 3, NaN where there is no point) or over an explicit
neighbour-index matrix (N × K, −1 padded, as a KD-tree radius search returns it), so the
per-point work is compiled code, never a Python loop.

The kernels are serial: each takes a few milliseconds on a 224 × 171 frame, and measured on
a shared 2-core machine, numba's thread pool made them slower (up to 5×), not faster.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# ---------------------------------------------------------------------------------------------
# Small dense linear algebra.


@numba.njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@numba.njit(cache=True)
def sym3_eigen(c00, c01, c02, c11, c12, c22):
    """Eigenvalues (ascending) and the unit eigenvectors of the smallest and largest
    eigenvalue of a symmetric 3 × 3 matrix (closed form, Smith 1961).

    Returns ``(l0, l1, l2, n0, n1, n2, e0, e1, e2)``: ``n`` belongs to ``l0``, ``e`` to ``l2``.
    """
    p1 = c01 * c01 + c02 * c02 + c12 * c12
    q = (c00 + c11 + c22) / 3.0
    if p1 <= 1e-30 * (c00 * c00 + c11 * c11 + c22 * c22 + 1e-300):
        # Diagonal: sort the diagonal.
        d = np.array([c00, c11, c22])
        order = np.argsort(d)
        n = np.zeros(3)
        e = np.zeros(3)
        n[order[0]] = 1.0
        e[order[2]] = 1.0
        return d[order[0]], d[order[1]], d[order[2]], n[0], n[1], n[2], e[0], e[1], e[2]
    p2 = (c00 - q) ** 2 + (c11 - q) ** 2 + (c22 - q) ** 2 + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    b00 = (c00 - q) / p
    b11 = (c11 - q) / p
    b22 = (c22 - q) / p
    b01 = c01 / p
    b02 = c02 / p
    b12 = c12 / p
    det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (
        b01 * b12 - b11 * b02
    )
    r = min(1.0, max(-1.0, det / 2.0))
    phi = math.acos(r) / 3.0
    l2 = q + 2.0 * p * math.cos(phi)
    l0 = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    l1 = 3.0 * q - l0 - l2
    out = np.zeros(6)
    for k in range(2):
        lam = l0 if k == 0 else l2
        r0 = (c00 - lam, c01, c02)
        r1 = (c01, c11 - lam, c12)
        r2 = (c02, c12, c22 - lam)
        x0, x1, x2 = _cross(r0[0], r0[1], r0[2], r1[0], r1[1], r1[2])
        y0, y1, y2 = _cross(r0[0], r0[1], r0[2], r2[0], r2[1], r2[2])
        z0, z1, z2 = _cross(r1[0], r1[1], r1[2], r2[0], r2[1], r2[2])
        nx = x0 * x0 + x1 * x1 + x2 * x2
        ny = y0 * y0 + y1 * y1 + y2 * y2
        nz = z0 * z0 + z1 * z1 + z2 * z2
        if nx >= ny and nx >= nz:
            v0, v1, v2, nn = x0, x1, x2, nx
        elif ny >= nz:
            v0, v1, v2, nn = y0, y1, y2, ny
        else:
            v0, v1, v2, nn = z0, z1, z2, nz
        if nn <= 0.0:
            v0, v1, v2, nn = (1.0, 0.0, 0.0, 1.0) if k == 1 else (0.0, 0.0, 1.0, 1.0)
        s = 1.0 / math.sqrt(nn)
        out[3 * k] = v0 * s
        out[3 * k + 1] = v1 * s
        out[3 * k + 2] = v2 * s
    return l0, l1, l2, out[0], out[1], out[2], out[3], out[4], out[5]


@numba.njit(cache=True)
def _solve_spd(A, b, n):
    """Solves A x = b for a symmetric positive (semi)definite n × n A in place (Cholesky with
    a small ridge); returns False if A is numerically singular."""
    ridge = 1e-12
    tr = 0.0
    for i in range(n):
        tr += A[i, i]
    for i in range(n):
        A[i, i] += ridge * tr / n + 1e-300
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if s <= 1e-18 * (tr / n + 1e-300):
            return False
        d = math.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):  # forward: L y = b
        s = b[i]
        for k in range(i):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):  # backward: Lᵀ x = y
        s = b[i]
        for k in range(i + 1, n):
            s -= A[k, i] * b[k]
        b[i] = s / A[i, i]
    return True


# ---------------------------------------------------------------------------------------------
# Moving least squares.


@numba.njit(cache=True)
def _mls_point(px, py, pz, Q, w, cnt, radius, order, up, res):
    """MLS at one point from its ``cnt`` neighbours ``Q[:cnt]`` (offsets from the point) with
    weights ``w[:cnt]``; writes (x, y, z, n_x, n_y, n_z, curvature) into ``res`` and returns
    False when there are fewer than 3 neighbours."""
    if cnt < 3:
        return False
    sw = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    for k in range(cnt):
        sw += w[k]
        mx += w[k] * Q[k, 0]
        my += w[k] * Q[k, 1]
        mz += w[k] * Q[k, 2]
    mx /= sw
    my /= sw
    mz /= sw
    c00 = 0.0
    c01 = 0.0
    c02 = 0.0
    c11 = 0.0
    c12 = 0.0
    c22 = 0.0
    for k in range(cnt):
        ax = Q[k, 0] - mx
        ay = Q[k, 1] - my
        az = Q[k, 2] - mz
        wk = w[k]
        c00 += wk * ax * ax
        c01 += wk * ax * ay
        c02 += wk * ax * az
        c11 += wk * ay * ay
        c12 += wk * ay * az
        c22 += wk * az * az
    l0, l1, l2, n0, n1, n2, e0, e1, e2 = sym3_eigen(c00, c01, c02, c11, c12, c22)
    if n0 * up[0] + n1 * up[1] + n2 * up[2] < 0.0:
        n0, n1, n2 = -n0, -n1, -n2
    tot = l0 + l1 + l2
    res[6] = max(l0, 0.0) / tot if tot > 0.0 else 0.0
    # Origin: the point projected onto the local plane through the centroid.
    off = mx * n0 + my * n1 + mz * n2
    ox = off * n0  # offsets from the point
    oy = off * n1
    oz = off * n2
    res[0], res[1], res[2] = px + ox, py + oy, pz + oz
    res[3], res[4], res[5] = n0, n1, n2
    if order < 2 or cnt < 6:
        return True
    # Local frame (u, v) in the plane: u along the largest eigenvector made ⟂ n.
    dot = e0 * n0 + e1 * n1 + e2 * n2
    u0 = e0 - dot * n0
    u1 = e1 - dot * n1
    u2 = e2 - dot * n2
    un = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if un < 1e-9:
        u0, u1, u2 = (1.0, 0.0, 0.0) if abs(n0) < 0.9 else (0.0, 1.0, 0.0)
        dot = u0 * n0 + u1 * n1 + u2 * n2
        u0 -= dot * n0
        u1 -= dot * n1
        u2 -= dot * n2
        un = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    u0 /= un
    u1 /= un
    u2 /= un
    v0, v1, v2 = _cross(n0, n1, n2, u0, u1, u2)
    A = np.zeros((6, 6))
    b = np.zeros(6)
    phi = np.empty(6)
    inv_r = 1.0 / radius
    for k in range(cnt):
        qx = Q[k, 0] - ox
        qy = Q[k, 1] - oy
        qz = Q[k, 2] - oz
        uu = (qx * u0 + qy * u1 + qz * u2) * inv_r
        vv = (qx * v0 + qy * v1 + qz * v2) * inv_r
        hh = qx * n0 + qy * n1 + qz * n2
        phi[0] = 1.0
        phi[1] = uu
        phi[2] = vv
        phi[3] = uu * uu
        phi[4] = uu * vv
        phi[5] = vv * vv
        wk = w[k]
        for a in range(6):
            wa = wk * phi[a]
            b[a] += wa * hh
            for c in range(a + 1):
                A[a, c] += wa * phi[c]
    for a in range(6):
        for c in range(a + 1, 6):
            A[a, c] = A[c, a]
    if not _solve_spd(A, b, 6):
        return True
    a0 = b[0]
    gu = b[1] * inv_r
    gv = b[2] * inv_r
    res[0] += a0 * n0
    res[1] += a0 * n1
    res[2] += a0 * n2
    m0 = n0 - gu * u0 - gv * v0
    m1 = n1 - gu * u1 - gv * v1
    m2 = n2 - gu * u2 - gv * v2
    mn = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    res[3], res[4], res[5] = m0 / mn, m1 / mn, m2 / mn
    return True


@numba.njit(cache=True)
def mls_grid(grid, half, dilation, radius, order, up, max_step):
    """MLS projection (Alexa et al. 2003 / PCL ``MovingLeastSquares``) of every point of an
    organized (H, W, 3) grid, the neighbours being the grid points of the (2·half+1)² window
    (every ``dilation``-th pixel) within ``radius`` in 3-D (a radius search that uses the
    organization). With ``max_step > 0`` the neighbourhood is a cylinder along ``up``
    instead: lateral distance (⟂ up) within ``radius`` and height difference within
    ``max_step``, weighted by the lateral distance — so that a point thrown off the surface
    by depth noise (which lies along the view, about along up) still finds its neighbours
    and is projected back, while a layer ``max_step`` higher or lower stays apart.

    Per point: Gaussian weights ``exp(−d²/radius²)``; weighted centroid and covariance → local
    plane, normal n = smallest eigenvector. ``order`` 1: the point is projected onto that
    plane. ``order`` 2: a weighted least-squares height field
    ``w = a0 + a1 u + a2 v + a3 u² + a4 uv + a5 v²`` is fitted in the plane's (u, v, w) frame
    with origin at the point's projection; the point moves to ``origin + a0 n`` and the normal
    becomes ``n − a1 e_u − a2 e_v`` (normalised). Normals satisfy ``n · up ≥ 0``. Curvature:
    the surface variation ``λ0 / (λ0 + λ1 + λ2)``.

    Returns ``(points (H, W, 3), normals (H, W, 3), curvature (H, W))``, NaN where the grid
    has no point or fewer than 3 neighbours.
    """
    H, W = grid.shape[0], grid.shape[1]
    side = 2 * half + 1
    out = np.full((H, W, 3), np.nan)
    normals = np.full((H, W, 3), np.nan)
    curvature = np.full((H, W), np.nan)
    r2 = radius * radius
    for r in range(H):
        Q = np.empty((side * side, 3))
        w = np.empty(side * side)
        res = np.empty(7)
        for c in range(W):
            px, py, pz = grid[r, c, 0], grid[r, c, 1], grid[r, c, 2]
            if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
                continue
            cnt = 0
            for i in range(-half, half + 1):
                rr = r + i * dilation
                if rr < 0 or rr >= H:
                    continue
                for j in range(-half, half + 1):
                    cc = c + j * dilation
                    if cc < 0 or cc >= W:
                        continue
                    dx = grid[rr, cc, 0] - px
                    dy = grid[rr, cc, 1] - py
                    dz = grid[rr, cc, 2] - pz
                    d2 = dx * dx + dy * dy + dz * dz
                    if max_step > 0.0:
                        step = dx * up[0] + dy * up[1] + dz * up[2]
                        if not abs(step) <= max_step:  # False for NaN
                            continue
                        d2 -= step * step
                    if d2 <= r2:  # False for NaN
                        Q[cnt, 0] = dx
                        Q[cnt, 1] = dy
                        Q[cnt, 2] = dz
                        w[cnt] = math.exp(-d2 / r2)
                        cnt += 1
            if _mls_point(px, py, pz, Q, w, cnt, radius, order, up, res):
                for k in range(3):
                    out[r, c, k] = res[k]
                    normals[r, c, k] = res[3 + k]
                curvature[r, c] = res[6]
    return out, normals, curvature


@numba.njit(cache=True)
def mls_neighbors(points, neighbors, radius, order, up):
    """:func:`mls_grid` for an (N, 3) cloud with an explicit (N, K) neighbour-index matrix
    (−1 padded, e.g. a KD-tree radius search). Returns (points, normals, curvature) with NaN
    rows where there are fewer than 3 neighbours."""
    n_pts = points.shape[0]
    k_max = neighbors.shape[1]
    out = np.full((n_pts, 3), np.nan)
    normals = np.full((n_pts, 3), np.nan)
    curvature = np.full(n_pts, np.nan)
    r2 = radius * radius
    for i in range(n_pts):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
            continue
        Q = np.empty((k_max, 3))
        w = np.empty(k_max)
        res = np.empty(7)
        cnt = 0
        for k in range(k_max):
            j = neighbors[i, k]
            if j < 0:
                continue
            dx = points[j, 0] - px
            dy = points[j, 1] - py
            dz = points[j, 2] - pz
            d2 = dx * dx + dy * dy + dz * dz
            if d2 <= r2:
                Q[cnt, 0] = dx
                Q[cnt, 1] = dy
                Q[cnt, 2] = dz
                w[cnt] = math.exp(-d2 / r2)
                cnt += 1
        if _mls_point(px, py, pz, Q, w, cnt, radius, order, up, res):
            for k in range(3):
                out[i, k] = res[k]
                normals[i, k] = res[3 + k]
            curvature[i] = res[6]
    return out, normals, curvature


@numba.njit(cache=True)
def convexity_grid(points, normals, cos_threshold):
    """Convex points of an organized grid (see :func:`systems.grasp.surface.convexity_map`):
    over the 3 × 3 patch, connections whose normals differ by more than the threshold angle
    (``n1 · n2 < cos_threshold``) must all satisfy ``n1 · d̂ − n2 · d̂ > 0``, and there must be
    at least one such connection."""
    H, W = points.shape[0], points.shape[1]
    out = np.zeros((H, W), dtype=np.bool_)
    for r in range(H):
        for c in range(W):
            n1x, n1y, n1z = normals[r, c, 0], normals[r, c, 1], normals[r, c, 2]
            p1x, p1y, p1z = points[r, c, 0], points[r, c, 1], points[r, c, 2]
            if not (math.isfinite(n1x) and math.isfinite(p1x) and math.isfinite(p1z)):
                continue
            checked = 0
            convex = True
            for rr in range(max(0, r - 1), min(H, r + 2)):
                for cc in range(max(0, c - 1), min(W, c + 2)):
                    if rr == r and cc == c:
                        continue
                    n2x, n2y, n2z = normals[rr, cc, 0], normals[rr, cc, 1], normals[rr, cc, 2]
                    if not (n1x * n2x + n1y * n2y + n1z * n2z < cos_threshold):
                        continue  # NaN or similar normals: not checked
                    dx = p1x - points[rr, cc, 0]
                    dy = p1y - points[rr, cc, 1]
                    dz = p1z - points[rr, cc, 2]
                    dn = math.sqrt(dx * dx + dy * dy + dz * dz)
                    if not dn > 0.0:
                        continue
                    checked += 1
                    s = ((n1x - n2x) * dx + (n1y - n2y) * dy + (n1z - n2z) * dz) / dn
                    if not s > 0.0:
                        convex = False
            out[r, c] = convex and checked > 0
    return out


# ---------------------------------------------------------------------------------------------
# Sliding-window histogram entropy.


@numba.njit(cache=True)
def window_entropy(labels, evaluate, half, n_bins):
    """Entropy ``−Σ p log p`` (nats) of the histogram of ``labels`` in the (2·half+1)² window
    around every pixel where ``evaluate`` is True; NaN elsewhere.

    ``labels`` (H, W) int32 hold the histogram bin of each pixel (−1 = no sample). The window
    histogram is updated incrementally while it slides along a row (Huang's running
    histogram): only the columns that enter or leave are touched, and ``Σ c log c`` is kept
    alongside, so the entropy ``log N − (Σ c log c)/N`` costs O(1) per evaluated pixel. Rows
    without a pixel to evaluate are skipped, and between two far-apart pixels the window jumps
    (leave + enter), so restricting ``evaluate`` (e.g. to convex points) saves work.
    """
    H, W = labels.shape
    out = np.full((H, W), np.nan)
    side = 2 * half + 1
    max_count = side * side
    clogc = np.zeros(max_count + 2)
    for c in range(1, max_count + 2):
        clogc[c] = c * math.log(c)
    for r in range(H):
        any_eval = False
        for c in range(W):
            if evaluate[r, c]:
                any_eval = True
                break
        if not any_eval:
            continue
        counts = np.zeros(n_bins, np.int32)
        r0 = max(0, r - half)
        r1 = min(H, r + half + 1)
        s = 0.0
        n = 0
        lo = 0  # current window columns [lo, hi)
        hi = 0
        for c in range(W):
            if not evaluate[r, c]:
                continue
            new_lo = max(0, c - half)
            new_hi = min(W, c + half + 1)
            # Columns leaving: [lo, min(hi, new_lo)); entering: [max(hi, new_lo), new_hi).
            for col in range(lo, min(hi, new_lo)):
                for rr in range(r0, r1):
                    lab = labels[rr, col]
                    if lab >= 0:
                        k = counts[lab]
                        s += clogc[k - 1] - clogc[k]
                        counts[lab] = k - 1
                        n -= 1
            for col in range(max(hi, new_lo), new_hi):
                for rr in range(r0, r1):
                    lab = labels[rr, col]
                    if lab >= 0:
                        k = counts[lab]
                        s += clogc[k + 1] - clogc[k]
                        counts[lab] = k + 1
                        n += 1
            lo = new_lo
            hi = new_hi
            if n > 0:
                e = math.log(n) - s / n
                out[r, c] = e if e > 1e-9 else 0.0  # round-off of log N − S/N
    return out

"""Compiled XPBD substep loop (numba): integrate, solve constraints, collide, update velocity.

One call advances a station step Δt in n substeps of h = Δt / n ("small steps", Macklin et
al. 2019: many substeps with few iterations converge better than few substeps with many
iterations). Per substep:

1. predict: v ← e^(−c h) (v + h g), x* ← x + h v (mass-proportional damping c);
   attached particles (inverse mass 0) are moved to their finger-frame targets;
2. for each iteration, a Gauss–Seidel pass over the distance constraints and a Jacobi pass
   over the bending constraints (`_solve_bending`) with the XPBD update
   (Macklin, Müller, Chentanez 2016, eq. 18)
       Δλ = (−C − α̃ λ) / (Σ_k w_k |∇_k C|² + α̃),  α̃ = α / h²,  Δx_k = w_k ∇_k C Δλ,
   for distance constraints C = |x_i − x_j| − L and dihedral bending constraints
   (Müller et al. 2007, §4.2; gradients of Bridson et al. 2003) in the form
   C = 2 sin((θ − θ₀)/2), i.e. the energy ½ α⁻¹ C² = α⁻¹ (1 − cos(θ − θ₀)): equal to
   ½ α⁻¹ (θ − θ₀)² for small bends, and with no force at a flat fold (θ − θ₀ = ±π), where
   the plain θ − θ₀ flips sign between substeps and makes folds jitter. Optionally
   bending is solved on every m-th substep only (``bend_every``, default 1), with
   α̃ = α / (m h²) so that the correction carries the impulse of m substeps: for soft
   bending that is the explicit bending force integrated over m h; it is faster, but tight
   folds in piles jitter with it;
   then the long-range attachments of pinched cloth (`_solve_tethers`);
3. particle–triangle self-collision (`systems.cloth.self_collision`, with friction), solved
   both before and after step 2: with one pass, layers of a pile pressed together by the
   garments above and the stretch constraints keep undoing each other and the pile jitters;
4. rigid contacts: project each particle to a signed distance >= t/2 from every shape and
   apply positional Coulomb friction (Macklin et al. 2014, "Unified particle physics",
   eq. 24): the tangential displacement relative to the shape is removed when it is below
   μ_s · d (static), else shortened by μ_k · d, d the penetration depth;
5. v ← (x − x_prev) / h.

The force each constraint exerts on an attached particle, ∇_k C λ / h², is summed (and
averaged over the substeps) so that the grasp can tell what load the pinch carries.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from systems.cloth.sdf import shape_sdf
from systems.cloth.self_collision import closest_point_on_triangle

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
"""LLVM fast-math flags without "nnan"/"ninf", so NaN checks keep working. Every function a
fast-math kernel calls is ``inline="always"``: numba then inlines it before LLVM sees it. A
callee compiled on its own is linked in, and LLVM may or may not inline it depending on
whether it was compiled in this process or loaded from numba's cache; under fast math the
two give different roundings, and the cloth, chaotic like any pile, a different outcome
(a test passed or failed depending on which test had filled the cache first)."""


@njit(cache=True)
def interpolate_poses(R0, t0, R1, t1, n_sub):
    """Poses of S shapes at n_sub + 1 instants from (R0, t0) to (R1, t1): translation
    linear, rotation along the geodesic R0 · exp(s · log(R0ᵀ R1))."""
    S = R0.shape[0]
    R = np.empty((n_sub + 1, S, 3, 3))
    t = np.empty((n_sub + 1, S, 3))
    rel = np.empty((3, 3))
    for s in range(S):
        for a in range(3):
            for b in range(3):
                rel[a, b] = R0[s, 0, a] * R1[s, 0, b] + R0[s, 1, a] * R1[s, 1, b] + \
                    R0[s, 2, a] * R1[s, 2, b]
        c = min(max(0.5 * (rel[0, 0] + rel[1, 1] + rel[2, 2] - 1.0), -1.0), 1.0)
        ang = math.acos(c)
        ax, ay, az = rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]
        nrm = math.sqrt(ax * ax + ay * ay + az * az)
        if ang < 1e-12:
            ax, ay, az, ang = 0.0, 0.0, 1.0, 0.0
        elif nrm < 1e-9:  # half a turn: the axis is the column of rel + I of largest norm
            best = -1.0
            for col in range(3):
                vx, vy, vz = rel[0, col], rel[1, col], rel[2, col]
                if col == 0:
                    vx += 1.0
                elif col == 1:
                    vy += 1.0
                else:
                    vz += 1.0
                m = math.sqrt(vx * vx + vy * vy + vz * vz)
                if m > best:
                    best, ax, ay, az = m, vx / m, vy / m, vz / m
        else:
            ax, ay, az = ax / nrm, ay / nrm, az / nrm
        for k in range(n_sub + 1):
            f = k / n_sub
            th = f * ang
            sn, cs = math.sin(th), math.cos(th)
            oc = 1.0 - cs
            E = np.array([
                [cs + ax * ax * oc, ax * ay * oc - az * sn, ax * az * oc + ay * sn],
                [ay * ax * oc + az * sn, cs + ay * ay * oc, ay * az * oc - ax * sn],
                [az * ax * oc - ay * sn, az * ay * oc + ax * sn, cs + az * az * oc],
            ])
            for a in range(3):
                for b in range(3):
                    R[k, s, a, b] = R0[s, a, 0] * E[0, b] + R0[s, a, 1] * E[1, b] + \
                        R0[s, a, 2] * E[2, b]
                t[k, s, a] = t0[s, a] + f * (t1[s, a] - t0[s, a])
    return R, t


@njit(cache=True)
def collider_candidates(x, v, margin, dt, kinds, params, planes, n_planes, R, t, motion):
    """(particle, shape) pairs that may touch during the step: distance at the step's end
    pose below margin + 2 |v| Δt + the shape's sweep + 5 mm."""
    N, S = x.shape[0], kinds.shape[0]
    out_p = np.empty(N * S, dtype=np.int64)
    out_s = np.empty(N * S, dtype=np.int64)
    n = 0
    for i in range(N):
        speed = math.sqrt(v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
        for s in range(S):
            dx, dy, dz = x[i, 0] - t[s, 0], x[i, 1] - t[s, 1], x[i, 2] - t[s, 2]
            lx = R[s, 0, 0] * dx + R[s, 1, 0] * dy + R[s, 2, 0] * dz
            ly = R[s, 0, 1] * dx + R[s, 1, 1] * dy + R[s, 2, 1] * dz
            lz = R[s, 0, 2] * dx + R[s, 1, 2] * dy + R[s, 2, 2] * dz
            d = shape_sdf(kinds[s], params[s], planes[s], n_planes[s], lx, ly, lz)[0]
            if d < margin[i] + 2.0 * speed * dt + motion[s] + 0.005:
                out_p[n] = i
                out_s[n] = s
                n += 1
    return out_p[:n].copy(), out_s[:n].copy()


@njit(cache=True, inline="always")
def _combine(a, b):
    return 0.0 if a + b <= 0.0 else 2.0 * a * b / (a + b)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _solve_distance(x, w, ei, ej, rest, alpha, lam, inv_h2, react):
    for c in range(ei.shape[0]):
        i, j = ei[c], ej[c]
        wi, wj = w[i], w[j]
        if wi + wj == 0.0:
            continue
        dx, dy, dz = x[i, 0] - x[j, 0], x[i, 1] - x[j, 1], x[i, 2] - x[j, 2]
        ln = math.sqrt(dx * dx + dy * dy + dz * dz)
        if ln < 1e-12:
            continue
        nx, ny, nz = dx / ln, dy / ln, dz / ln
        at = alpha[c] * inv_h2
        dl = (-(ln - rest[c]) - at * lam[c]) / (wi + wj + at)
        lam[c] += dl
        x[i, 0] += wi * dl * nx
        x[i, 1] += wi * dl * ny
        x[i, 2] += wi * dl * nz
        x[j, 0] -= wj * dl * nx
        x[j, 1] -= wj * dl * ny
        x[j, 2] -= wj * dl * nz
        if wi == 0.0:
            f = dl * inv_h2
            react[i, 0] += f * nx
            react[i, 1] += f * ny
            react[i, 2] += f * nz
        if wj == 0.0:
            f = dl * inv_h2
            react[j, 0] -= f * nx
            react[j, 1] -= f * ny
            react[j, 2] -= f * nz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def dihedral_and_gradient(x, a, b, c, d):
    """Signed dihedral angle θ of quad (a, b, c, d) and the gradients of θ with respect to
    the wing vertices, ∇_c θ = −|e| n₁/|n₁|² and ∇_d θ = −|e| n₂/|n₂|² (n₁ = e × (c − a),
    n₂ = (d − a) × e, e = b − a), and s_c, s_d, the projections of c, d on e as fractions
    of |e|. The hinge gradients follow as ∇_a θ = −(1−s_c)∇_c θ − (1−s_d)∇_d θ and
    ∇_b θ = −s_c ∇_c θ − s_d ∇_d θ (Bridson et al. 2003). θ is NaN for a degenerate quad.

    Returns (θ, gcx, gcy, gcz, gdx, gdy, gdz, s_c, s_d)."""
    ax, ay, az = x[a, 0], x[a, 1], x[a, 2]
    ex, ey, ez = x[b, 0] - ax, x[b, 1] - ay, x[b, 2] - az
    cx, cy, cz = x[c, 0] - ax, x[c, 1] - ay, x[c, 2] - az
    dx, dy, dz = x[d, 0] - ax, x[d, 1] - ay, x[d, 2] - az
    n1x, n1y, n1z = ey * cz - ez * cy, ez * cx - ex * cz, ex * cy - ey * cx
    n2x, n2y, n2z = dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex
    n1sq = n1x * n1x + n1y * n1y + n1z * n1z
    n2sq = n2x * n2x + n2y * n2y + n2z * n2z
    e2 = ex * ex + ey * ey + ez * ez
    if n1sq < 1e-24 or n2sq < 1e-24 or e2 < 1e-24:
        return math.nan, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    el = math.sqrt(e2)
    crx, cry, crz = n1y * n2z - n1z * n2y, n1z * n2x - n1x * n2z, n1x * n2y - n1y * n2x
    theta = math.atan2((crx * ex + cry * ey + crz * ez) / el, n1x * n2x + n1y * n2y + n1z * n2z)
    k1 = -el / n1sq
    k2 = -el / n2sq
    sc = (cx * ex + cy * ey + cz * ez) / e2
    sd = (dx * ex + dy * ey + dz * ez) / e2
    return theta, k1 * n1x, k1 * n1y, k1 * n1z, k2 * n2x, k2 * n2y, k2 * n2z, sc, sd


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _solve_bending(x, w, quads, rest, alpha, overlap, lam, inv_h2, dx):
    """One Jacobi pass over the bending constraints: every correction is computed from the
    same positions and the sum is applied at the end. Cloth bending is soft (α̃ ≫ Σ w |∇C|²),
    where Jacobi and Gauss–Seidel agree, and independent corrections let the CPU overlap
    them (≈ 1.4× faster). ``overlap`` (the most constraints any of the quad's particles is
    in) multiplies the denominator's Σ w |∇C|² term, so stiff bending under-relaxes rather
    than overshoots; in the soft limit it changes nothing.

    Bending adds nothing to the load on pinched particles (``react``): its four gradients sum
    to zero, so a pinch carries only a moment from it, which the pads hold; and a fold
    squeezed flat between the pads has nearly collinear wings, whose huge gradients would
    count as a spurious in-plane load."""
    dx[:] = 0.0
    for c in range(quads.shape[0]):
        a, b, cc, d = quads[c, 0], quads[c, 1], quads[c, 2], quads[c, 3]
        theta, gcx, gcy, gcz, gdx, gdy, gdz, sc, sd = dihedral_and_gradient(x, a, b, cc, d)
        if math.isnan(theta):
            continue
        delta = theta - rest[c]
        if delta > math.pi:
            delta -= 2.0 * math.pi
        elif delta < -math.pi:
            delta += 2.0 * math.pi
        C = 2.0 * math.sin(0.5 * delta)
        s = math.cos(0.5 * delta)
        gcx, gcy, gcz, gdx, gdy, gdz = s * gcx, s * gcy, s * gcz, s * gdx, s * gdy, s * gdz
        gax = -(1.0 - sc) * gcx - (1.0 - sd) * gdx
        gay = -(1.0 - sc) * gcy - (1.0 - sd) * gdy
        gaz = -(1.0 - sc) * gcz - (1.0 - sd) * gdz
        gbx = -sc * gcx - sd * gdx
        gby = -sc * gcy - sd * gdy
        gbz = -sc * gcz - sd * gdz
        wa, wb, wc, wd = w[a], w[b], w[cc], w[d]
        denom = (wa * (gax * gax + gay * gay + gaz * gaz)
                 + wb * (gbx * gbx + gby * gby + gbz * gbz)
                 + wc * (gcx * gcx + gcy * gcy + gcz * gcz)
                 + wd * (gdx * gdx + gdy * gdy + gdz * gdz))
        if denom == 0.0:
            continue
        at = alpha[c] * inv_h2
        dl = (-C - at * lam[c]) / (overlap[c] * denom + at)
        lam[c] += dl
        fa, fb, fc, fd = wa * dl, wb * dl, wc * dl, wd * dl
        dx[a, 0] += fa * gax
        dx[a, 1] += fa * gay
        dx[a, 2] += fa * gaz
        dx[b, 0] += fb * gbx
        dx[b, 1] += fb * gby
        dx[b, 2] += fb * gbz
        dx[cc, 0] += fc * gcx
        dx[cc, 1] += fc * gcy
        dx[cc, 2] += fc * gcz
        dx[d, 0] += fd * gdx
        dx[d, 1] += fd * gdy
        dx[d, 2] += fd * gdz
    for i in range(x.shape[0]):
        x[i, 0] += dx[i, 0]
        x[i, 1] += dx[i, 1]
        x[i, 2] += dx[i, 2]


@njit(cache=True, inline="always")
def _friction(rx, ry, rz, nx, ny, nz, depth, mus, muk):
    """Tangential correction (to subtract) of relative displacement r at normal n."""
    rn = rx * nx + ry * ny + rz * nz
    tx, ty, tz = rx - rn * nx, ry - rn * ny, rz - rn * nz
    lt = math.sqrt(tx * tx + ty * ty + tz * tz)
    if lt < 1e-15:
        return 0.0, 0.0, 0.0
    if lt < mus * depth:
        return tx, ty, tz
    f = min(muk * depth / lt, 1.0)
    return f * tx, f * ty, f * tz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _solve_tethers(x, w, ti, ta, tl, inv_h2, react):
    """Long-range attachments (Kim, Chentanez, Müller 2012): the unilateral, rigid
    constraint |x_i − x_a| <= L from a particle to a pinched particle a, L the geodesic rest
    distance; it stops a hanging cloth from stretching further than its own length."""
    for c in range(ti.shape[0]):
        i, a = ti[c], ta[c]
        dx, dy, dz = x[i, 0] - x[a, 0], x[i, 1] - x[a, 1], x[i, 2] - x[a, 2]
        ln = math.sqrt(dx * dx + dy * dy + dz * dz)
        if ln <= tl[c] or w[i] == 0.0:
            continue
        f = (ln - tl[c]) / ln
        x[i, 0] -= f * dx
        x[i, 1] -= f * dy
        x[i, 2] -= f * dz
        if w[a] == 0.0:
            k = f * inv_h2 / w[i]
            react[a, 0] += k * dx
            react[a, 1] += k * dy
            react[a, 2] += k * dz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _solve_self(x, x_prev, w, tri, pp, pt, side, dist, mu_s, mu_k):
    """Particle–triangle self-collision (Müller et al. 2007, §4.4): keep particle p at
    C = (p − q)·n − D >= 0 from the closest point q = u a + v b + w c of the triangle, with
    n the face normal on p's side s when q is inside the face, else the unit vector from q
    to p (p is beside the triangle; the face normal would throw it across); ∇_p C = n and
    ∇_k C = −β_k n for the vertices (β = u, v, w), so Δλ = −C / (w_p + Σ β_k² w_k).
    Friction as for rigid contacts, on the displacement of p relative to q. A particle more
    than 3 D on the wrong side did not pass through the face within a substep (that moves it
    at most D + |v| h past) but went round its edge, and is left alone. Pairs with a pinched
    particle (w = 0) are skipped: between the pads the layers are squeezed closer than D,
    and pushing their free neighbours apart would fight the pinch."""
    for k in range(pp.shape[0]):
        p, t = pp[k], pt[k]
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        u, v, ww = closest_point_on_triangle(x[p, 0], x[p, 1], x[p, 2], x, a, b, c)
        qx = u * x[a, 0] + v * x[b, 0] + ww * x[c, 0]
        qy = u * x[a, 1] + v * x[b, 1] + ww * x[c, 1]
        qz = u * x[a, 2] + v * x[b, 2] + ww * x[c, 2]
        if u > 0.0 and v > 0.0 and ww > 0.0:  # over the face: its normal, on p's side
            e1x, e1y, e1z = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
            e2x, e2y, e2z = x[c, 0] - x[a, 0], x[c, 1] - x[a, 1], x[c, 2] - x[a, 2]
            nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
            nn = math.sqrt(nx * nx + ny * ny + nz * nz)
            if nn < 1e-18:
                continue
            s = side[k] / nn
        else:  # beside it: the direction from its closest edge or corner
            nx, ny, nz = x[p, 0] - qx, x[p, 1] - qy, x[p, 2] - qz
            nn = math.sqrt(nx * nx + ny * ny + nz * nz)
            if nn < 1e-12:
                continue
            s = 1.0 / nn
        nx, ny, nz = nx * s, ny * s, nz * s
        C = (x[p, 0] - qx) * nx + (x[p, 1] - qy) * ny + (x[p, 2] - qz) * nz - dist
        if C >= 0.0 or -3.0 * dist > C:  # deeper: p went round the triangle's edge
            continue
        wp, wa, wb, wc = w[p], w[a], w[b], w[c]
        if wp == 0.0 or wa == 0.0 or wb == 0.0 or wc == 0.0:
            continue  # a pinched particle: the pads, not D, set the layers' spacing there
        den = wp + u * u * wa + v * v * wb + ww * ww * wc
        lam = -C / den
        x[p, 0] += wp * lam * nx
        x[p, 1] += wp * lam * ny
        x[p, 2] += wp * lam * nz
        fa, fb, fc = u * wa * lam, v * wb * lam, ww * wc * lam
        x[a, 0] -= fa * nx
        x[a, 1] -= fa * ny
        x[a, 2] -= fa * nz
        x[b, 0] -= fb * nx
        x[b, 1] -= fb * ny
        x[b, 2] -= fb * nz
        x[c, 0] -= fc * nx
        x[c, 1] -= fc * ny
        x[c, 2] -= fc * nz
        qx = u * x[a, 0] + v * x[b, 0] + ww * x[c, 0]
        qy = u * x[a, 1] + v * x[b, 1] + ww * x[c, 1]
        qz = u * x[a, 2] + v * x[b, 2] + ww * x[c, 2]
        ox = u * x_prev[a, 0] + v * x_prev[b, 0] + ww * x_prev[c, 0]
        oy = u * x_prev[a, 1] + v * x_prev[b, 1] + ww * x_prev[c, 1]
        oz = u * x_prev[a, 2] + v * x_prev[b, 2] + ww * x_prev[c, 2]
        rx = (x[p, 0] - x_prev[p, 0]) - (qx - ox)
        ry = (x[p, 1] - x_prev[p, 1]) - (qy - oy)
        rz = (x[p, 2] - x_prev[p, 2]) - (qz - oz)
        mus = 0.5 * (mu_s[p] + mu_s[a])
        muk = 0.5 * (mu_k[p] + mu_k[a])
        fx, fy, fz = _friction(rx, ry, rz, nx, ny, nz, -C, mus, muk)
        gp = wp / den
        x[p, 0] -= gp * fx
        x[p, 1] -= gp * fy
        x[p, 2] -= gp * fz
        ga, gb, gc = u * wa / den, v * wb / den, ww * wc / den
        x[a, 0] += ga * fx
        x[a, 1] += ga * fy
        x[a, 2] += ga * fz
        x[b, 0] += gb * fx
        x[b, 1] += gb * fy
        x[b, 2] += gb * fz
        x[c, 0] += gc * fx
        x[c, 1] += gc * fy
        x[c, 2] += gc * fz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _solve_contacts(x, x_prev, w, cand_p, cand_s, kinds, params, planes, n_planes, R, t, Rp, tp,
                    shape_mus, shape_muk, margin, mu_s, mu_k):
    for c in range(cand_p.shape[0]):
        i, s = cand_p[c], cand_s[c]
        if w[i] == 0.0:
            continue
        dx, dy, dz = x[i, 0] - t[s, 0], x[i, 1] - t[s, 1], x[i, 2] - t[s, 2]
        lx = R[s, 0, 0] * dx + R[s, 1, 0] * dy + R[s, 2, 0] * dz
        ly = R[s, 0, 1] * dx + R[s, 1, 1] * dy + R[s, 2, 1] * dz
        lz = R[s, 0, 2] * dx + R[s, 1, 2] * dy + R[s, 2, 2] * dz
        d, mx, my, mz = shape_sdf(kinds[s], params[s], planes[s], n_planes[s], lx, ly, lz)
        m = margin[i]
        if d >= m:
            continue
        nx = R[s, 0, 0] * mx + R[s, 0, 1] * my + R[s, 0, 2] * mz
        ny = R[s, 1, 0] * mx + R[s, 1, 1] * my + R[s, 1, 2] * mz
        nz = R[s, 2, 0] * mx + R[s, 2, 1] * my + R[s, 2, 2] * mz
        depth = m - d
        x[i, 0] += depth * nx
        x[i, 1] += depth * ny
        x[i, 2] += depth * nz
        # where the shape's material point now under the particle was one substep ago
        lx, ly, lz = lx + depth * mx, ly + depth * my, lz + depth * mz
        ox = Rp[s, 0, 0] * lx + Rp[s, 0, 1] * ly + Rp[s, 0, 2] * lz + tp[s, 0]
        oy = Rp[s, 1, 0] * lx + Rp[s, 1, 1] * ly + Rp[s, 1, 2] * lz + tp[s, 1]
        oz = Rp[s, 2, 0] * lx + Rp[s, 2, 1] * ly + Rp[s, 2, 2] * lz + tp[s, 2]
        # relative displacement = particle's − shape point's = (x − x_prev) − (x − o)
        rx, ry, rz = ox - x_prev[i, 0], oy - x_prev[i, 1], oz - x_prev[i, 2]
        fx, fy, fz = _friction(rx, ry, rz, nx, ny, nz, depth,
                               _combine(mu_s[i], shape_mus[s]), _combine(mu_k[i], shape_muk[s]))
        x[i, 0] -= fx
        x[i, 1] -= fy
        x[i, 2] -= fz


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def run_substeps(x, v, w, gravity, dt, n_sub, n_iter, bend_every, damping, v_max,
                 ei, ej, e_rest, e_alpha, quads, b_rest, b_alpha, b_overlap,
                 att_idx, att_target, tether_i, tether_a, tether_len,
                 cand_p, cand_s, kinds, params, planes, n_planes, Rs, ts, shape_mus, shape_muk,
                 margin, mu_s, mu_k, tri, self_p, self_t, self_side, self_dist):
    """Advance x, v (modified in place) by dt; returns (N, 3) mean constraint force on the
    attached particles (N)."""
    N = x.shape[0]
    h = dt / n_sub
    inv_h2 = 1.0 / (h * h)
    decay = math.exp(-damping * h)
    x_prev = np.empty_like(x)
    react = np.zeros((N, 3))
    lam_e = np.zeros(ei.shape[0])
    lam_b = np.zeros(quads.shape[0])
    dx = np.empty_like(x)
    for k in range(1, n_sub + 1):
        for i in range(N):
            for q in range(3):
                x_prev[i, q] = x[i, q]
            if w[i] > 0.0:
                v0 = (v[i, 0] + h * gravity[0]) * decay
                v1 = (v[i, 1] + h * gravity[1]) * decay
                v2 = (v[i, 2] + h * gravity[2]) * decay
                sp = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                if sp > v_max:
                    v0, v1, v2 = v0 * v_max / sp, v1 * v_max / sp, v2 * v_max / sp
                x[i, 0] += h * v0
                x[i, 1] += h * v1
                x[i, 2] += h * v2
        for a in range(att_idx.shape[0]):
            for q in range(3):
                x[att_idx[a], q] = att_target[k, a, q]
        _solve_self(x, x_prev, w, tri, self_p, self_t, self_side, self_dist, mu_s, mu_k)
        lam_e[:] = 0.0
        lam_b[:] = 0.0
        bend_now = k % bend_every == 0 or k == n_sub
        span = bend_every if k % bend_every == 0 else k % bend_every
        for _ in range(n_iter):
            _solve_distance(x, w, ei, ej, e_rest, e_alpha, lam_e, inv_h2, react)
            if bend_now:
                _solve_bending(x, w, quads, b_rest, b_alpha, b_overlap, lam_b, inv_h2 / span,
                               dx)
        _solve_tethers(x, w, tether_i, tether_a, tether_len, inv_h2, react)
        _solve_self(x, x_prev, w, tri, self_p, self_t, self_side, self_dist, mu_s, mu_k)
        _solve_contacts(x, x_prev, w, cand_p, cand_s, kinds, params, planes, n_planes,
                        Rs[k], ts[k], Rs[k - 1], ts[k - 1], shape_mus, shape_muk,
                        margin, mu_s, mu_k)
        for i in range(N):
            for q in range(3):
                v[i, q] = (x[i, q] - x_prev[i, q]) / h
    return react / n_sub

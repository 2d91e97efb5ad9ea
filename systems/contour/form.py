"""Form acquisition and correction: Osawa, Kanou & Yamada 2014, §3.4 (eqs. 5–9) and eq. 11.

The traced contour is approximated by a polygon of N nodes P_1 … P_N (P_N is the trace's end
point P_1′, which should coincide with P_1) with side lengths L_1 … L_{N−1} and deflection
angles q = [θ_1, …, θ_{N−1}]^T. With P_1 at the origin and the side headings
φ_i = −(θ_1 + … + θ_i) (θ_1 orients the first side; θ_i > 0 turns clockwise, the sign of
eq. 4 for a contour traced clockwise):

    P_N = f(q) = Σ_i L_i [cos φ_i, sin φ_i]^T                                    (eq. 5)
    J(q) = ∂f/∂q^T,  column j = Σ_{i ≥ j} L_i [sin φ_i, −cos φ_i]^T  (2 × (N−1))  (eq. 6)
    q_{t+1} = q_t + J^+(q_t) (P_1 − P_{N,t}),  J^+ = J^T (J J^T)^{−1}              (eq. 7)
    P_{N,t} = f(q_t)                                                            (eq. 8)

until ‖P_1 − P_{N,t}‖ ≤ α (eq. 9): the "converged shape" keeps the side lengths and adjusts
the deflection angles (the least-norm change per iteration).

The discrepancy E_H (eq. 11) between the actual shape x and the developed shape y is
Σ|x_i − y_i| / Σ x_i over binary images of the two regions (inside = 1). The paper does not
say how the two were overlaid. We rasterise both with ``cv2.fillPoly`` on a common grid, put
their area centroids on each other and take the rotation of the developed shape about its
centroid that minimises E_H (every 2° on a 4× coarser grid, then refined to 0.05° on the
0.5 mm grid), optionally also over the mirror image. Principal axes are not used: a square or a
circle has none, and E_H is then arbitrary. The result is therefore E_H under the best
rigid overlay with matched centroids.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _vector(name: str, a: NDArray, n: int | None = None) -> NDArray[np.float64]:
    v = np.asarray(a, dtype=np.float64)
    if v.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {v.shape}")
    if n is not None and len(v) != n:
        raise ValueError(f"{name} must have {n} entries, got {len(v)}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} contains NaN or inf")
    return v


def _polygon(name: str, a: NDArray, min_points: int) -> NDArray[np.float64]:
    p = np.asarray(a, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name} must be an (n, 2) array, got shape {p.shape}")
    if len(p) < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {len(p)}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} contains NaN or inf")
    return p


def side_headings(deflection_rad: NDArray) -> NDArray[np.float64]:
    """φ_i = −(θ_1 + … + θ_i), the heading of side i."""
    return -np.cumsum(np.asarray(deflection_rad, dtype=np.float64))


def end_point(deflection_rad: NDArray, side_lengths_m: NDArray) -> NDArray[np.float64]:
    """P_N = f(q) (eq. 5), with P_1 at the origin."""
    q = _vector("deflection_rad", deflection_rad)
    L = _vector("side_lengths_m", side_lengths_m, len(q))
    phi = side_headings(q)
    return np.array([L @ np.cos(phi), L @ np.sin(phi)])


def end_point_jacobian(deflection_rad: NDArray, side_lengths_m: NDArray
                       ) -> NDArray[np.float64]:
    """J(q) = ∂f/∂q^T (eq. 6), 2 × (N − 1)."""
    q = _vector("deflection_rad", deflection_rad)
    L = _vector("side_lengths_m", side_lengths_m, len(q))
    phi = side_headings(q)
    terms = np.stack([L * np.sin(phi), -L * np.cos(phi)])  # ∂(L_i e_i)/∂θ_j for i ≥ j
    return np.cumsum(terms[:, ::-1], axis=1)[:, ::-1]


@dataclass(frozen=True, eq=False)
class DevelopedShape:
    """A developed shape: the polygon P_1 … P_N as side lengths and deflection angles.

    ``side_lengths_m`` = L_1 … L_{N−1}; ``deflection_rad`` = q = θ_1 … θ_{N−1} (θ_1 orients
    the first side: its heading is −θ_1). ``ok`` is False (with the reason) for an empty
    shape. ``vertices_m()`` gives P_1 = (0, 0) … P_N = f(q).
    """

    side_lengths_m: NDArray[np.float64]
    deflection_rad: NDArray[np.float64]
    ok: bool = True
    reason: str = ""

    def __post_init__(self) -> None:
        q = _vector("deflection_rad", self.deflection_rad)
        L = _vector("side_lengths_m", self.side_lengths_m, len(q))
        if np.any(L < 0):
            raise ValueError("side_lengths_m must be ≥ 0")
        object.__setattr__(self, "deflection_rad", _frozen(q.copy()))
        object.__setattr__(self, "side_lengths_m", _frozen(L.copy()))

    @classmethod
    def empty(cls, reason: str) -> DevelopedShape:
        """No shape ("nothing found") with the reason."""
        return cls(np.zeros(0), np.zeros(0), ok=False, reason=reason)

    @classmethod
    def from_vertices(cls, vertices_m: NDArray, closed: bool = True) -> DevelopedShape:
        """The shape of a polygon's vertices in traced order. ``closed``: the polygon is
        closed, so the chain returns to the first vertex (N = len + 1, P_N = P_1)."""
        v = _polygon("vertices_m", vertices_m, 3 if closed else 2)
        if closed:
            v = np.vstack([v, v[:1]])
        d = np.diff(v, axis=0)
        L = np.hypot(d[:, 0], d[:, 1])
        if np.any(L == 0):
            raise ValueError("vertices_m has repeated consecutive vertices")
        phi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        q = -np.diff(np.concatenate([[0.0], phi]))
        q[1:] = np.pi - np.mod(np.pi - q[1:], 2 * np.pi)  # turns in (−π, π]
        return cls(L, q)

    @property
    def num_nodes(self) -> int:
        """N."""
        return len(self.side_lengths_m) + 1 if self.ok else 0

    def vertices_m(self) -> NDArray[np.float64]:
        """P_1 … P_N (N, 2), P_1 at the origin (eq. 5's partial sums)."""
        phi = side_headings(self.deflection_rad)
        steps = self.side_lengths_m[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
        return np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])

    @property
    def gap_m(self) -> float:
        """‖P_1 − P_N‖, the start–end gap (eq. 9)."""
        return float(np.linalg.norm(self.vertices_m()[-1])) if self.ok else float("nan")

    def polygon_m(self) -> NDArray[np.float64]:
        """The closed outline P_1 … P_N (P_N dropped when it meets P_1 within 1e-9 m):
        "represented by a closed curve by connecting P_1 and P_1′" (§4.3)."""
        v = self.vertices_m()
        return v[:-1] if np.linalg.norm(v[-1] - v[0]) <= 1e-9 else v


def developed_shape_from_contour(points_m: NDArray, node_indices: NDArray,
                                 node_deflections_rad: NDArray | None = None
                                 ) -> DevelopedShape:
    """The developed shape of a traced contour (§3.4): nodes = its first point, the given
    inner nodes (corners / regrasp points, ascending indices) and its last point.

    L_i are the distances between consecutive nodes. θ_1 orients the first side. The inner
    nodes' θ_i are ``node_deflections_rad`` when given (e.g. eq. 4's θ at the corners, as the
    paper builds its developed shapes from the measured corner angles), otherwise the turns
    of the node polygon itself.
    """
    p = _polygon("points_m", points_m, 2)
    idx = np.asarray(node_indices, dtype=np.int64).reshape(-1)
    if idx.size and (idx.min() <= 0 or idx.max() >= len(p) - 1 or np.any(np.diff(idx) <= 0)):
        raise ValueError("node_indices must be ascending and strictly inside the contour")
    nodes = p[np.concatenate([[0], idx, [len(p) - 1]])]
    d = np.diff(nodes, axis=0)
    L = np.hypot(d[:, 0], d[:, 1])
    if np.any(L == 0):
        return DevelopedShape.empty("two nodes coincide")
    shape = DevelopedShape.from_vertices(nodes, closed=False)
    if node_deflections_rad is not None:
        th = _vector("node_deflections_rad", node_deflections_rad, len(idx))
        q = shape.deflection_rad.copy()
        q[1:] = th
        shape = DevelopedShape(L, q)
    return shape


@dataclass(frozen=True)
class FormParams:
    """Parameters of the form correction (eqs. 7–9)."""

    alpha_m: float = 1e-9  # α in eq. 9, "an infinitesimally small value" (§3.4)
    max_iterations: int = 20  # ours: the paper converged in 3

    def __post_init__(self) -> None:
        if not (np.isfinite(self.alpha_m) and self.alpha_m > 0):
            raise ValueError(f"FormParams.alpha_m must be positive, got {self.alpha_m}")
        if int(self.max_iterations) < 1:
            raise ValueError(f"FormParams.max_iterations must be ≥ 1, got "
                             f"{self.max_iterations}")


@dataclass(frozen=True, eq=False)
class FormCorrection:
    """Result of the form correction: the converged shape, or why it did not converge."""

    shape: DevelopedShape
    converged: bool
    iterations: int
    gaps_m: NDArray[np.float64]  # ‖P_1 − P_N‖ before each iteration and after the last
    reason: str = ""


def correct_form(shape: DevelopedShape, params: FormParams | None = None) -> FormCorrection:
    """The converged shape (eqs. 7–9): q ← q + J^+(q)(P_1 − f(q)) until ‖P_1 − f(q)‖ ≤ α."""
    params = FormParams() if params is None else params
    if not isinstance(shape, DevelopedShape):
        raise ValueError(f"shape must be a DevelopedShape, got {type(shape).__name__}")
    if not shape.ok:
        return FormCorrection(shape, False, 0, _frozen(np.zeros(0)),
                              f"empty shape: {shape.reason}")
    L, q = shape.side_lengths_m, shape.deflection_rad.copy()
    if len(L) < 2:
        return FormCorrection(shape, False, 0, _frozen(np.array([shape.gap_m])),
                              "a shape of one side cannot be closed")
    if L.max() > L.sum() - L.max():
        return FormCorrection(shape, False, 0, _frozen(np.array([shape.gap_m])),
                              "the longest side exceeds the sum of the others: no closed "
                              "polygon has these side lengths")
    gaps = [float(np.linalg.norm(end_point(q, L)))]
    it = 0
    while gaps[-1] > params.alpha_m and it < params.max_iterations:
        J = end_point_jacobian(q, L)
        JJt = J @ J.T
        if np.linalg.cond(JJt) > 1e12:
            return FormCorrection(DevelopedShape(L, q), False, it, _frozen(np.array(gaps)),
                                  "J J^T is singular (all sides collinear)")
        q = q + J.T @ np.linalg.solve(JJt, -end_point(q, L))  # P_1 = 0
        it += 1
        gaps.append(float(np.linalg.norm(end_point(q, L))))
    converged = gaps[-1] <= params.alpha_m
    return FormCorrection(DevelopedShape(L, q), converged, it, _frozen(np.array(gaps)),
                          "" if converged else f"gap {gaps[-1]:.3g} m > α after {it} "
                          "iterations")


@dataclass(frozen=True)
class DiscrepancyParams:
    """Rasterisation and overlay of the discrepancy E_H (eq. 11); all ours."""

    m_per_px: float = 0.5e-3  # raster resolution
    coarse_factor: int = 4  # coarse search grid = m_per_px · coarse_factor
    coarse_step_deg: float = 2.0  # rotation search: every 2° on the coarse grid, then
    fine_step_deg: float = 0.05  # 0.25° steps ±2° and these steps ±0.25° on the fine grid
    allow_reflection: bool = False  # also try the mirror image of the developed shape

    def __post_init__(self) -> None:
        if not (np.isfinite(self.m_per_px) and self.m_per_px > 0):
            raise ValueError(f"DiscrepancyParams.m_per_px must be positive, got "
                             f"{self.m_per_px}")
        if int(self.coarse_factor) < 1:
            raise ValueError("DiscrepancyParams.coarse_factor must be ≥ 1")
        if not (0 < self.fine_step_deg <= self.coarse_step_deg <= 90):
            raise ValueError("DiscrepancyParams: need 0 < fine_step_deg ≤ coarse_step_deg ≤ 90")


@dataclass(frozen=True, eq=False)
class Discrepancy:
    """E_H (eq. 11) and the overlay that gave it."""

    E_H: float
    rotation_rad: float  # of the developed shape about its centroid
    reflected: bool
    actual_area_m2: float
    developed_area_m2: float


def _centroid(p: NDArray[np.float64]) -> NDArray[np.float64]:
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = cross.sum() / 2
    if abs(a) < 1e-15:
        return p.mean(axis=0)
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * a)


def _raster(p: NDArray[np.float64], origin: NDArray, res: float, shape: tuple[int, int]
            ) -> NDArray[np.uint8]:
    img = np.zeros(shape, np.uint8)
    pix = np.round((p - origin) / res * 16).astype(np.int32)
    cv2.fillPoly(img, [pix], 1, lineType=cv2.LINE_8, shift=4)
    return img


def shape_discrepancy(actual_m: NDArray, developed_m: NDArray,
                      params: DiscrepancyParams | None = None) -> Discrepancy:
    """E_H (eq. 11) between the actual outline ``actual_m`` and a developed outline
    ``developed_m`` (closed polygons, (n, 2) m), after the overlay described in the module
    docstring."""
    params = DiscrepancyParams() if params is None else params
    act = _polygon("actual_m", actual_m, 3)
    dev = _polygon("developed_m", developed_m, 3)
    act = act - _centroid(act)
    dev = dev - _centroid(dev)
    radius = max(np.hypot(*act.T).max(), np.hypot(*dev.T).max())
    if radius <= 0:
        raise ValueError("actual_m and developed_m are degenerate (zero size)")

    def grid(res: float) -> tuple[NDArray, tuple[int, int]]:
        n = int(np.ceil(2 * radius / res)) + 4
        return np.full(2, -(n / 2) * res), (n, n)

    def cost(res: float, x_img: NDArray, origin: NDArray, size: tuple[int, int],
             angle: float, mirror: bool) -> float:
        d = dev * [1.0, -1.0] if mirror else dev
        c, s = np.cos(angle), np.sin(angle)
        y_img = _raster(d @ np.array([[c, s], [-s, c]]), origin, res, size)
        return float(np.count_nonzero(x_img != y_img))

    mirrors = (False, True) if params.allow_reflection else (False,)
    res_c = params.m_per_px * params.coarse_factor
    origin_c, size_c = grid(res_c)
    x_c = _raster(act, origin_c, res_c, size_c)
    angles = np.radians(np.arange(0.0, 360.0, params.coarse_step_deg))
    coarse = [(cost(res_c, x_c, origin_c, size_c, a, m), a, m) for m in mirrors for a in angles]
    _, a0, m0 = min(coarse)
    res = params.m_per_px
    origin, size = grid(res)
    x_img = _raster(act, origin, res, size)
    best = (np.inf, a0)
    for span, step in ((params.coarse_step_deg, max(params.fine_step_deg, 0.25)),
                       (max(params.fine_step_deg, 0.25), params.fine_step_deg)):
        centre = best[1]
        fine = centre + np.radians(np.arange(-span, span + 1e-9, step))
        best = min(best, *((cost(res, x_img, origin, size, a, m0), a) for a in fine))
    n_x = np.count_nonzero(x_img)
    if n_x == 0:
        raise ValueError("actual_m encloses no raster cell; lower DiscrepancyParams.m_per_px")
    area = lambda p: 0.5 * abs(np.sum(p[:, 0] * np.roll(p[:, 1], -1)  # noqa: E731
                                      - np.roll(p[:, 0], -1) * p[:, 1]))
    return Discrepancy(E_H=best[0] / n_x, rotation_rad=float(np.mod(best[1], 2 * np.pi)),
                       reflected=m0, actual_area_m2=float(area(act)),
                       developed_area_m2=float(area(dev)))

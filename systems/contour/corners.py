"""Contour curvature and corner edges: Osawa, Kanou & Yamada 2014, eq. 4, §3.3 and §4.1.

Curvature at contour pixel p_i, from the pixels ς steps before and after it along the
contour (eq. 4):

    θ_i = ATAN((y_i − y_{i−ς}) / (x_i − x_{i−ς})) − ATAN((y_{i+ς} − y_i) / (x_{i+ς} − x_i)),

evaluated with atan2 (so every direction is resolved) and wrapped to (−180°, 180°]. θ_i is the
deflection (turning) angle of the contour at p_i: for a contour traversed clockwise in a
right-handed x–y plane (the frame D of ``tracing_law``, i.e. the cloth on the right-hand
side), convex corners have θ_i > 0 and a straight contour θ_i = 0. "p_{i−ς} and p_{i+ς}
should be calculated based on average values of adjacent coordinate rows" (§3.3): with
α > 0 they are the means of the 2α + 1 points centred on i ± ς (α = 0 in §4.1).

A corner edge (§4.1) is a point whose θ_i lies in [30°, 150°] and is the highest θ_i
within 50 pixels along the contour.

ς, α and the 50-pixel window count points of the contour pixel row (chain-code steps), so
the points may be given in pixels or, for non-square pixels, already in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import maximum_filter1d


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class CornerParams:
    """Parameters of the curvature and the corner test (eq. 4, §4.1)."""

    varsigma_px: int = 200  # ς in eq. 4 (§4.2: 200 for the developed shapes; §4.1: 50)
    alpha_px: int = 0  # α of §4.1: half-width of the averaging of p_{i±ς} (0: none)
    theta_min_deg: float = 30.0  # §4.1: corner candidates satisfy 30 ≤ θ_i
    theta_max_deg: float = 150.0  # §4.1: … θ_i ≤ 150 deg
    window_px: int = 50  # §4.1: the highest θ_i "in the range of 50 pixel" is the corner

    def __post_init__(self) -> None:
        if int(self.varsigma_px) < 1:
            raise ValueError(f"CornerParams.varsigma_px must be ≥ 1, got {self.varsigma_px}")
        if int(self.alpha_px) < 0:
            raise ValueError(f"CornerParams.alpha_px must be ≥ 0, got {self.alpha_px}")
        if int(self.window_px) < 0:
            raise ValueError(f"CornerParams.window_px must be ≥ 0, got {self.window_px}")
        if not (0 <= self.theta_min_deg <= self.theta_max_deg <= 180):
            raise ValueError(f"CornerParams: need 0 ≤ theta_min_deg ≤ theta_max_deg ≤ 180, "
                             f"got {self.theta_min_deg}, {self.theta_max_deg}")


@dataclass(frozen=True, eq=False)
class Corners:
    """Corner edges found on a contour, or why none were (``reason``)."""

    indices: NDArray[np.int64]  # into the contour's points, ascending
    theta_rad: NDArray[np.float64]  # θ_i (eq. 4) at each corner
    points: NDArray[np.float64]  # (k, 2) the corners' coordinates
    reason: str = ""

    @property
    def count(self) -> int:
        return len(self.indices)

    @classmethod
    def none(cls, reason: str) -> Corners:
        """No corner edge: "nothing found" with the reason."""
        return cls(_frozen(np.zeros(0, np.int64)), _frozen(np.zeros(0)),
                   _frozen(np.zeros((0, 2))), reason)


def _check_points(points: NDArray) -> NDArray[np.float64]:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must be an (n, 2) array, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or inf")
    return p


def _averaged(p: NDArray[np.float64], alpha: int, closed: bool) -> NDArray[np.float64]:
    """Mean of the 2α + 1 points centred on each index (NaN where the window leaves an open
    contour)."""
    if alpha == 0:
        return p
    n = len(p)
    w = 2 * alpha + 1
    if closed:
        ext = np.concatenate([p[-alpha:], p, p[:alpha]])  # n > 2α when closed
        c = np.concatenate([np.zeros((1, 2)), np.cumsum(ext, axis=0)])
        return (c[w:] - c[:-w]) / w
    out = np.full_like(p, np.nan)
    if n >= w:
        c = np.concatenate([np.zeros((1, 2)), np.cumsum(p, axis=0)])
        out[alpha:n - alpha] = (c[w:] - c[:-w]) / w
    return out


def curvature(points: NDArray, varsigma_px: int = 200, alpha_px: int = 0,
              closed: bool = False) -> NDArray[np.float64]:
    """θ_i of eq. 4 (radians, in (−π, π]) at every point of a contour pixel row.

    ``points`` (n, 2) are consecutive contour points (x, y). On an open contour θ_i is NaN
    where i ± ς (± α) leaves the row; ``closed`` wraps around instead.
    """
    p = _check_points(points)
    s, a = int(varsigma_px), int(alpha_px)
    if s < 1 or a < 0:
        raise ValueError(f"need varsigma_px ≥ 1 and alpha_px ≥ 0, got {varsigma_px}, "
                         f"{alpha_px}")
    n = len(p)
    theta = np.full(n, np.nan)
    if n == 0 or (closed and n <= 2 * (s + a)):
        return theta
    avg = _averaged(p, a, closed)
    i = np.arange(n)
    if closed:
        before, after, mid = avg[(i - s) % n], avg[(i + s) % n], p
    else:
        i = i[(i - s >= 0) & (i + s < n)]
        if i.size == 0:
            return theta
        before, after, mid = avg[i - s], avg[i + s], p[i]
    d_in, d_out = mid - before, after - mid
    th = np.arctan2(d_in[:, 1], d_in[:, 0]) - np.arctan2(d_out[:, 1], d_out[:, 0])
    th = np.pi - np.mod(np.pi - th, 2 * np.pi)  # wrap to (−π, π]
    # A zero-length chord (a spur folding back on itself) has no direction.
    degenerate = (np.hypot(*d_in.T) == 0) | (np.hypot(*d_out.T) == 0)
    th[degenerate] = np.nan
    theta[i] = th
    return theta


def detect_corners(points: NDArray, params: CornerParams | None = None,
                   closed: bool = False) -> Corners:
    """Corner edges of a contour pixel row (§4.1): θ_i (eq. 4) within
    [theta_min_deg, theta_max_deg] and the highest within ``window_px`` points."""
    params = CornerParams() if params is None else params
    if not isinstance(params, CornerParams):
        raise ValueError("params must be a CornerParams")
    p = _check_points(points)
    if len(p) == 0:
        return Corners.none("empty contour")
    theta = curvature(p, params.varsigma_px, params.alpha_px, closed)
    if not np.any(np.isfinite(theta)):
        return Corners.none(f"contour of {len(p)} points is too short for ς = "
                            f"{params.varsigma_px}, α = {params.alpha_px}")
    lo, hi = np.radians(params.theta_min_deg), np.radians(params.theta_max_deg)
    with np.errstate(invalid="ignore"):
        cand = np.isfinite(theta) & (theta >= lo) & (theta <= hi)
    if not cand.any():
        return Corners.none(f"no θ_i in [{params.theta_min_deg:g}°, "
                            f"{params.theta_max_deg:g}°] (max θ = "
                            f"{np.degrees(np.nanmax(theta)):.1f}°)")
    w = int(params.window_px)
    score = np.where(cand, theta, -np.inf)
    local_max = maximum_filter1d(score, size=2 * w + 1, mode="wrap" if closed else "constant",
                                 cval=-np.inf)
    peak = cand & (score == local_max)
    # Plateaus of equal maxima → their middle point.
    idx = np.flatnonzero(peak)
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    centres = np.array([r[len(r) // 2] for r in runs], dtype=np.int64)
    # Equal maxima farther apart than a plateau but within the window: keep the first.
    order = centres[np.lexsort((centres, -theta[centres]))]
    kept: list[int] = []
    n = len(p)
    for c in order:  # few peaks: one per corner
        gaps = np.abs(np.array(kept) - c)
        if closed and gaps.size:
            gaps = np.minimum(gaps, n - gaps)
        if not kept or gaps.min() > w:
            kept.append(int(c))
    ind = np.sort(np.array(kept, dtype=np.int64))
    return Corners(_frozen(ind), _frozen(theta[ind].copy()), _frozen(p[ind].copy()))

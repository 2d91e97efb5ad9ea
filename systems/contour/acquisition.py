"""From a traced closed contour to the developed and converged shapes: Osawa, Kanou &
Yamada 2014, §3.4 and §4.2–4.3, with the corner test of §4.1.

``acquire_shape`` takes the joined contour (``TraceState.points_m``: the chain codes of §3.3
mapped to metres, starting at the first P_k) of a trace that went once around the cloth and

1. closes the loop where the trace comes back nearest to its start (``close_loop``);
2. finds the corner edges on the closed contour with eq. 4 (θ_i in [30°, 150°], the highest
   within 50 px, §4.1) — or, on a contour without corners (the circle), ``fallback_nodes``
   nodes at equal arc lengths, as the paper approximated its circle by the segments
   P_1P_2 … P_4P_1′ between its regrasp points (§4.3);
3. builds the developed shape as the paper does (§3.4, §4.2): side lengths L_i = the
   distances between consecutive nodes along the contour, deflection angles at the nodes
   = θ_i of eq. 4 (measured from the local contour, which is why P_N misses P_1);
4. corrects it (eqs. 7–9) into the converged shape.

The first node is P_1 and the contour returns to it as P_N = P_1′. Everything is in the
trace's plane frame D (``tracing_law``), metres. ``shape_report`` adds the side lengths,
corner angles, gaps and E_H (eq. 11) against the actual outline.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from systems.contour.corners import CornerParams, Corners, curvature, detect_corners
from systems.contour.form import (
    DevelopedShape,
    DiscrepancyParams,
    FormCorrection,
    FormParams,
    correct_form,
    shape_discrepancy,
)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class AcquisitionParams:
    """Parameters of the form acquisition (§3.4, §4.1)."""

    corners: CornerParams = field(default_factory=CornerParams)  # eq. 4 and §4.1
    form: FormParams = field(default_factory=FormParams)  # eqs. 7–9
    # Ours: nodes on a contour with fewer than 3 corners (the paper's circle: P_1 … P_4).
    fallback_nodes: int = 4
    # Ours: the loop closes only after this fraction of the contour's length has been traced.
    min_loop_fraction: float = 0.6

    def __post_init__(self) -> None:
        if not isinstance(self.corners, CornerParams):
            raise ValueError("AcquisitionParams.corners must be a CornerParams")
        if not isinstance(self.form, FormParams):
            raise ValueError("AcquisitionParams.form must be a FormParams")
        if int(self.fallback_nodes) < 3:
            raise ValueError(f"AcquisitionParams.fallback_nodes must be ≥ 3, got "
                             f"{self.fallback_nodes}")
        if not (0.0 < self.min_loop_fraction < 1.0):
            raise ValueError(f"AcquisitionParams.min_loop_fraction must be in (0, 1), got "
                             f"{self.min_loop_fraction}")


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """The traced contour cut where it returns to its start (``points`` excludes the
    return point); ``residual_m`` is how far the return point is from the start."""

    points: NDArray[np.float64]
    end_index: int
    residual_m: float


def close_loop(points_m: NDArray, min_fraction: float = 0.6) -> ClosedLoop | str:
    """Where a trace that went around once comes back nearest to its first point (searched
    beyond ``min_fraction`` of its length), or a reason string when it never came back."""
    p = np.asarray(points_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points_m must be an (n, 2) array, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points_m contains NaN or inf")
    if len(p) < 16:
        return f"the trace has only {len(p)} points"
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    late = np.flatnonzero(s >= min_fraction * s[-1])
    d = np.hypot(*(p[late] - p[0]).T)
    j = int(late[np.argmin(d)])
    step = float(np.median(np.hypot(*np.diff(p, axis=0).T)))
    # Coming back means the nearest late point is much closer to the start than the
    # trace is long, and the trace did not simply end there (it went past, or stopped on it).
    if d.min() > 0.1 * s[-1]:
        return (f"the trace did not return to its start (nearest {1e3 * d.min():.1f} mm "
                f"away after {1e3 * s[-1]:.0f} mm)")
    return ClosedLoop(_frozen(p[:j].copy()), j, float(d.min()) if step > 0 else 0.0)


@dataclass(frozen=True, eq=False)
class ShapeAcquisition:
    """The developed shape of a closed trace and its correction, or why there is none."""

    ok: bool
    reason: str
    loop: NDArray[np.float64]  # the closed contour, rolled to start at P_1 (D, m)
    node_indices: NDArray[np.int64]  # nodes P_1 … P_{N−1} in ``loop`` (P_N = P_1′ = end)
    corners: Corners  # eq. 4 corners on the closed contour (indices into ``loop``)
    node_theta_rad: NDArray[np.float64]  # eq. 4 θ at each node
    raw: DevelopedShape  # L_i and eq. 4 θ_i: P_N ≠ P_1 in general
    corrected: FormCorrection  # eqs. 7–9
    loop_residual_m: float  # dead-reckoned distance between the trace's start and return
    side_curves: tuple[NDArray[np.float64], ...] = ()  # per side, in its chord frame

    def outline_raw(self) -> NDArray[np.float64]:
        """The developed shape before correction, closed by connecting P_N to P_1."""
        return developed_outline(self.raw, self.side_curves)

    def outline_corrected(self) -> NDArray[np.float64]:
        """The converged shape (eqs. 7–9)."""
        return developed_outline(self.corrected.shape, self.side_curves)

    @classmethod
    def failed(cls, reason: str) -> ShapeAcquisition:
        empty = DevelopedShape.empty(reason)
        return cls(False, reason, _frozen(np.zeros((0, 2))), _frozen(np.zeros(0, np.int64)),
                   Corners.none(reason), _frozen(np.zeros(0)), empty,
                   FormCorrection(empty, False, 0, _frozen(np.zeros(0)), reason), float("nan"))

    @property
    def corners_detected(self) -> int:
        return self.corners.count


def _spread_residual(path: NDArray[np.float64]) -> NDArray[np.float64]:
    """``path[:-1]`` shifted by −(path[-1] − path[0]) · s / s_total: it then closes."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    frac = s / s[-1] if s[-1] > 0 else np.zeros_like(s)
    return _frozen((path - frac[:, None] * (path[-1] - path[0]))[:-1].copy())


def acquire_shape(points_m: NDArray, params: AcquisitionParams | None = None
                  ) -> ShapeAcquisition:
    """The developed shape (§3.4) of a trace that went once around the cloth, and its
    converged shape (eqs. 7–9); see the module docstring for the steps."""
    params = AcquisitionParams() if params is None else params
    if not isinstance(params, AcquisitionParams):
        raise ValueError("params must be an AcquisitionParams")
    closed = close_loop(points_m, params.min_loop_fraction)
    if isinstance(closed, str):
        return ShapeAcquisition.failed(closed)
    # The return point misses the start by the dead-reckoning residual: for finding the
    # corners it is spread along the loop in proportion to arc length, so that the joint
    # makes no kink for eq. 4 to find.
    loop = _spread_residual(np.asarray(points_m, float)[: closed.end_index + 1])
    n = len(loop)
    cp = params.corners
    if n <= 2 * (cp.varsigma_px + cp.alpha_px) + 2:
        return ShapeAcquisition.failed(f"closed contour of {n} points is too short for ς = "
                                       f"{cp.varsigma_px}")
    corners = detect_corners(loop, cp, closed=True)
    theta = curvature(loop, cp.varsigma_px, cp.alpha_px, closed=True)
    from_corners = corners.count >= 3
    if from_corners:
        nodes = corners.indices.astype(np.int64)
    else:  # equal arc lengths from the contour's start
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(loop, axis=0).T))])
        targets = np.arange(params.fallback_nodes) * s[-1] / params.fallback_nodes
        nodes = np.searchsorted(s, targets).astype(np.int64)
    # Roll the traced path to start at the first node. Its steps are the trace's own (not
    # the spread loop's), so the return residual stays in the developed shape's gap.
    steps = np.diff(np.asarray(points_m, float)[: closed.end_index + 1], axis=0)
    steps = np.roll(steps, -int(nodes[0]), axis=0)
    rolled = np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)]) + loop[nodes[0]]
    node_r = np.mod(nodes - nodes[0], n)
    ends = np.concatenate([node_r, [n]])
    verts = rolled[ends]
    d = np.diff(verts, axis=0)
    L = np.hypot(d[:, 0], d[:, 1])
    if np.any(L == 0):
        return ShapeAcquisition.failed("two nodes coincide")
    if from_corners:  # eq. 4 θ_i at the corners (the paper's developed shape)
        node_theta = np.nan_to_num(theta[nodes], nan=0.0)
    else:  # eq. 4 with p_{i∓ς} the neighbouring nodes: the turn between the chords
        node_theta = DevelopedShape.from_vertices(verts, closed=False).deflection_rad.copy()
        node_theta = np.concatenate([[0.0], node_theta[1:]])
    q = np.concatenate([[-float(np.arctan2(d[0, 1], d[0, 0]))], node_theta[1:]])
    raw = DevelopedShape(L, q)
    corrected = correct_form(raw, params.form)
    # Each side's traced curve in its chord frame (s along P_i → P_{i+1}, n to its left).
    curves = []
    for i in range(len(L)):
        u = d[i] / L[i]
        rel = rolled[ends[i]:ends[i + 1] + 1] - verts[i]
        curves.append(_frozen(np.stack([rel @ u, rel @ np.array([-u[1], u[0]])], axis=1)))
    shifted = Corners(_frozen(np.mod(corners.indices - nodes[0], n).astype(np.int64)),
                      corners.theta_rad, corners.points, corners.reason)
    return ShapeAcquisition(True, "", _frozen(rolled[:-1].copy()), _frozen(node_r),
                            shifted, _frozen(node_theta), raw, corrected, closed.residual_m,
                            tuple(curves))


def developed_outline(shape: DevelopedShape, side_curves: tuple[NDArray, ...]
                      ) -> NDArray[np.float64]:
    """The outline of a developed shape with each side drawn as its traced curve, carried
    rigidly with its chord P_i P_{i+1} (Fig. 6: the connected local contour lines); the
    outline closes from P_N back to P_1."""
    if not shape.ok:
        raise ValueError(f"developed_outline: empty shape ({shape.reason})")
    if len(side_curves) != len(shape.side_lengths_m):
        raise ValueError(f"developed_outline: {len(side_curves)} side curves for "
                         f"{len(shape.side_lengths_m)} sides")
    v = shape.vertices_m()
    parts = []
    for i, c in enumerate(side_curves):
        d = v[i + 1] - v[i]
        u = d / np.linalg.norm(d)
        scale = np.linalg.norm(d) / max(float(c[-1, 0]), 1e-12)
        parts.append(v[i] + np.outer(c[:-1, 0] * scale, u)
                     + np.outer(c[:-1, 1], np.array([-u[1], u[0]])))
    parts.append(v[-1:])
    out = np.concatenate(parts)
    return out[:-1] if np.linalg.norm(out[-1] - out[0]) <= 1e-9 else out


def interior_angles_deg(polygon_m: NDArray) -> NDArray[np.float64]:
    """Interior angle (deg) at each vertex of a closed polygon traversed clockwise in D."""
    p = np.asarray(polygon_m, dtype=float)
    a, b = np.roll(p, 1, axis=0) - p, np.roll(p, -1, axis=0) - p
    ang = np.degrees(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1)))
    return np.mod(ang, 360.0)


# The paper's cut pieces (§4.2): outlines in their own plane, clockwise with y up.
def osawa_outline(shape: str, circle_points: int = 720) -> NDArray[np.float64]:
    """The actual outline of the paper's triangle (460 / 330 / 330 mm), rectangle
    (230 × 215 mm) or circle (Ø 180 mm), in metres, centred on the origin."""
    if shape == "triangle":
        h = np.sqrt(0.33**2 - 0.23**2)
        p = np.array([[-0.23, 0.0], [0.0, h], [0.23, 0.0]])
    elif shape == "rectangle":
        p = np.array([[0.0, 0.0], [0.0, 0.215], [0.23, 0.215], [0.23, 0.0]])
    elif shape == "circle":
        a = -np.linspace(0, 2 * np.pi, circle_points, endpoint=False)
        p = 0.09 * np.stack([np.cos(a), np.sin(a)], axis=1)
    else:
        raise ValueError(f"shape must be triangle, rectangle or circle, got {shape!r}")
    return p - 0.5 * (p.min(axis=0) + p.max(axis=0))


OSAWA_SIDES_M = {"triangle": (0.46, 0.33, 0.33), "rectangle": (0.23, 0.215, 0.23, 0.215)}


def true_side_lengths(shape: str, measured_m: NDArray) -> NDArray[np.float64]:
    """The actual side lengths in the order of ``measured_m`` (the cyclic order and
    direction that fit best); for the circle, the chords of the arcs the measured sides
    span (arc fractions from the measured lengths)."""
    m = np.asarray(measured_m, dtype=float)
    if shape == "circle":
        d = 0.18
        frac = m / m.sum()
        return d * np.sin(np.pi * frac)
    true = np.asarray(OSAWA_SIDES_M[shape]) if shape in OSAWA_SIDES_M else None
    if true is None:
        raise ValueError(f"no actual side lengths for shape {shape!r}")
    if len(true) != len(m):
        return true  # the wrong number of sides: report the actual ones as they are
    options = [np.roll(t, k) for t in (true, true[::-1]) for k in range(len(true))]
    return min(options, key=lambda t: float(np.abs(t - m).sum()))


@dataclass(frozen=True, eq=False)
class ShapeReport:
    """The figures of one acquired shape (ARCHITECTURE §10, contour-tracing)."""

    side_lengths_m: list[float]
    true_side_lengths_m: list[float]
    side_length_errors_m: list[float]
    # interior angles of the converged shape at P_1 … P_{N−1} (circle: at P_2 … P_{N−1})
    corner_angles_deg: list[float]
    corner_angles_raw_deg: list[float]  # 180° − eq. 4 θ at the nodes (P_1: not measured)
    gap_before_m: float
    gap_after_m: float
    iterations: int
    E_H_before: float
    E_H_after: float
    corners_detected: int

    def as_metrics(self) -> dict:
        r = lambda v: round(float(v), 6)  # noqa: E731
        return {
            "side_lengths_m": [r(v) for v in self.side_lengths_m],
            "true_side_lengths_m": [r(v) for v in self.true_side_lengths_m],
            "side_length_errors_m": [r(v) for v in self.side_length_errors_m],
            "corner_angles_deg": [round(v, 3) for v in self.corner_angles_deg],
            "corner_angles_raw_deg": [round(v, 3) for v in self.corner_angles_raw_deg],
            "gap_before_m": float(f"{self.gap_before_m:.6g}"),
            "gap_after_m": float(f"{self.gap_after_m:.6g}"),
            "correction_iterations": self.iterations,
            "E_H_before": round(self.E_H_before, 5),
            "E_H_after": round(self.E_H_after, 5),
            "corners_detected": self.corners_detected,
        }


def shape_report(acq: ShapeAcquisition, shape: str,
                 discrepancy: DiscrepancyParams | None = None) -> ShapeReport:
    """Side lengths, corner angles, gaps and E_H (eq. 11, best overlay with reflection)
    of an acquisition against the paper's piece ``shape``."""
    if not acq.ok:
        raise ValueError(f"shape_report: no shape was acquired ({acq.reason})")
    discrepancy = discrepancy or DiscrepancyParams(allow_reflection=True)
    actual = osawa_outline(shape)
    L = acq.raw.side_lengths_m
    true = true_side_lengths(shape, L)
    errors = (L - true).tolist() if len(true) == len(L) else []
    after = acq.corrected.shape
    angles = interior_angles_deg(after.polygon_m()) if after.ok else np.zeros(0)
    raw_angles = [float("nan")] + [180.0 - float(np.degrees(t)) for t in acq.node_theta_rad[1:]]
    if shape == "circle":  # no corner edges: the angles between the chords at the nodes
        angles = np.asarray([180.0 - float(np.degrees(t)) for t in
                             [0.0, *after.deflection_rad[1:]]])[1:]
    return ShapeReport(
        side_lengths_m=L.tolist(), true_side_lengths_m=true.tolist(),
        side_length_errors_m=errors, corner_angles_deg=angles.tolist(),
        corner_angles_raw_deg=raw_angles[1:],
        gap_before_m=acq.raw.gap_m, gap_after_m=after.gap_m,
        iterations=acq.corrected.iterations,
        E_H_before=shape_discrepancy(actual, acq.outline_raw(), discrepancy).E_H,
        E_H_after=shape_discrepancy(actual, acq.outline_corrected(), discrepancy).E_H,
        corners_detected=acq.corners_detected)

"""One tracing cycle with corners and regrasps: Osawa, Kanou & Yamada 2014, §2, §3.2–3.3, §4.1.

Per finger-camera image:

* **trace** — no corner edge between P_k and P_m: the tracing motions of eqs. 1–3
  (``tracing_law.tracing_command``) and the image's P_k → P_m chain is joined to the trace
  (p_m^{j−1} = p_k^j);
* **corner** — the local contour has a corner edge (eq. 4 with the §4.1 parameters
  ς = 50 px, α = 0, 30° ≤ θ_i ≤ 150°, the highest within 50 px): the chain is joined up to
  the corner only, and the hand makes the *regrasping motion* (§2, Fig. 4): it moves to the
  corner and turns by the corner's measured θ, so that in the next image the corner sits at
  the y_c axis' start (P_k's column, at the reference grip depth) and the next side runs
  along y_c. Tracing resumes from the corner: in that image P_k is the contour pixel nearest
  the corner's expected place (not the first arrival at the axis end, which on an acute
  corner lies on the side just traced);
* **stop** — the contour is lost (no cloth, cloth fills the view, ...): zero motion and the
  reason.

The hand's heading for the chain (``TraceState.headings_rad``) is the sum of the commanded
turns, so the measured θ of a regrasp enters the traced contour as the turn the hand made.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from systems.contour.contour_tracer import TraceState
from systems.contour.corners import CornerParams, detect_corners
from systems.contour.local_image import FingerCameraGeometry, LocalContour
from systems.contour.tracing_law import (
    TracingCommand,
    TracingParams,
    se2_body_velocity,
    tracing_command,
)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _rot(b: float) -> NDArray[np.float64]:
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class CycleParams:
    """Parameters of the corner test in each local image (§4.1) and the regrasp landing."""

    # §4.1: "ς = 50 pixel and α = 0 pixel, 30 ≤ θ_i ≤ 150 deg, … highest θ_i in 50 pixel"
    local_corners: CornerParams = field(
        default_factory=lambda: CornerParams(varsigma_px=50, alpha_px=0))
    # Ours: corners nearer than this to where tracing resumed are the previous corner.
    resume_clearance_px: int = 60

    def __post_init__(self) -> None:
        if not isinstance(self.local_corners, CornerParams):
            raise ValueError("CycleParams.local_corners must be a CornerParams")
        if int(self.resume_clearance_px) < 0:
            raise ValueError("CycleParams.resume_clearance_px must be ≥ 0")


@dataclass(frozen=True, eq=False)
class CycleDecision:
    """What one image makes the tracer do."""

    kind: Literal["trace", "corner", "stop"]
    reason: str
    contour: LocalContour
    command: TracingCommand  # the hand's motion over the cycle (Σ_c), or a stop
    start_index: int  # first contour pixel joined (P_k, or the resumed corner)
    end_index: int  # last joined (P_m, or the corner)
    corner_theta_rad: float  # eq. 4 θ at the corner (NaN unless kind == "corner")
    resume_px: NDArray[np.float64] | None  # where the last joined pixel lands in the next image

    @property
    def chain(self) -> NDArray[np.uint8]:
        """The Freeman codes this image adds to the trace."""
        return self.contour.chain[self.start_index:self.end_index]

    @property
    def corner_px(self) -> NDArray[np.int32] | None:
        return self.contour.points_px[self.end_index] if self.kind == "corner" else None


def rebase(contour: LocalContour, k: int, camera: FingerCameraGeometry) -> LocalContour:
    """``contour`` with P_k moved to pixel ``k`` (< m): P_k, the grip point on the Z_h axis
    and the chord's turn recomputed as ``extract_local_contour`` computes them."""
    pts, m = contour.points_px, contour.m_index
    if not 0 <= k < m:
        raise ValueError(f"rebase: k = {k} must lie before P_m (index {m})")
    hit = np.flatnonzero(pts[k:m + 1, 1] == camera.grip_axis_col)
    grip = k + int(hit[0]) if hit.size else None
    seg = camera.px_to_c(pts[k:m + 1])
    rel = seg - seg[0]
    length = float(np.hypot(*rel[-1]))
    turn = 0.0
    if length > 0 and len(seg) >= 5:
        u = rel[-1] / length
        turn = 2.0 * float(np.polyfit(rel @ u, rel @ np.array([u[1], -u[0]]), 2)[0]) * length
    grip_c = (camera.px_to_c(pts[grip]) if grip is not None
              else np.array([np.nan, camera.px_to_c(np.array([0, camera.grip_axis_col]))[1]]))
    return replace(contour, k_index=k, P_k_c=_frozen(camera.px_to_c(pts[k])),
                   grip_index=grip, grip_point_c=_frozen(grip_c),
                   grip_depth_m=(camera.grip_depth_of_row(float(pts[grip, 0]))
                                 if grip is not None else None),
                   chord_turn_rad=turn)


def metric_xy(points_px: NDArray, cam: FingerCameraGeometry) -> NDArray[np.float64]:
    """Contour pixels [row, col] → D-like (x right, y up) metres, for eq. 4 in metres."""
    p = np.asarray(points_px, float)
    return np.stack([p[:, 1] * cam.m_per_px_col, -p[:, 0] * cam.m_per_px_row], axis=1)


def _land_on_axis_start(cmd: TracingCommand, dy: float, tracing: TracingParams
                        ) -> TracingCommand:
    """``cmd`` with the landing point moved by ``dy`` along y_c (from a resumed P_k to the
    y_c axis' start), so that p_m^{j−1} = p_k^j holds in the next image."""
    if not cmd.ok:
        return cmd
    origin = cmd.r_c[:2] - _rot(cmd.turn_rad) @ np.array([0.0, dy])
    w, v = se2_body_velocity(cmd.turn_rad, origin, tracing.cycle_s)
    V_C = np.array([0.0, 0.0, w, v[1], -v[0], 0.0])
    return replace(cmd, r_c=_frozen(np.array([*origin, 0.0])), V_C=_frozen(V_C))


def extended(xy: NDArray[np.float64], n: int, fit: int = 20) -> NDArray[np.float64]:
    """``xy`` with ``n`` points appended that continue its last ``fit`` points' chord."""
    if len(xy) <= fit:
        return xy
    step = (xy[-1] - xy[-1 - fit]) / fit
    return np.vstack([xy, xy[-1] + np.outer(np.arange(1, n + 1), step)])


def plan_cycle(contour: LocalContour, camera: FingerCameraGeometry,
               tracing: TracingParams | None = None, params: CycleParams | None = None,
               resume_px: NDArray | None = None) -> CycleDecision:
    """The cycle of one local contour (module docstring). ``resume_px`` is where the previous
    image's last joined pixel (a corner after a regrasp) is expected in this image."""
    tracing = TracingParams() if tracing is None else tracing
    params = CycleParams() if params is None else params
    if not isinstance(contour, LocalContour):
        raise ValueError(f"contour must be a LocalContour, got {type(contour).__name__}")
    if not contour.ok:
        return CycleDecision("stop", f"lost contour: {contour.reason}", contour,
                             TracingCommand.stop(f"lost contour: {contour.reason}", tracing),
                             0, 0, float("nan"), None)
    pts = contour.points_px
    k, m = contour.k_index, contour.m_index
    if resume_px is not None:
        d = np.hypot(*(pts[: m + 1] - np.asarray(resume_px, float)).T)
        k = int(np.argmin(d))
        if k >= m:
            k = contour.k_index
    # Corner edges on the whole run (so that a corner just after P_k still has its ς pixels
    # before it), kept between the start of the joined part and P_m; a corner nearer than ς
    # to where the run leaves the view (the next side dives toward the fingertips) is still
    # measured: the run's last pixels are extended along their own direction.
    corners = detect_corners(extended(metric_xy(pts, camera),
                                       params.local_corners.varsigma_px),
                             params.local_corners)
    lo = k + (params.resume_clearance_px if resume_px is not None else 0)
    hit = [int(i) for i in corners.indices if lo <= i <= m and i < len(pts) - 2 and i > k]
    if not hit:
        if k == contour.k_index:
            cmd = tracing_command(contour, tracing)
        else:  # resumed before the axis start: P_m must still land on the axis start
            cmd = _land_on_axis_start(tracing_command(rebase(contour, k, camera), tracing),
                                      float(contour.P_k_c[1] - camera.px_to_c(pts[k])[1]),
                                      tracing)
        return CycleDecision("trace", "", contour, cmd, k, m, float("nan"), None)
    j = hit[0]
    theta = float(corners.theta_rad[list(corners.indices).index(j)])
    corner_c = camera.px_to_c(pts[j])
    land_c = camera.px_to_c(np.array([0.0, float(contour.P_k_px[1])]))
    land_c[0] = tracing.g_h_ref_m - camera.fingertip_offset_m
    origin = corner_c - _rot(theta) @ land_c
    w, v = se2_body_velocity(theta, origin, tracing.cycle_s)
    V_C = np.array([0.0, 0.0, w, v[1], -v[0], 0.0])  # Σ_c → C, as in tracing_law
    cmd = TracingCommand(ok=True, reason="regrasp at a corner edge",
                         r_c=_frozen(np.array([*origin, 0.0])), turn_rad=theta,
                         V_C=_frozen(V_C), grip_width_m=tracing.grip_width_m,
                         grip_depth_error_m=None, cycle_s=tracing.cycle_s)
    return CycleDecision("corner", "", contour, cmd, k, j, theta,
                         _frozen(camera.c_to_px(land_c)))


def advance(state: TraceState, decision: CycleDecision) -> TraceState:
    """The trace after ``decision``'s image: its chain joined at the current heading, the
    heading turned by the cycle's command (§3.3)."""
    lc = decision.contour
    if decision.kind == "stop":
        return TraceState(state.chain, state.headings_rad, state.heading_rad, state.start_px,
                          state.images + 1, state.images_lost + 1, lc)
    seg = decision.chain
    start = state.start_px if state.start_px is not None else _frozen(
        np.asarray(lc.points_px[decision.start_index], np.int64).copy())
    return TraceState(
        _frozen(np.concatenate([state.chain, seg]).astype(np.uint8)),
        _frozen(np.concatenate([state.headings_rad, np.full(len(seg), state.heading_rad)])),
        state.heading_rad + decision.command.turn_rad, start, state.images + 1,
        state.images_lost, lc)

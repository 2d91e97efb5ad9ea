"""A kinematic trace: the tracing hand follows each cycle's command exactly around a flat
cloth piece, its finger camera imaging the back-lit edge (``finger_view``). The contour
benchmark's stand-in for the station (no arm dynamics, no cloth deformation); the tracer's
side is exactly the station's: ``extract_local_contour`` → ``tracing_command`` (eqs. 1–3) →
``TraceState.advanced`` (chain joining, §3.3).

The cloth plane is described in Σ_c coordinates of the camera at its start pose turned back
to β = 0 (as in ``tracing_law``): w = (x, y) with the outline's D coordinates swapped,
(x, y) = (y_D, x_D), so that an outline given clockwise in D (y up) is traced clockwise.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from systems.contour.contour_tracer import TraceState
from systems.contour.finger_view import PinholeIntrinsics, render_flat_cloth
from systems.contour.local_image import (
    FingerCameraGeometry,
    LocalContour,
    LocalImageParams,
    extract_local_contour,
)
from systems.contour.tracing_cycle import CycleDecision, CycleParams, advance, plan_cycle
from systems.contour.tracing_law import TracingParams


def _rot(b: float) -> NDArray[np.float64]:
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, -s], [s, c]])


#: Ours: P_k and P_m 160 px in from the image's sides, so that motion 2 steps ~48 mm: on the
#: Ø 180 mm circle the contour then turns ~30° per step, what the posture law turns at most.
AXIS_MARGIN_PX = 160


def station_camera(grip_width_m: float = TracingParams().grip_width_m
                   ) -> tuple[FingerCameraGeometry, PinholeIntrinsics]:
    """The station's finger camera (97 × 47 mm at the 55 mm panel, fingertips 40.5 mm from
    the optical axis) as the tracer's geometry at the cloth plane — mid-gap, g_w / 2 in
    front of the panel, so its scale is the panel's times (WD − g_w/2) / WD (eq. 10's ρ) —
    and the pinhole intrinsics that render it."""
    panel = FingerCameraGeometry()
    wd = panel.working_distance_m - 0.5 * grip_width_m
    rho = wd / panel.working_distance_m
    geometry = FingerCameraGeometry.from_field_of_view(
        field_x_m=panel.field_x_m * rho, field_y_m=panel.field_y_m * rho,
        working_distance_m=wd, fingertip_offset_m=0.0405)
    return geometry, PinholeIntrinsics.paper()


@dataclass(frozen=True, eq=False)
class KinematicTrace:
    """The result of a kinematic trace."""

    state: TraceState
    points_m: NDArray[np.float64]  # the joined contour in D (``TraceState.points_m``)
    closed: bool  # the trace came back past its start
    reason: str  # why it stopped
    cycles: int
    camera_poses: NDArray[np.float64]  # (cycles + 1, 3) [o_x, o_y, β] in w
    local_image_times_s: NDArray[np.float64]  # extract_local_contour per image
    contours: tuple[LocalContour, ...]
    decisions: tuple[CycleDecision, ...]  # per image: trace / corner (regrasp) / stop

    @property
    def regrasps(self) -> int:
        return sum(d.kind == "corner" for d in self.decisions)


def start_pose(outline_D: NDArray, fraction: float, geometry: FingerCameraGeometry,
               tracing: TracingParams) -> NDArray[np.float64]:
    """[o_x, o_y, β] (w) of a camera on the outline's first side at ``fraction`` of its
    length, aligned with it and with the edge at the reference grip depth g_h^ref."""
    p = np.asarray(outline_D, float)[:, ::-1]  # D → w
    a, b = p[0], p[1]
    d = (b - a) / np.linalg.norm(b - a)
    beta = float(np.arctan2(-d[0], d[1]))  # y_c of the camera along the side
    e = a + fraction * (b - a)
    x_e = tracing.g_h_ref_m - geometry.fingertip_offset_m
    o = e - _rot(beta) @ np.array([x_e, 0.0])
    return np.array([*o, beta])


def trace_outline(outline_D: NDArray, *, local: LocalImageParams | None = None,
                  tracing: TracingParams | None = None,
                  intrinsics: PinholeIntrinsics | None = None, cycle: CycleParams | None = None,
                  start_fraction: float = 0.3,
                  max_cycles: int = 120, noise_gray: float = 4.0, seed: int = 0,
                  pose_noise_m: float = 0.0, turn_noise_rad: float = 0.0,
                  regrasp_turn_noise_rad: float = 0.0) -> KinematicTrace:
    """Traces the flat piece ``outline_D`` ((n, 2) m, clockwise in D) once around, from
    ``start_fraction`` along its first side, until the trace passes its start again, the
    contour is lost or ``max_cycles`` images were taken. ``pose_noise_m`` (per axis, m) and
    ``turn_noise_rad`` add random errors (σ) to each executed motion, unknown to the tracer;
    ``regrasp_turn_noise_rad`` to the turn of each regrasp."""
    tracing = TracingParams() if tracing is None else tracing
    if local is None:
        geometry, default_k = station_camera(tracing.grip_width_m)
        local = LocalImageParams(camera=geometry, axis_margin_px=AXIS_MARGIN_PX)
    else:
        default_k = PinholeIntrinsics.paper()
    k = intrinsics or default_k
    cam = local.camera
    wd = cam.working_distance_m
    rng = np.random.default_rng(seed)
    poly_w = np.asarray(outline_D, float)[:, ::-1]
    pose = start_pose(outline_D, start_fraction, cam, tracing)
    state = TraceState.initial()
    poses, times, contours = [pose.copy()], [], []
    decisions: list[CycleDecision] = []
    resume = None
    field = (cam.width_px - 1) * cam.m_per_px_col
    reason, closed = f"stopped after {max_cycles} images", False
    for _ in range(max_cycles):
        o, beta = pose[:2], pose[2]
        # Σ_c (x_c, y_c) of the cloth → camera frame C: (x_C, y_C, z_C) = (y_c, −x_c, wd).
        R = _rot(beta)
        M = np.array([[0.0, 1.0], [-1.0, 0.0]])
        X_CP = np.eye(4)
        X_CP[:2, :2] = M @ R.T
        X_CP[:2, 3] = -(M @ R.T @ o)
        X_CP[2, 3] = wd
        img = render_flat_cloth(poly_w, X_CP, k, rng, noise_gray)
        t0 = time.perf_counter()
        lc = extract_local_contour(img, local)
        times.append(time.perf_counter() - t0)
        contours.append(lc)
        decision = plan_cycle(lc, cam, tracing, cycle, resume)
        decisions.append(decision)
        state = advance(state, decision)
        if decision.kind == "stop":
            reason = decision.reason
            break
        resume = decision.resume_px
        cmd = decision.command
        move = cmd.r_c[:2] + (rng.normal(0.0, pose_noise_m, 2) if pose_noise_m else 0.0)
        turn = cmd.turn_rad + (rng.normal(0.0, turn_noise_rad) if turn_noise_rad else 0.0)
        if decision.kind == "corner" and regrasp_turn_noise_rad:
            turn += rng.normal(0.0, regrasp_turn_noise_rad)
        pose = np.array([*(o + R @ move), beta + turn])
        poses.append(pose.copy())
        pts = state.points_m(local)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        if s[-1] > 3 * field:
            seg = len(decision.chain)
            last = pts[-seg - 1:]
            d = np.hypot(*(last - pts[0]).T)
            j = int(np.argmin(d))
            if d[j] < 0.25 * field and j < len(last) - 1:
                reason, closed = "passed the start again: the contour is closed", True
                break
    return KinematicTrace(state, state.points_m(local), closed, reason, state.images,
                          np.array(poses), np.array(times), tuple(contours), tuple(decisions))

"""``DualArmContourTracer``: the two-arm contour tracing of Osawa, Kanou & Yamada 2014 (§2,
§3.2–3.4, Fig. 1 and Fig. 4) as a Drake system: a task state machine in abstract state with
a periodic unrestricted update, over the pure functions of ``tracing_cycle`` (eqs. 1–4),
``acquisition`` (eqs. 5–9) and ``pose_ik``.

Sequence (one update per tracing cycle ``TracingParams.cycle_s``):

* **present** — the hanging hand brings the cloth, held by a corner P_1, to the presentation
  pose; the tracing hand goes to the *start view*: its finger camera square to the cloth
  plane (the hanging hand's pad plane), mid-gap, with the held corner in the upper left of
  the image (the paper's initial condition: the tracing hand pinches at P_1, beside the
  hanging hand).
* **trace** — per image: the local contour (§3.3), the tracing motions (eqs. 1–3) and the
  chain joined across images (p_m^{j−1} = p_k^j). The finger camera's commanded pose is
  moved by the cycle's planar motion and reached through full-pose inverse kinematics of
  the tracing arm (a few waypoints per cycle, joint positions interpolated between them).
  When the camera would go below ``floor_clearance_m`` the hanging hand lifts the cloth by
  ``lift_m`` and the tracing hand rises with it (§2), up to the hanging hand's range.
* **regrasp** — at a corner edge (eq. 4, §4.1), or on a contour without corners after the
  hand has turned ``regrasp_turn_deg`` since the last regrasp (the paper's circle), the
  cloth is handed over (Fig. 4) and hangs from that point: the ``regrasp_count`` /
  ``regrasp_point_W`` outputs tell the hand-over to the world, the tracing hand returns to
  the start view and tracing resumes from the regrasp point. The new view's heading is
  joined to the trace through the corner's θ measured in the local image (eq. 4), as the
  paper joins its sides — which is why P_N misses P_1 before correction.
* **done** — the trace is back at its start: the developed shape (L_i, eq. 4 θ_i) and its
  correction (eqs. 7–9) are computed; **stopped** — lost contour or no IK solution, with
  the reason.

Not modelled (simplifications the diagram states): the hand-over motions of Fig. 4 (the
hanging arm does not travel to the corner; the world re-hangs the cloth there), the wrist
force sensor (the station has none in this scenario).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State
from pydrake.systems.sensors import ImageRgba8U

from systems.contour.acquisition import AcquisitionParams, ShapeAcquisition, acquire_shape
from systems.contour.contour_tracer import TraceState
from systems.contour.corners import CornerParams, curvature
from systems.contour.finger_view import PinholeIntrinsics
from systems.contour.local_image import LocalImageParams, extract_local_contour
from systems.contour.pose_ik import solve_pose_ik
from systems.contour.tracing_cycle import (
    CycleDecision,
    CycleParams,
    advance,
    extended,
    metric_xy,
    plan_cycle,
)
from systems.contour.tracing_law import TracingParams

MODES = ("present", "trace", "regrasp", "done", "stopped")


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class TaskParams:
    """The task's geometry and timing (all ours: the paper gives no figures)."""

    hold_position_W: tuple[float, float, float] = (0.30, -0.05, 0.90)  # presented corner
    hold_normal_W: tuple[float, float, float] = (0.0, -1.0, 0.0)  # pad normal y_G (= z_C)
    present_s: float = 4.0  # time for both hands to reach the presentation / start view
    regrasp_s: float = 2.0  # time for the tracing hand to return to the start view
    move_fraction: float = 0.7  # of each cycle the hand moves; then it settles for the image
    waypoints_per_cycle: int = 4  # IK waypoints along each cycle's camera motion
    start_corner_px: tuple[float, float] = (70.0, 110.0)  # [row, col] of P_1 in the start view
    floor_clearance_m: float = 0.45  # §2: lift the cloth before the hand goes below this
    lift_m: float = 0.08  # §2: one lift of the hanging hand
    hold_max_height_m: float = 0.92  # §2: H, the top of the hanging hand's range (its reach)
    regrasp_turn_deg: float = 80.0  # regrasp a corner-less contour after this much turning
    closure_tolerance_m: float = 0.02  # the trace is back at its start within this
    join_varsigma_px: int = 150  # ς of eq. 4 at a regrasp point in the resumed view
    max_cycles: int = 90

    def __post_init__(self) -> None:
        for name in ("present_s", "regrasp_s", "lift_m", "closure_tolerance_m"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"TaskParams.{name} must be positive, got {v}")
        if not 0 < self.move_fraction <= 1:
            raise ValueError(f"TaskParams.move_fraction must be in (0, 1], got "
                             f"{self.move_fraction}")
        if int(self.waypoints_per_cycle) < 1 or int(self.max_cycles) < 1:
            raise ValueError("TaskParams.waypoints_per_cycle and max_cycles must be ≥ 1")
        n = np.asarray(self.hold_normal_W, float)
        if n.shape != (3,) or abs(np.linalg.norm(n) - 1) > 1e-6 or abs(n[2]) > 1e-6:
            raise ValueError(f"TaskParams.hold_normal_W must be a horizontal unit vector, got "
                             f"{self.hold_normal_W}")

    def X_WH(self, position_W: NDArray | None = None) -> RigidTransform:
        """The hanging hand's pinch frame G at the presentation: +z (toward the palm) up,
        +y the pad normal ``hold_normal_W``; the cloth hangs in its x–z plane."""
        y = np.asarray(self.hold_normal_W, float)
        z = np.array([0.0, 0.0, 1.0])
        p = self.hold_position_W if position_W is None else position_W
        return RigidTransform(RotationMatrix(np.column_stack([np.cross(y, z), y, z])),
                              np.asarray(p, float))


@dataclass(frozen=True, eq=False)
class RegraspEvent:
    """One regrasp (Fig. 4): where and why."""

    time_s: float
    image: int
    kind: str  # "corner" (eq. 4) or "turn" (a corner-less contour)
    theta_deg: float  # eq. 4 θ at the regrasp point in the local image
    point_D_m: tuple[float, float]  # on the traced contour (frame D)
    point_W_m: tuple[float, float, float]
    trace_index: int  # of the regrasp point in the traced contour


@dataclass(frozen=True, eq=False)
class TaskState:
    """The state machine's abstract state."""

    mode: str
    reason: str
    mode_until_s: float
    knot_times: NDArray[np.float64]
    tracing_knots: NDArray[np.float64]  # (K, 6)
    hanging_knots: NDArray[np.float64]  # (K, 6)
    X_WC_cmd: NDArray[np.float64]  # commanded finger camera pose at the end of the move
    hold_W: NDArray[np.float64]  # commanded hanging pinch position
    trace: TraceState
    resume_px: NDArray[np.float64] | None
    pending_in_D: NDArray[np.float64] | None  # the incoming side's last points (D) at a regrasp
    turn_since_regrasp_rad: float
    events: tuple[RegraspEvent, ...]
    lifts: int
    cycles: int
    local_times_s: tuple[float, ...]
    acquisition: ShapeAcquisition | None

    @classmethod
    def initial(cls) -> TaskState:
        z = np.zeros((1, 6))
        return cls("present", "", 0.0, np.zeros(1), z, z, np.eye(4), np.zeros(3),
                   TraceState.initial(), None, None, 0.0, (), 0, 0, (), None)


class DualArmContourTracer(LeafSystem):
    """The contour-tracing task of Osawa et al. 2014 with two arms (module docstring).

    .. pydrake_system::

        name: DualArmContourTracer
        input_ports:
        - finger_image
        - tracing_arm.state
        - hanging_arm.state
        output_ports:
        - tracing_arm.position
        - tracing_gripper.position
        - hanging_arm.position
        - hanging_gripper.position
        - regrasp_count
        - regrasp_point_W
        - regrasp_events
        - trace
        - developed_shape_raw
        - developed_shape_corrected
        - status

    ``*.state`` are the arms' [q; v] (``{arm}.state_estimated``); ``*.position`` their joint
    position commands; ``tracing_gripper.position`` the grip width g_w (eq. 3, m);
    ``regrasp_count`` (1) and ``regrasp_point_W`` (3, m) the latest hand-over; the abstract
    outputs: ``regrasp_events`` (tuple of ``RegraspEvent``), ``trace`` (``TraceState``),
    ``developed_shape_raw`` / ``_corrected`` (``DevelopedShape``), ``status`` (``TaskState``).
    """

    def __init__(self, plant: MultibodyPlant, *, tracing_arm: str = "tracing_arm",
                 hanging_arm: str = "hanging_arm",
                 camera_frame: tuple[str, str] = ("tracing_gripper", "finger_camera"),
                 hold_frame: tuple[str, str] = ("hanging_gripper", "pinch"),
                 local: LocalImageParams | None = None, tracing: TracingParams | None = None,
                 cycle: CycleParams | None = None, acquisition: AcquisitionParams | None = None,
                 task: TaskParams | None = None, intrinsics: PinholeIntrinsics | None = None,
                 hanging_grip_width_m: float = 0.0) -> None:
        super().__init__()
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._ta = plant.GetModelInstanceByName(tracing_arm)
        self._ha = plant.GetModelInstanceByName(hanging_arm)
        self._cam = plant.GetFrameByName(camera_frame[1],
                                         plant.GetModelInstanceByName(camera_frame[0]))
        self._hold = plant.GetFrameByName(hold_frame[1],
                                          plant.GetModelInstanceByName(hold_frame[0]))
        self._local = local or LocalImageParams()
        self._tracing = tracing or TracingParams()
        self._cycle = cycle or CycleParams()
        self._acq = acquisition or AcquisitionParams()
        self._task = task or TaskParams()
        self._k = intrinsics or PinholeIntrinsics.paper()
        self._hang_width = float(hanging_grip_width_m)
        for name, value, kind in (("local", self._local, LocalImageParams),
                                  ("tracing", self._tracing, TracingParams),
                                  ("cycle", self._cycle, CycleParams),
                                  ("acquisition", self._acq, AcquisitionParams),
                                  ("task", self._task, TaskParams),
                                  ("intrinsics", self._k, PinholeIntrinsics)):
            if not isinstance(value, kind):
                raise ValueError(f"DualArmContourTracer: {name} must be a {kind.__name__}")
        cam = self._local.camera
        nt, nh = plant.num_positions(self._ta), plant.num_positions(self._ha)
        self._image = self.DeclareAbstractInputPort(
            "finger_image", AbstractValue.Make(ImageRgba8U(cam.width_px, cam.height_px)))
        self._ta_state = self.DeclareVectorInputPort("tracing_arm.state", 2 * nt)
        self._ha_state = self.DeclareVectorInputPort("hanging_arm.state", 2 * nh)
        self._s = self.DeclareAbstractState(AbstractValue.Make(TaskState.initial()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._tracing.cycle_s, 0.0, self._update)
        state = {self.abstract_state_ticket(self._s)}
        timed = state | {self.time_ticket(), self._ta_state.ticket(), self._ha_state.ticket()}
        self.DeclareVectorOutputPort("tracing_arm.position", nt, self._calc_tracing_q,
                                     prerequisites_of_calc=timed)
        self.DeclareVectorOutputPort("tracing_gripper.position", 1,
                                     lambda c, o: o.SetFromVector([self._tracing.grip_width_m]),
                                     prerequisites_of_calc={self.nothing_ticket()})
        self.DeclareVectorOutputPort("hanging_arm.position", nh, self._calc_hanging_q,
                                     prerequisites_of_calc=timed)
        self.DeclareVectorOutputPort("hanging_gripper.position", 1,
                                     lambda c, o: o.SetFromVector([self._hang_width]),
                                     prerequisites_of_calc={self.nothing_ticket()})
        self.DeclareVectorOutputPort("regrasp_count", 1, self._calc_regrasp_count,
                                     prerequisites_of_calc=state)
        self.DeclareVectorOutputPort("regrasp_point_W", 3, self._calc_regrasp_point,
                                     prerequisites_of_calc=state)
        for name, calc in (("regrasp_events", lambda s: s.events),
                           ("trace", lambda s: s.trace),
                           ("developed_shape_raw", self._raw),
                           ("developed_shape_corrected", self._corrected),
                           ("status", lambda s: s)):
            self.DeclareAbstractOutputPort(
                name, lambda c=calc: AbstractValue.Make(c(TaskState.initial())),
                lambda ctx, out, c=calc: out.set_value(c(self._get(ctx))),
                prerequisites_of_calc=state)

    # -- accessors -------------------------------------------------------------------------
    @property
    def task_params(self) -> TaskParams:
        return self._task

    @property
    def local_params(self) -> LocalImageParams:
        return self._local

    def _get(self, context: Context) -> TaskState:
        return context.get_abstract_state(self._s).get_value()

    @staticmethod
    def _raw(s: TaskState):
        from systems.contour.form import DevelopedShape
        return s.acquisition.raw if s.acquisition is not None else DevelopedShape.empty(
            "no shape acquired yet")

    @staticmethod
    def _corrected(s: TaskState):
        from systems.contour.form import DevelopedShape
        if s.acquisition is None:
            return DevelopedShape.empty("no shape acquired yet")
        return s.acquisition.corrected.shape

    def _interp(self, s: TaskState, knots: NDArray, t: float) -> NDArray:
        if len(s.knot_times) == 1:
            return knots[0]
        return np.array([np.interp(t, s.knot_times, knots[:, j])
                         for j in range(knots.shape[1])])

    def _calc_tracing_q(self, context: Context, output: BasicVector) -> None:
        s = self._get(context)
        if s.cycles == 0 and s.mode == "present" and len(s.knot_times) == 1:
            q = self._ta_state.Eval(context)[: self._plant.num_positions(self._ta)]
        else:
            q = self._interp(s, s.tracing_knots, context.get_time())
        output.SetFromVector(q)

    def _calc_hanging_q(self, context: Context, output: BasicVector) -> None:
        s = self._get(context)
        if s.cycles == 0 and s.mode == "present" and len(s.knot_times) == 1:
            q = self._ha_state.Eval(context)[: self._plant.num_positions(self._ha)]
        else:
            q = self._interp(s, s.hanging_knots, context.get_time())
        output.SetFromVector(q)

    def _calc_regrasp_count(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([float(len(self._get(context).events))])

    def _calc_regrasp_point(self, context: Context, output: BasicVector) -> None:
        ev = self._get(context).events
        output.SetFromVector(ev[-1].point_W_m if ev else np.full(3, np.nan))

    # -- geometry ----------------------------------------------------------------------------
    def start_view(self, hold_W: NDArray) -> RigidTransform:
        """X_WC of the start view: camera square to the cloth plane at the grip's mid-plane,
        +x_C along x_G (image right), +y_C down, the held point at ``start_corner_px``."""
        X_WH = self._task.X_WH(hold_W)
        R = X_WH.rotation().matrix()
        R_WC = np.column_stack([R[:, 0], -R[:, 2], R[:, 1]])
        Z = self._local.camera.working_distance_m
        row, col = self._task.start_corner_px
        p_C = np.array([(col - self._k.cx) / self._k.fx * Z, (row - self._k.cy) / self._k.fy * Z,
                        Z])
        return RigidTransform(RotationMatrix(R_WC), np.asarray(hold_W, float) - R_WC @ p_C)

    def _point_W(self, X_WC: NDArray, px: NDArray) -> NDArray:
        Z = self._local.camera.working_distance_m
        p_C = np.array([(px[1] - self._k.cx) / self._k.fx * Z,
                        (px[0] - self._k.cy) / self._k.fy * Z, Z])
        return X_WC[:3, :3] @ p_C + X_WC[:3, 3]

    def _ik(self, arm, frame, X: RigidTransform, seed: NDArray, restarts: int = 0):
        return solve_pose_ik(self._plant, self._ctx, arm, frame, X, seed, restarts=restarts)

    # -- the state machine ------------------------------------------------------------------
    def _update(self, context: Context, state: State) -> None:
        s = self._get(context)
        t = context.get_time()
        if s.mode in ("done", "stopped") or t < s.mode_until_s - 1e-9:
            return
        if s.mode == "present" and len(s.knot_times) == 1:
            new = self._present(context, s, t)
        elif s.mode in ("present", "regrasp"):
            new = self._resume(context, s, t)
        else:
            new = self._trace_cycle(context, s, t)
        state.get_mutable_abstract_state(self._s).set_value(new)

    def _stop(self, s: TaskState, reason: str) -> TaskState:
        q_t, q_h = s.tracing_knots[-1:], s.hanging_knots[-1:]
        return replace(s, mode="stopped", reason=reason, knot_times=np.zeros(1),
                       tracing_knots=q_t, hanging_knots=q_h)

    def _present(self, context: Context, s: TaskState, t: float) -> TaskState:
        nt, nh = self._plant.num_positions(self._ta), self._plant.num_positions(self._ha)
        q_t0 = self._ta_state.Eval(context)[:nt].copy()
        q_h0 = self._ha_state.Eval(context)[:nh].copy()
        self._plant.SetPositions(self._ctx, self._ta, q_t0)
        self._plant.SetPositions(self._ctx, self._ha, q_h0)
        s = replace(s, tracing_knots=q_t0[None], hanging_knots=q_h0[None])
        hold = np.asarray(self._task.hold_position_W, float)
        hang = self._ik(self._ha, self._hold, self._task.X_WH(hold), q_h0, restarts=30)
        if not hang.success:
            return self._stop(s, f"IK: the hanging hand cannot present the cloth at {hold}: "
                                 f"{hang.reason}")
        self._plant.SetPositions(self._ctx, self._ha, hang.q)
        X_WC = self.start_view(hold)
        trace = self._ik(self._ta, self._cam, X_WC, q_t0, restarts=40)
        if not trace.success:
            return self._stop(s, f"IK: the tracing hand cannot reach the start view: "
                                 f"{trace.reason}")
        T = self._task.present_s
        times = np.array([t, t + T])
        return replace(s, mode="present", reason="", mode_until_s=t + T + 0.5,
                       knot_times=times, tracing_knots=np.stack([q_t0, trace.q]),
                       hanging_knots=np.stack([q_h0, hang.q]), X_WC_cmd=X_WC.GetAsMatrix4(),
                       hold_W=hold, resume_px=np.asarray(self._task.start_corner_px, float))

    def _resume(self, context: Context, s: TaskState, t: float) -> TaskState:
        """After presenting or a regrasp: tracing resumes from the held point."""
        return self._trace_cycle(context, replace(s, mode="trace"), t)

    def _trace_cycle(self, context: Context, s: TaskState, t: float) -> TaskState:
        image = self._image.Eval(context)
        t0 = time.perf_counter()
        lc = extract_local_contour(image.data, self._local)
        dt = time.perf_counter() - t0
        decision = plan_cycle(lc, self._local.camera, self._tracing, self._cycle, s.resume_px)
        s = replace(s, cycles=s.cycles + 1, local_times_s=(*s.local_times_s, dt))
        trace = s.trace
        if decision.kind != "stop" and s.pending_in_D is not None:
            trace = replace(trace, heading_rad=self._joined_heading(decision, s.pending_in_D))
        elif decision.kind != "stop" and s.trace.start_px is None:
            trace = replace(trace, heading_rad=0.0)
        trace = advance(trace, decision)
        s = replace(s, trace=trace, resume_px=None, pending_in_D=None)
        if decision.kind == "stop":
            return self._stop(s, decision.reason)
        pts = trace.points_m(self._local)
        if self._closed(pts, len(decision.chain), decision.kind == "corner"):
            acq = acquire_shape(pts, self._acq)
            return replace(self._stop(s, "the trace is back at its start"), mode="done",
                           acquisition=acq)
        if s.cycles >= self._task.max_cycles:
            return self._stop(s, f"no closed contour after {s.cycles} images")
        turned = s.turn_since_regrasp_rad + abs(decision.command.turn_rad)
        if decision.kind == "corner" or turned >= np.radians(self._task.regrasp_turn_deg):
            return self._regrasp(s, decision, pts, t)
        return self._move(replace(s, turn_since_regrasp_rad=turned), decision, t)

    def _joined_heading(self, decision: CycleDecision, in_D: NDArray) -> float:
        """The heading H of the first image after a regrasp. Eq. 4's θ at the regrasp point,
        measured in this view where both sides are visible (ς up to ``join_varsigma_px``),
        turns the trace's incoming direction into the outgoing one; with θ from this image
        that is R(−H) d_in,img = d_in,D: the incoming side's chord (the last n pixels before
        the regrasp point) has the same direction in both."""
        pts = decision.contour.points_px
        cam = self._local.camera
        k = decision.start_index
        n = int(min(self._task.join_varsigma_px, k, len(in_D) - 1))
        if n < 10:  # the incoming side is not in view: fall back on the outgoing chord
            i1 = min(k + 2 * self._cycle.local_corners.varsigma_px, len(pts) - 1)
            d = pts[i1] - pts[k]
            d_img = np.array([d[1] * cam.m_per_px_col, -d[0] * cam.m_per_px_row])
            return float(np.arctan2(d_img[1], d_img[0]) - np.arctan2(in_D[-1, 1], in_D[-1, 0]))
        d = pts[k] - pts[k - n]
        d_img = np.array([d[1] * cam.m_per_px_col, -d[0] * cam.m_per_px_row])
        d_D = in_D[-1] - in_D[-1 - n]
        return float(np.arctan2(d_img[1], d_img[0]) - np.arctan2(d_D[1], d_D[0]))

    def _closed(self, pts: NDArray, last_seg: int, at_corner: bool) -> bool:
        """Back at the start: the latest image's part of the trace passes the start point
        (its nearest point is not its end), or ends on it at a corner (P_1′)."""
        cam = self._local.camera
        field_m = (cam.width_px - 1) * cam.m_per_px_col
        s = np.sum(np.hypot(*np.diff(pts, axis=0).T)) if len(pts) > 1 else 0.0
        if s < 3 * field_m or last_seg < 1:
            return False
        last = pts[-last_seg - 1:]
        d = np.hypot(*(last - pts[0]).T)
        j = int(np.argmin(d))
        return bool(d[j] < self._task.closure_tolerance_m
                    and (at_corner or j < len(last) - 3))

    def _regrasp(self, s: TaskState, decision: CycleDecision, pts: NDArray, t: float
                 ) -> TaskState:
        """Fig. 4: the cloth is handed over at the last joined point; the tracing hand
        returns to the start view and tracing resumes from there."""
        lc = decision.contour
        end = decision.end_index
        theta = decision.corner_theta_rad
        if not np.isfinite(theta):  # a corner-less regrasp point: eq. 4 there
            xy = extended(metric_xy(lc.points_px, self._local.camera),
                           self._cycle.local_corners.varsigma_px)
            th = curvature(xy, self._cycle.local_corners.varsigma_px)
            theta = float(np.nan_to_num(th[end], nan=0.0))
        since = len(pts) - 1 - (s.events[-1].trace_index if s.events else 0)
        in_D = pts[-1 - min(since, self._task.join_varsigma_px):]
        point_W = self._point_W(s.X_WC_cmd, lc.points_px[end].astype(float))
        event = RegraspEvent(t, s.trace.images, decision.kind if decision.kind == "corner"
                             else "turn", float(np.degrees(theta)),
                             (float(pts[-1, 0]), float(pts[-1, 1])),
                             tuple(float(v) for v in point_W), len(pts) - 1)
        X_WC = self.start_view(s.hold_W)
        q_now = s.tracing_knots[-1]
        res = self._ik(self._ta, self._cam, X_WC, q_now, restarts=20)
        s = replace(s, events=(*s.events, event), turn_since_regrasp_rad=0.0)
        if not res.success:
            return self._stop(s, f"IK: the tracing hand cannot return to the start view: "
                                 f"{res.reason}")
        T = self._task.regrasp_s
        return replace(s, mode="regrasp", mode_until_s=t + T + 0.5,
                       knot_times=np.array([t, t + T]),
                       tracing_knots=np.stack([q_now, res.q]),
                       hanging_knots=np.stack([s.hanging_knots[-1]] * 2),
                       X_WC_cmd=X_WC.GetAsMatrix4(),
                       resume_px=np.asarray(self._task.start_corner_px, float),
                       pending_in_D=_frozen(in_D.copy()))

    def _move(self, s: TaskState, decision: CycleDecision, t: float) -> TaskState:
        """The cycle's planar camera motion (Σ_c: origin r_c, turn β about z_c), reached
        through IK waypoints; lifts the cloth first when the hand would go too low (§2)."""
        cmd = decision.command
        o, beta = cmd.r_c[:2], cmd.turn_rad
        T = RigidTransform(RotationMatrix.MakeZRotation(beta), [o[1], -o[0], 0.0])
        X0 = RigidTransform(s.X_WC_cmd)
        X1 = X0 @ T
        hold = s.hold_W
        q_h = s.hanging_knots[-1]
        lifts = s.lifts
        if X1.translation()[2] < self._task.floor_clearance_m:
            lift = min(self._task.lift_m, self._task.hold_max_height_m - hold[2])
            if lift <= 1e-6:
                return self._stop(s, "the cloth reaches the floor and the hanging hand is at "
                                     "the top of its range H (§2)")
            hold = hold + np.array([0.0, 0.0, lift])
            self._plant.SetPositions(self._ctx, self._ha, q_h)
            res = self._ik(self._ha, self._hold, self._task.X_WH(hold), q_h, restarts=20)
            if not res.success:
                return self._stop(s, f"IK: the hanging hand cannot lift the cloth: "
                                     f"{res.reason}")
            q_h = res.q
            X0 = RigidTransform(X0.rotation(), X0.translation() + np.array([0.0, 0.0, lift]))
            X1 = RigidTransform(X1.rotation(), X1.translation() + np.array([0.0, 0.0, lift]))
            lifts += 1
        self._plant.SetPositions(self._ctx, self._ha, q_h)
        n = self._task.waypoints_per_cycle
        q = s.tracing_knots[-1]
        knots = [q]
        R0 = X0.rotation()
        for i in range(1, n + 1):
            a = i / n
            R = R0.ToQuaternion().slerp(a, X1.rotation().ToQuaternion())
            X = RigidTransform(RotationMatrix(R),
                               (1 - a) * X0.translation() + a * X1.translation())
            res = self._ik(self._ta, self._cam, X, knots[-1], restarts=0 if i < n else 5)
            if not res.success:
                res = self._ik(self._ta, self._cam, X, knots[-1], restarts=10)
            if not res.success:
                return self._stop(s, f"IK: the tracing hand cannot follow the contour "
                                     f"(waypoint {i}/{n}): {res.reason}")
            knots.append(res.q)
        move = self._task.move_fraction * self._tracing.cycle_s
        times = t + move * np.linspace(0.0, 1.0, n + 1)
        hang = np.stack([s.hanging_knots[-1]] + [q_h] * n)
        return replace(s, knot_times=times, tracing_knots=np.stack(knots),
                       hanging_knots=hang, X_WC_cmd=X1.GetAsMatrix4(), hold_W=hold,
                       lifts=lifts, mode_until_s=t)


def default_acquisition(varsigma_px: int) -> AcquisitionParams:
    """The form acquisition with ς = ``varsigma_px`` (eq. 4) on the traced contour."""
    return AcquisitionParams(corners=CornerParams(varsigma_px=int(varsigma_px)))


__all__ = ["MODES", "DualArmContourTracer", "RegraspEvent", "TaskParams", "TaskState",
           "default_acquisition"]

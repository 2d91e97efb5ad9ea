"""``HybridForceController``: the path-following hybrid force control of Estévez et al.
§4.2 (eq. 9) as a Drake system driving an arm's joint-position command.

The control law itself is the pure ``force_control.force_control_step`` (approach above
w⁽⁰⁾ → lower until F_z passes F_dz → follow the waypoints with eq. 9 → ascend; faults stop
and lift). This system adds what a robot needs around it:

* **F_z from the wrist F/T sensor** (``force_control.iron_force_z``): the sensor reading
  rotated to the world, less the tool's weight (tared as the mean reading in free air
  while approaching), along the board normal;
* **joint space** (§4.2): *velocity mode* q̇_cmd = J_A⁺(q) c (damped pseudo-inverse, joint
  velocity limits; ``diff_ik``), integrated into the joint-position command the station's
  ``arm.position`` port takes; *position mode* Δq_cmd by inverse kinematics of the
  Cartesian increment Δx_d = c · Δt (Drake's ``InverseKinematics`` through
  ``systems.planning.tool_ik.solve_tool_ik``, seeded at the current command). The angular
  part holds the soleplate level (its yaw kept);
* **a sensor filter**: the F/T force, rotated to the world, passes a first-order low-pass
  (``force_filter_hz``, sampled every ``filter_period_s``, as the DSP filter of a JR3-type
  sensor): point contact of the rigid soleplate on the rigid board chatters at the
  simulator's step rate (± 10 N at ~50 Hz and above), which eq. 9 cannot and need not follow;
* **steering point**: x⁽τ⁾, y⁽τ⁾ of eq. 9 (and the waypoint tolerance) take, along the
  current path segment, the *commanded* soleplate position, and across it (and along the
  normal) the measured one. Against a position-controlled arm of stiffness k ≈ 550 N/m
  the friction μ N ≈ 18 N makes the measured iron stick and slip along the path by 2–3 cm;
  steering by it alone makes a limit cycle around each waypoint (measured: 30 s for a 3 cm
  path), while steering by the command alone leaves the arm's sideways deflection under
  the 60 N press (≈ 1.3 cm) uncorrected. The ``path_error_m`` telemetry is measured;
* **un-winding**: pressing with a position-controlled arm drives the command below the
  board (F ≈ k_arm · depth); on leaving contact (ASCEND, STOPPED) the command is reset to
  the measured joint positions, so that the iron lifts at once;
* **parking**: before the first stroke and after each one the iron moves to
  ``park_p_W`` (out of the overhead camera's view of the board), then the status says
  ``finished``.

Sequencing lives in abstract state updated by a periodic unrestricted update (period Δt
of eq. 9); the outputs only read the state.

Eq. 9 on a position-controlled arm: c_z integrates into the command, and the force obeys
F_z ≈ k (z_cmd − z_board), so c_z ← c_z + K_f (F_dz − F_z) is a double integrator of the
force error (an undamped oscillator). A leak λ < 1 (``force_leak``: c_z ← λ c_z + K_f (F_dz −
F_z), documented in ``force_control``) makes it a damped second-order loop with no
steady-state error on a level board; the defaults (λ = 0.9, K_f = 4.5·10⁻⁴ m/s/N at 100 Hz)
are critically damped for k ≈ 550 N/m, the station arm's stiffness at the board.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable, ModelInstanceIndex
from pydrake.systems.framework import BasicVector, LeafSystem

from systems.ironing.diff_ik import (
    damped_pseudoinverse_velocities,
    distance_to_path,
    level_rotation,
    rotation_error,
)
from systems.ironing.force_control import (
    ForceControlParams,
    ForceControlState,
    ForceMeasurement,
    Phase,
    force_control_step,
    iron_force_z,
)

MODES = ("velocity", "position")
# The station's arm and iron (k ≈ 550 N/m at the board): see the module docstring.
STATION_LAW = ForceControlParams(force_gain=4.5e-4, force_leak=0.9, descend_speed_mps=0.03,
                                 approach_speed_mps=0.2, max_descent_m=0.12)


class Stage(enum.Enum):
    """What the controller is doing: parking, running the §4.2 law on a stroke, parked."""

    PARK = "park"
    STROKE = "stroke"
    PARKED = "parked"


PHASE_CODES = {Phase.APPROACH: 1, Phase.DESCEND: 2, Phase.FOLLOW: 3, Phase.ASCEND: 4,
               Phase.DONE: 5, Phase.STOPPED: 6}
TELEMETRY = ("force_z_N", "desired_force_z_N", "path_error_m", "phase", "waypoint_index",
             "c_z_mps", "stroke_id", "raw_force_z_N", "x_m", "y_m", "z_m")


@dataclass(frozen=True)
class HybridForceControllerParams:
    """Parameters of the controller; ``law`` holds eq. 9's (F_dz = −60 N from §5.2)."""

    law: ForceControlParams = field(default_factory=lambda: STATION_LAW)
    mode: str = "velocity"  # §4.2: "velocity" (q̇ = J⁺ c) or "position" (IK of Δx_d = c Δt)
    period_s: float = 0.01  # ours: Δt, the control period (τ of eq. 9)
    damping: float = 0.02  # ours: λ of the damped pseudo-inverse Jᵀ (J Jᵀ + λ² I)⁻¹
    joint_speed_limit_rad_s: float = 1.0  # ours: |q̇ᵢ| bound (and the plant's own limits)
    orientation_gain: float = 2.0  # ours: 1/s, holds the soleplate level
    park_p_W: tuple[float, float, float] = (0.15, -0.35, 1.10)  # ours: off the board's view
    park_tolerance_m: float = 0.01  # ours
    ik_position_tolerance_m: float = 1e-5  # ours: position mode's IK tolerance
    tare_window: int = 20  # ours: free-air samples averaged into the tool-weight tare
    force_filter_hz: float = 10.0  # ours: cut-off of the F/T reading's first-order low-pass
    filter_period_s: float = 0.002  # ours: the low-pass samples the sensor this often

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        for name in ("period_s", "joint_speed_limit_rad_s", "orientation_gain",
                     "park_tolerance_m", "ik_position_tolerance_m", "force_filter_hz",
                     "filter_period_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not self.damping >= 0:
            raise ValueError(f"damping must be non-negative, got {self.damping}")
        if len(self.park_p_W) != 3 or not np.all(np.isfinite(self.park_p_W)):
            raise ValueError(f"park_p_W must be a finite 3-vector, got {self.park_p_W}")
        if not (isinstance(self.tare_window, int) and self.tare_window >= 1):
            raise ValueError(f"tare_window must be a positive integer, got {self.tare_window}")


@dataclass(frozen=True)
class IroningStroke:
    """A request to iron along ``path_W`` (K, 3) world waypoints; a new ``stroke_id``
    starts a new stroke once the controller is parked (K = 0: nothing to do)."""

    stroke_id: int = -1
    path_W: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


@dataclass(frozen=True)
class ControllerStatus:
    """The ``status`` output: stage, §4.2 phase, the fault that stopped the stroke ("" if
    none), waypoint progress, and ``finished`` (parked after stroke ``stroke_id``)."""

    stage: str = Stage.PARK.value
    phase: str = ""
    fault: str = ""
    stroke_id: int = -1
    waypoint_index: int = 0
    n_waypoints: int = 0
    force_z_N: float = float("nan")
    finished: bool = False


@dataclass(frozen=True)
class _State:
    stage: Stage
    q_cmd: np.ndarray
    law: ForceControlState | None = None
    stroke_id: int = -1
    R_desired: np.ndarray | None = None
    tare_samples: tuple = ()
    tare_W: np.ndarray | None = None
    force_z_N: float = float("nan")
    raw_force_z_N: float = float("nan")
    path_error_m: float = float("nan")
    last_fault: str = ""
    p_WT: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))


class HybridForceController(LeafSystem):
    """Irons along a waypoint path with eq. 9 (Estévez et al. §4.2), commanding the arm's
    joint positions from its measured state and the wrist F/T wrench.

    .. pydrake_system::

        name: HybridForceController
        input_ports:
        - arm_state
        - wrench
        - stroke
        output_ports:
        - position_command
        - status
        - telemetry

    ``arm_state``: [q; v] of the arm (the station's ``arm.state_estimated``); ``wrench``:
    [τ; f] on the F/T sensor in its frame (``iron.wrench``); ``stroke``: an
    ``IroningStroke`` (unconnected: none). ``position_command``: joint positions for
    ``arm.position``; ``status``: ``ControllerStatus`` (phase, fault, finished);
    ``telemetry``: the vector ``TELEMETRY`` (low-passed F_z, F_dz, path error, phase code,
    waypoint, c_z, stroke id, unfiltered F_z, the soleplate's measured position p_WT)
    for logging.

    ``plant`` is a model of the arm with its tool (the station's plant works: only its
    kinematics are used, in a context of this system's own); ``tool_frame`` the soleplate
    frame (origin at the soleplate's centre, +z out of it); ``sensor_frame`` the F/T
    sensor frame that ``wrench`` is expressed in.
    """

    def __init__(self, plant: MultibodyPlant, arm: ModelInstanceIndex, tool_frame: Frame,
                 sensor_frame: Frame, params: HybridForceControllerParams | None = None):
        super().__init__()
        self._params = HybridForceControllerParams() if params is None else params
        self._plant = plant
        self._arm = arm
        self._tool = tool_frame
        self._sensor = sensor_frame
        self._context = plant.CreateDefaultContext()
        self._n = plant.num_positions(arm)
        if plant.num_velocities(arm) != self._n:
            raise ValueError("HybridForceController needs an arm with q̇ = v (revolute joints)")
        mask = np.zeros(plant.num_velocities())
        plant.SetVelocitiesInArray(arm, np.ones(self._n), mask)
        self._v_columns = np.flatnonzero(mask > 0.5)
        limits = plant.GetVelocityUpperLimits()[self._v_columns]
        self._qdot_max = np.minimum(np.where(np.isfinite(limits), limits, np.inf),
                                    self._params.joint_speed_limit_rad_s)
        q0 = plant.GetPositions(self._context, arm)
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * self._n)
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self._stroke = self.DeclareAbstractInputPort("stroke",
                                                     AbstractValue.Make(IroningStroke()))
        self._state_index = self.DeclareAbstractState(
            AbstractValue.Make(_State(Stage.PARK, q0.copy())))
        self._filter_index = self.DeclareDiscreteState(3)  # low-passed f_W (N)
        self._alpha = 1.0 - np.exp(-2 * np.pi * self._params.force_filter_hz
                                   * self._params.filter_period_s)
        self.DeclarePeriodicDiscreteUpdateEvent(self._params.filter_period_s, 0.0,
                                                self._filter)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._params.period_s, 0.0, self._update)
        state_ticket = {self.abstract_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort("position_command", self._n, self._calc_command,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareAbstractOutputPort("status", lambda: AbstractValue.Make(ControllerStatus()),
                                       self._calc_status, prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("telemetry", len(TELEMETRY), self._calc_telemetry,
                                     prerequisites_of_calc=state_ticket)

    @property
    def params(self) -> HybridForceControllerParams:
        return self._params

    # Kinematics ------------------------------------------------------------------------
    def _set_q(self, q: np.ndarray) -> None:
        self._plant.SetPositions(self._context, self._arm, q)

    def _tool_pose(self, q: np.ndarray):
        self._set_q(q)
        return self._tool.CalcPoseInWorld(self._context)

    def _sensor_rotation(self, q: np.ndarray) -> np.ndarray:
        self._set_q(q)
        return self._sensor.CalcPoseInWorld(self._context).rotation().matrix()

    def _velocity_step(self, q_cmd: np.ndarray, v_WT: np.ndarray, R_d: np.ndarray
                       ) -> np.ndarray:
        """q_cmd + Δt · J⁺ [ω; c] (velocity mode)."""
        p = self._params
        X = self._tool_pose(q_cmd)
        w = p.orientation_gain * rotation_error(X.rotation().matrix(), R_d)
        J = self._plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self._tool, np.zeros(3),
            self._plant.world_frame(), self._plant.world_frame())[:, self._v_columns]
        qdot = damped_pseudoinverse_velocities(J, np.concatenate([w, v_WT]), p.damping,
                                               self._qdot_max)
        return q_cmd + p.period_s * qdot

    def _position_step(self, q_cmd: np.ndarray, v_WT: np.ndarray, R_d: np.ndarray
                       ) -> np.ndarray:
        """IK of the Cartesian increment Δx_d = c Δt (position mode), seeded at q_cmd."""
        from systems.planning.tool_ik import solve_tool_ik

        p = self._params
        X = self._tool_pose(q_cmd)
        target = X.translation() + p.period_s * np.asarray(v_WT)
        if np.linalg.norm(v_WT) == 0 and np.allclose(rotation_error(
                X.rotation().matrix(), R_d), 0, atol=1e-3):
            return q_cmd
        result = solve_tool_ik(self._plant, self._context, self._arm, self._tool, target,
                               R_d[:, 2], position_tolerance_m=p.ik_position_tolerance_m,
                               angle_tolerance_rad=np.radians(0.5), restarts=0)
        if not result.success:
            return self._velocity_step(q_cmd, v_WT, R_d)  # fall back to the differential step
        step = result.q - q_cmd
        scale = np.max(np.abs(step) / (self._qdot_max * p.period_s))
        return q_cmd + (step / scale if scale > 1 else step)

    def _move(self, q_cmd, v_WT, R_d):
        if self._params.mode == "position":
            return self._position_step(q_cmd, v_WT, R_d)
        return self._velocity_step(q_cmd, v_WT, R_d)

    # Events ----------------------------------------------------------------------------
    def _initialize(self, context, state) -> None:
        q = np.asarray(self._arm_state.Eval(context))[: self._n].copy()
        state.get_mutable_abstract_state(int(self._state_index)).set_value(
            _State(Stage.PARK, q))
        state.get_mutable_discrete_state(self._filter_index).set_value(self._force_W(context))

    def _force_W(self, context) -> np.ndarray:
        q = np.asarray(self._arm_state.Eval(context))[: self._n]
        return self._sensor_rotation(q) @ np.asarray(self._wrench.Eval(context))[3:]

    def _filter(self, context, discrete_state) -> None:
        f = context.get_discrete_state(self._filter_index).get_value()
        f_new = self._force_W(context)
        # A bad (non-finite) reading — a stale F/T channel in hardware mode reads NaN —
        # passes through unfiltered and faults the law; the first good one after it
        # restarts the filter.
        if not np.all(np.isfinite(f_new)) or not np.all(np.isfinite(f)):
            f = f_new
        else:
            f = f + self._alpha * (f_new - f)
        discrete_state.set_value(self._filter_index, f)

    def _update(self, context, state) -> None:
        s: _State = context.get_abstract_state(int(self._state_index)).get_value()
        s = self.step(s, context.get_time(), np.asarray(self._arm_state.Eval(context)),
                      context.get_discrete_state(self._filter_index).get_value().copy(),
                      self._stroke.Eval(context) if self._stroke.HasValue(context)
                      else IroningStroke())
        if s.tare_W is not None:  # the unfiltered F_z, for the record
            s = replace(s, raw_force_z_N=float(-(self._force_W(context) - s.tare_W)
                                               @ self._params.law.normal))
        state.get_mutable_abstract_state(int(self._state_index)).set_value(s)

    def step(self, s: _State, t: float, arm_state: np.ndarray, f_W: np.ndarray,
             stroke: IroningStroke) -> _State:
        """One control period: the next controller state, from the measured arm state and
        the (low-passed) force on the F/T sensor in the world frame, f_W."""
        p = self._params
        law_p = p.law
        n = law_p.normal
        q = arm_state[: self._n]
        X_WT = self._tool_pose(q)
        p_WT = X_WT.translation()
        R_d = s.R_desired if s.R_desired is not None else level_rotation(
            self._tool_pose(s.q_cmd).rotation().matrix(), n)

        if s.stage in (Stage.PARK, Stage.PARKED):
            if s.stage == Stage.PARKED and stroke.stroke_id != s.stroke_id:
                path = np.asarray(stroke.path_W, dtype=np.float64).reshape(-1, 3)
                law = ForceControlState.start(path, t)
                return replace(s, stage=Stage.STROKE, law=law, stroke_id=stroke.stroke_id,
                               R_desired=R_d, tare_samples=(), tare_W=None,
                               path_error_m=float("nan"), last_fault="")
            err = np.asarray(p.park_p_W) - p_WT
            if s.stage == Stage.PARK and np.linalg.norm(err) < p.park_tolerance_m:
                return replace(s, stage=Stage.PARKED, R_desired=R_d)
            v = law_p.approach_gain * err
            speed = np.linalg.norm(v)
            if speed > law_p.approach_speed_mps:
                v *= law_p.approach_speed_mps / speed
            if s.stage == Stage.PARKED:
                v = np.zeros(3)
            return replace(s, q_cmd=self._move(s.q_cmd, v, R_d), R_desired=R_d)

        # Stage.STROKE: the §4.2 law.
        law = s.law
        tare_samples, tare = s.tare_samples, s.tare_W
        if law.phase == Phase.APPROACH:  # free air: the reading is the tool's weight
            tare_samples = ((*tare_samples, f_W))[-p.tare_window:]
            tare = np.mean(tare_samples, axis=0)
        # F_z of eq. 9 (iron_force_z with the reading already in the world frame).
        f_z = iron_force_z(np.r_[np.zeros(3), f_W], np.eye(3), tare, n) if tare is not None \
            else 0.0
        before = law.phase
        p_law = self._steering_point(law, p_WT, self._tool_pose(s.q_cmd).translation(), n)
        law, cmd = force_control_step(law, ForceMeasurement(t, p_law, f_z), law_p)
        q_cmd = s.q_cmd
        if law.phase in (Phase.ASCEND, Phase.STOPPED) and before not in (Phase.ASCEND,
                                                                          Phase.STOPPED):
            q_cmd = q.copy()  # un-wind the pressing command: lift at once
        path_error = s.path_error_m
        if law.phase == Phase.FOLLOW:
            path_error = distance_to_path(p_WT, law.path_W, n)
        s = replace(s, law=law, tare_samples=tare_samples, tare_W=tare, force_z_N=f_z,
                    path_error_m=path_error, last_fault=law.fault, p_WT=p_WT)
        if law.is_finished:
            stopped_lifted = law.phase == Phase.STOPPED and (
                np.linalg.norm(cmd.v_WT) == 0)
            if law.phase == Phase.DONE or stopped_lifted:
                return replace(s, stage=Stage.PARK, q_cmd=q_cmd)
        return replace(s, q_cmd=self._move(q_cmd, cmd.v_WT, R_d))

    @staticmethod
    def _steering_point(law: ForceControlState, p_WT: np.ndarray, p_cmd: np.ndarray,
                        n: np.ndarray) -> np.ndarray:
        """x⁽τ⁾, y⁽τ⁾ of eq. 9 (module docstring): while following, along the current path
        segment the commanded position, across it and along the normal the measured one;
        otherwise the measured position."""
        if law.phase != Phase.FOLLOW or law.waypoint_index < 1 \
                or law.waypoint_index >= len(law.path_W):
            return p_WT
        d = law.path_W[law.waypoint_index] - law.path_W[law.waypoint_index - 1]
        d = d - (d @ n) * n
        if np.linalg.norm(d) < 1e-9:
            return p_WT
        d /= np.linalg.norm(d)
        return p_WT + ((p_cmd - p_WT) @ d) * d

    # Outputs ---------------------------------------------------------------------------
    def _get(self, context) -> _State:
        return context.get_abstract_state(int(self._state_index)).get_value()

    def _calc_command(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._get(context).q_cmd)

    def _calc_status(self, context, output: AbstractValue) -> None:
        output.set_value(self.status_of(self._get(context)))

    @staticmethod
    def status_of(s: _State) -> ControllerStatus:
        law = s.law
        return ControllerStatus(
            stage=s.stage.value, phase=law.phase.value if law is not None else "",
            fault=s.last_fault, stroke_id=s.stroke_id,
            waypoint_index=law.waypoint_index if law is not None else 0,
            n_waypoints=len(law.path_W) if law is not None else 0,
            force_z_N=s.force_z_N, finished=s.stage == Stage.PARKED)

    def _calc_telemetry(self, context, output: BasicVector) -> None:
        s = self._get(context)
        law = s.law
        output.SetFromVector([
            s.force_z_N, self._params.law.desired_force_z_N, s.path_error_m,
            PHASE_CODES[law.phase] if law is not None and s.stage == Stage.STROKE else 0,
            law.waypoint_index if law is not None else 0,
            law.c_z if law is not None else 0.0, s.stroke_id, s.raw_force_z_N, *s.p_WT])

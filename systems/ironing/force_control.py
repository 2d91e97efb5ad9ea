"""The path-following hybrid force control law of Estévez et al. §4.2, as a pure function.

Phases: APPROACH (to a predefined height above the first waypoint w⁽⁰⁾) → DESCEND (lower
along the board normal until the measured force passes F_dz: contact) → FOLLOW (eq. 9) →
ASCEND (for a given distance) → DONE; any fault → STOPPED (lift, then hold).

During FOLLOW the Cartesian control vector is (eq. 9)

    c_x = c_t · cos(atan2(w_y⁽ⁱ⁾ − y, w_x⁽ⁱ⁾ − x))
    c_y = c_t · sin(atan2(w_y⁽ⁱ⁾ − y, w_x⁽ⁱ⁾ − x))
    c_z⁽ᵗ⁾ = c_z⁽ᵗ⁻¹⁾ + K_f · (F_dz − F_z⁽ᵗ⁾)

with "x, y" the board plane and "z" its normal (world Z for a level board: then this is eq. 9
exactly), w⁽ⁱ⁾ the current waypoint, which advances when the iron is within a tolerance of
it in the board plane. c is a Cartesian velocity command (m/s) for the iron, for a
velocity-mode differential-IK controller (q̇ = J⁺ c) or, times the period, a position
increment Δx_d for a position-mode IK controller (§4.2); c_z starts at 0 on contact.

Sign convention (the paper's, F_d = ((0, 0, −60), (0, 25, 0)) N, N·m): F_z is the normal
component of the force the iron applies to the board, negative when pressing, so
F_dz = −60 N; ``iron_force_z`` computes it from the wrist F/T wrench.

Safety: |F_z| above ``max_force_N`` in any active phase, contact lost (pressing force below
``contact_lost_force_N``) for longer than ``contact_timeout_s`` while following, or no
contact within ``max_descent_m`` of descent → STOPPED with the fault; the command then lifts
the iron by ``lift_height_m`` and holds. c_z is bounded by ``max_normal_speed_mps`` (§6:
Cartesian velocities must be bounded) and, while contact is lost, moves down no faster than
the descent speed (ours: anti-windup, so that the iron does not dive and strike the board
when contact returns).

Note on eq. 9: on a contact of stiffness k with a perfectly tracking arm, c_z integrates
the force error, so the force obeys an undamped discrete oscillator (its characteristic
roots have modulus 1 for 0 < K_f·k·Δt < 4, Δt the control period). Starting with c_z = 0 at
the contact instant keeps it near rest: the only excitation is the force overshoot of the
last descent step, at most k·ẋ_dz·Δt, so the RMS force error stays below about
k·ẋ_dz·Δt / (√2·|F_dz|) (0.06 % ... 4 % for k = 10³ ... 10⁵ N/m at the defaults and 100 Hz).
An arm that lags its command destabilises it; ``force_leak`` λ < 1 (c_z ← λ c_z + K_f (F_dz −
F_z)) damps the oscillation at no steady-state cost on a level board (λ = 1, the default,
is eq. 9 as printed).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace

import numpy as np


class Phase(enum.Enum):
    APPROACH = "approach"
    DESCEND = "descend"
    FOLLOW = "follow"
    ASCEND = "ascend"
    DONE = "done"
    STOPPED = "stopped"


ACTIVE_PHASES = (Phase.APPROACH, Phase.DESCEND, Phase.FOLLOW, Phase.ASCEND)


@dataclass(frozen=True)
class ForceControlParams:
    """Parameters of the §4.2 controller (paper values where the paper gives them)."""

    desired_force_z_N: float = -60.0  # F_dz in eq. 9 (F_d = ((0, 0, −60), (0, 25, 0)), §5.2)
    tangential_speed_mps: float = 0.02  # c_t in eq. 9 (ours: "a hand-crafted constant")
    force_gain: float = 1e-4  # K_f in eq. 9, m/s per N per step (ours: "user-tuned")
    force_leak: float = 1.0  # ours: λ in c_z ← λ c_z + K_f (F_dz − F_z); 1 = eq. 9
    max_normal_speed_mps: float = 0.05  # ours: |c_z| bound (§6: bound Cartesian velocities)
    waypoint_tolerance_m: float = 0.005  # ours: waypoint reached within this (board plane)
    approach_height_m: float = 0.03  # ours: the predefined height above w⁽⁰⁾ (§4.2)
    approach_speed_mps: float = 0.10  # ours
    approach_gain: float = 2.0  # ours: 1/s, proportional approach to the point above w⁽⁰⁾
    approach_tolerance_m: float = 0.003  # ours
    descend_speed_mps: float = 0.005  # ẋ_dz of the lowering stage (ours)
    max_descent_m: float = 0.15  # ours: no contact after this much descent → fault
    ascend_speed_mps: float = 0.05  # ẋ_dz of the final ascent (ours)
    ascend_height_m: float = 0.10  # ours: the ascent's "given distance"
    max_force_N: float = 120.0  # ours: |F_z| above this → stop and lift
    contact_lost_force_N: float = 5.0  # ours: pressing force below this → no contact
    contact_timeout_s: float = 0.5  # ours: contact lost for longer → stop and lift
    lift_speed_mps: float = 0.05  # ours: lift after a fault
    lift_height_m: float = 0.10  # ours
    board_normal_W: tuple[float, float, float] = (0.0, 0.0, 1.0)  # "z" of eq. 9

    def __post_init__(self) -> None:
        if not self.desired_force_z_N < 0:
            raise ValueError("desired_force_z_N (F_dz) must be negative: pressing on the "
                             f"board (paper: −60 N), got {self.desired_force_z_N}")
        if not -self.desired_force_z_N < self.max_force_N:
            raise ValueError(f"max_force_N {self.max_force_N} must exceed |F_dz| "
                             f"{-self.desired_force_z_N}")
        if not 0 <= self.contact_lost_force_N < -self.desired_force_z_N:
            raise ValueError("contact_lost_force_N must lie in [0, |F_dz|)")
        if not 0 < self.force_leak <= 1:
            raise ValueError(f"force_leak must be in (0, 1], got {self.force_leak}")
        for name in ("tangential_speed_mps", "force_gain", "max_normal_speed_mps",
                     "waypoint_tolerance_m", "approach_speed_mps", "approach_gain",
                     "approach_tolerance_m", "descend_speed_mps", "max_descent_m",
                     "ascend_speed_mps", "lift_speed_mps", "contact_timeout_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not np.linalg.norm(self.board_normal_W) > 0:
            raise ValueError("board_normal_W must be non-zero")

    @property
    def normal(self) -> np.ndarray:
        n = np.asarray(self.board_normal_W, dtype=np.float64)
        return n / np.linalg.norm(n)


@dataclass(frozen=True)
class ForceMeasurement:
    """What the controller reads each step: the time (s), the iron's reference point in the
    world ``p_WT`` (m), and F_z (N): the normal component of the force the iron applies to
    the board (negative when pressing; see ``iron_force_z``)."""

    time_s: float
    p_WT: np.ndarray
    force_z_N: float


@dataclass(frozen=True)
class ForceControlState:
    """The controller's state: phase, path (K, 3), current waypoint index i, c_z of eq. 9,
    when and where the phase began, since when contact has been lost (NaN: in contact),
    and the fault that stopped it ("" if none)."""

    phase: Phase
    path_W: np.ndarray
    waypoint_index: int = 0
    c_z: float = 0.0
    phase_start_time_s: float = 0.0
    phase_start_p_W: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    no_contact_since_s: float = float("nan")
    fault: str = ""

    @classmethod
    def start(cls, path_W: np.ndarray, time_s: float = 0.0) -> ForceControlState:
        """The state at the start of an ironing stroke along ``path_W`` (K, 3): APPROACH, or
        DONE at once for an empty path."""
        path = np.asarray(path_W, dtype=np.float64).reshape(-1, 3)
        if not np.all(np.isfinite(path)):
            raise ValueError("the ironing path contains NaN or inf waypoints")
        path.setflags(write=False)
        phase = Phase.APPROACH if len(path) else Phase.DONE
        return cls(phase, path, phase_start_time_s=float(time_s))

    @property
    def is_finished(self) -> bool:
        return self.phase in (Phase.DONE, Phase.STOPPED)


@dataclass(frozen=True)
class ForceControlCommand:
    """The Cartesian velocity command c (m/s, world frame) for the iron, with the phase and
    waypoint it was computed for."""

    v_WT: np.ndarray
    phase: Phase
    waypoint_index: int


def iron_force_z(wrench_S: np.ndarray, R_WS: np.ndarray,
                 tare_force_W: np.ndarray = (0.0, 0.0, 0.0),
                 board_normal_W: np.ndarray = (0.0, 0.0, 1.0)) -> float:
    """F_z of eq. 9 from a wrist F/T reading.

    ``wrench_S`` is Drake's spatial-force order [τx, τy, τz, fx, fy, fz] of the force the
    tool exerts on the sensor, in the sensor frame S (the station's ``iron.wrench``); R_WS
    the sensor's orientation; ``tare_force_W`` the same force measured in free air (the
    tool's weight, ≈ (0, 0, −m g)). The board pushes the iron with N along its normal, which
    unloads the sensor by N, so F_z = −(R_WS f_S − tare)·n = −N: negative when pressing.
    """
    w = np.asarray(wrench_S, dtype=np.float64).reshape(6)
    n = np.asarray(board_normal_W, dtype=np.float64)
    n = n / np.linalg.norm(n)
    f_W = np.asarray(R_WS, dtype=np.float64).reshape(3, 3) @ w[3:]
    return float(-(f_W - np.asarray(tare_force_W, dtype=np.float64)) @ n)


def _to_phase(state: ForceControlState, phase: Phase, m: ForceMeasurement, **kw
              ) -> ForceControlState:
    return replace(state, phase=phase, phase_start_time_s=m.time_s,
                   phase_start_p_W=np.array(m.p_WT, dtype=np.float64),
                   no_contact_since_s=float("nan"), **kw)


def _stop(state: ForceControlState, m: ForceMeasurement, fault: str) -> ForceControlState:
    return _to_phase(state, Phase.STOPPED, m, fault=fault)


def force_control_step(state: ForceControlState, measurement: ForceMeasurement,
                       params: ForceControlParams = ForceControlParams()
                       ) -> tuple[ForceControlState, ForceControlCommand]:
    """One control step of §4.2: the next state and the velocity command for this step."""
    m = measurement
    p = np.asarray(m.p_WT, dtype=np.float64).reshape(3)
    f_z = float(m.force_z_N)
    if not (np.all(np.isfinite(p)) and math.isfinite(f_z) and math.isfinite(m.time_s)):
        if state.phase in ACTIVE_PHASES:
            state = _stop(state, m, f"bad measurement: p_WT={p}, F_z={f_z}, t={m.time_s}")
        return state, _command_stopped(state, p, params)
    n = params.normal
    path = state.path_W

    if state.phase in ACTIVE_PHASES and abs(f_z) > params.max_force_N:
        state = _stop(state, m, f"over-force: |F_z| = {abs(f_z):.1f} N > max_force_N = "
                                f"{params.max_force_N} N in phase {state.phase.value}")

    if state.phase == Phase.APPROACH:
        target = path[0] + params.approach_height_m * n
        err = target - p
        dist = float(np.linalg.norm(err))
        if dist > params.approach_tolerance_m:
            v = params.approach_gain * err
            speed = np.linalg.norm(v)
            if speed > params.approach_speed_mps:
                v *= params.approach_speed_mps / speed
            return state, ForceControlCommand(v, state.phase, 0)
        state = _to_phase(state, Phase.DESCEND, m)

    if state.phase == Phase.DESCEND:
        if f_z > params.desired_force_z_N:  # not yet pressing with F_dz: keep lowering
            descent = float((state.phase_start_p_W - p) @ n)
            if descent > params.max_descent_m:
                state = _stop(state, m, f"no contact after {descent:.3f} m of descent "
                                        f"(max_descent_m = {params.max_descent_m})")
            else:
                return state, ForceControlCommand(-params.descend_speed_mps * n, state.phase,
                                                  0)
        else:  # contact: F_z passed F_dz
            state = _to_phase(state, Phase.FOLLOW, m, c_z=0.0, waypoint_index=0)

    if state.phase == Phase.FOLLOW:
        # Contact watchdog.
        pressing = -f_z
        since = state.no_contact_since_s
        if pressing < params.contact_lost_force_N:
            since = m.time_s if math.isnan(since) else since
            if m.time_s - since > params.contact_timeout_s:
                state = _stop(state, m, f"contact lost for {m.time_s - since:.3f} s > "
                                        f"contact_timeout_s = {params.contact_timeout_s} s "
                                        f"(pressing force {pressing:.1f} N)")
        else:
            since = float("nan")
    if state.phase == Phase.FOLLOW:
        # Advance the waypoints reached (distance in the board plane).
        i = state.waypoint_index
        while i < len(path):
            e = path[i] - p
            if np.linalg.norm(e - (e @ n) * n) >= params.waypoint_tolerance_m:
                break
            i += 1
        if i >= len(path):
            state = _to_phase(state, Phase.ASCEND, m, waypoint_index=len(path))
        else:
            e = path[i] - p
            e_t = e - (e @ n) * n
            v_t = params.tangential_speed_mps * e_t / np.linalg.norm(e_t)  # c_x, c_y
            c_z = params.force_leak * state.c_z + params.force_gain * (
                params.desired_force_z_N - f_z)  # eq. 9
            # Bounded (§6); without contact, search down no faster than the descent
            # (anti-windup: a diving iron would hit the board hard on regaining it).
            lowest = (-params.descend_speed_mps if pressing < params.contact_lost_force_N
                      else -params.max_normal_speed_mps)
            c_z = float(np.clip(c_z, lowest, params.max_normal_speed_mps))
            state = replace(state, waypoint_index=i, c_z=c_z, no_contact_since_s=since)
            return state, ForceControlCommand(v_t + c_z * n, state.phase, i)

    if state.phase == Phase.ASCEND:
        rise = float((p - state.phase_start_p_W) @ n)
        if rise < params.ascend_height_m:
            return state, ForceControlCommand(params.ascend_speed_mps * n, state.phase,
                                              state.waypoint_index)
        state = _to_phase(state, Phase.DONE, m)

    if state.phase == Phase.DONE:
        return state, ForceControlCommand(np.zeros(3), state.phase, state.waypoint_index)

    if state.phase == Phase.STOPPED and not np.all(np.isfinite(state.phase_start_p_W)):
        state = replace(state, phase_start_p_W=p.copy())  # stopped on a bad measurement
    return state, _command_stopped(state, p, params)


def _command_stopped(state: ForceControlState, p: np.ndarray, params: ForceControlParams
                     ) -> ForceControlCommand:
    """STOPPED: lift along the board normal until ``lift_height_m`` above where the fault
    occurred, then hold still (also the answer to a bad measurement)."""
    n = params.normal
    v = np.zeros(3)
    known = np.all(np.isfinite(p)) and np.all(np.isfinite(state.phase_start_p_W))
    if (state.phase == Phase.STOPPED and known
            and (p - state.phase_start_p_W) @ n < params.lift_height_m):
        v = params.lift_speed_mps * n
    return ForceControlCommand(v, state.phase, state.waypoint_index)

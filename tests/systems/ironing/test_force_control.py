"""The hybrid force control law of §4.2 (eq. 9) on a 1-D spring model of the board."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.ironing import force_control as mut
from systems.ironing.force_control import Phase


@dataclass
class Run:
    state: mut.ForceControlState
    t: np.ndarray
    phase: list
    force_z: np.ndarray
    p: np.ndarray
    v: np.ndarray


def simulate(path: np.ndarray, *, k: float = 2e4, dt: float = 0.01, T: float = 40.0,
             board: Callable[[np.ndarray], float] = lambda p: 0.0,
             params: mut.ForceControlParams | None = None,
             lag_s: float = 0.0, start=(0.0, -0.1, 0.2), stop_when_finished=True,
             reading: Callable[[np.ndarray, float], float] = lambda p, f: f) -> Run:
    """The iron as a point that follows the commanded velocity (through a first-order lag
    of ``lag_s``), pressing on a board of stiffness k: F_z = −k · penetration. ``reading``
    maps the true force to the one the controller reads (fault injection)."""
    params = mut.ForceControlParams() if params is None else params
    state = mut.ForceControlState.start(path, 0.0)
    p = np.array(start, float)
    v = np.zeros(3)
    log_t, log_phase, log_f, log_p, log_v = [], [], [], [], []
    alpha = 1.0 if lag_s == 0 else 1.0 - np.exp(-dt / lag_s)
    for step in range(int(T / dt)):
        t = step * dt
        f_z = -k * max(0.0, board(p) - p[2])
        state, cmd = mut.force_control_step(
            state, mut.ForceMeasurement(t, p.copy(), reading(p, f_z)), params)
        log_t.append(t)
        log_phase.append(state.phase)
        log_f.append(f_z)
        log_p.append(p.copy())
        log_v.append(cmd.v_WT.copy())
        v = v + alpha * (cmd.v_WT - v)
        p = p + dt * v
        if stop_when_finished and state.phase == Phase.DONE:
            break
    return Run(state, np.array(log_t), log_phase, np.array(log_f), np.array(log_p),
               np.array(log_v))


def straight_path(a=(0.0, 0.0), b=(0.2, 0.0), n=41, z=0.0) -> np.ndarray:
    return np.c_[np.linspace(a[0], b[0], n), np.linspace(a[1], b[1], n), np.full(n, z)]


def following(run: Run) -> np.ndarray:
    return np.array([ph == Phase.FOLLOW for ph in run.phase])


def test_force_is_held_within_5_percent_rms_while_following_a_straight_path():
    params = mut.ForceControlParams()
    path = straight_path()
    run = simulate(path, params=params)
    assert run.state.phase == Phase.DONE, run.state.fault
    f = following(run)
    assert f.sum() > 0.18 / params.tangential_speed_mps / 0.01  # followed for ~10 s
    err = (run.force_z[f] - params.desired_force_z_N) / abs(params.desired_force_z_N)
    assert np.sqrt(np.mean(err**2)) < 0.05
    # It pressed (not hovered) and went along the path to its end.
    assert np.all(run.force_z[f] < -0.5 * abs(params.desired_force_z_N))
    p_follow = run.p[f]
    assert np.max(np.abs(p_follow[:, 1])) < params.waypoint_tolerance_m
    reach = np.linalg.norm(run.p[:, :2] - path[-1, :2], axis=1).min()
    assert reach < params.waypoint_tolerance_m
    assert np.all(np.diff(p_follow[:, 0]) > -1e-9)
    # Tangential speed is c_t while following.
    speeds = np.linalg.norm(run.v[f][:, :2], axis=1)
    np.testing.assert_allclose(speeds, params.tangential_speed_mps, rtol=1e-9)
    # The phases come in the order of §4.2 and the iron ends above the board.
    order = [ph for i, ph in enumerate(run.phase) if i == 0 or ph != run.phase[i - 1]]
    assert order == [Phase.APPROACH, Phase.DESCEND, Phase.FOLLOW, Phase.ASCEND, Phase.DONE]
    assert run.p[-1, 2] > params.ascend_height_m * 0.9


@settings(max_examples=15, deadline=None)
@given(k=st.floats(1e3, 5e4), force=st.floats(50.0, 80.0), angle=st.floats(-3.1, 3.1),
       board_z=st.floats(-0.05, 0.05))
def test_force_tracking_holds_for_other_boards_forces_and_directions(k, force, angle,
                                                                      board_z):
    """Within the envelope where the last descent step overshoots by at most 5 % of
    |F_dz| (k·ẋ_dz·Δt ≤ 2.5 N), which bounds the oscillation eq. 9 keeps."""
    params = mut.ForceControlParams(desired_force_z_N=-force,
                                    max_force_N=max(120.0, 1.6 * force))
    b = (0.15 * np.cos(angle), 0.15 * np.sin(angle))
    path = straight_path((0.0, 0.0), b, 31, z=board_z)
    run = simulate(path, k=k, params=params, board=lambda p: board_z,
                   start=(0.05, 0.05, board_z + 0.15))
    assert run.state.phase == Phase.DONE, run.state.fault
    f = following(run)
    err = (run.force_z[f] + force) / force
    assert np.sqrt(np.mean(err**2)) < 0.05


def test_one_follow_step_is_eq9():
    params = mut.ForceControlParams()
    path = straight_path()
    state = mut.ForceControlState(Phase.FOLLOW, path, waypoint_index=3, c_z=0.004,
                                  phase_start_p_W=np.zeros(3))
    p = np.array([0.01, 0.02, -0.001])
    state2, cmd = mut.force_control_step(state, mut.ForceMeasurement(1.0, p, -50.0), params)
    w = path[3]
    ang = np.arctan2(w[1] - p[1], w[0] - p[0])
    c_z = 0.004 + params.force_gain * (params.desired_force_z_N - (-50.0))
    np.testing.assert_allclose(cmd.v_WT, [params.tangential_speed_mps * np.cos(ang),
                                          params.tangential_speed_mps * np.sin(ang), c_z])
    assert state2.c_z == pytest.approx(c_z) and state2.waypoint_index == 3
    # Waypoints within the tolerance are skipped.
    p3 = path[3] + [0.001, 0.0, 0.0]
    state3, _ = mut.force_control_step(state, mut.ForceMeasurement(1.0, p3, -60.0), params)
    far = np.linalg.norm(path[:, :2] - p3[:2], axis=1) >= params.waypoint_tolerance_m
    assert state3.waypoint_index == np.flatnonzero(far & (np.arange(len(path)) >= 3))[0]
    assert state3.waypoint_index > 3


def test_over_force_stops_and_lifts():
    """A bump on the board the iron runs into raises the force past the limit."""
    params = mut.ForceControlParams()
    run = simulate(straight_path(), board=lambda p: 0.01 if p[0] > 0.1 else 0.0,
                   stop_when_finished=False, T=30.0)
    assert run.state.phase == Phase.STOPPED
    assert run.state.fault.startswith("over-force")
    i_stop = run.phase.index(Phase.STOPPED)
    assert abs(run.force_z[i_stop]) > params.max_force_N
    assert run.p[i_stop, 0] > 0.1 - 0.01
    # After the stop the iron rises by lift_height_m and then holds still.
    after = run.v[i_stop:]
    assert np.all(after[:, :2] == 0) and after[0, 2] > 0
    assert np.all(after[-10:] == 0)
    assert run.p[-1, 2] - run.p[i_stop, 2] == pytest.approx(params.lift_height_m, abs=0.002)
    assert all(ph == Phase.STOPPED for ph in run.phase[i_stop:])


def test_lost_contact_longer_than_the_timeout_stops_but_a_short_dropout_does_not():
    params = mut.ForceControlParams()
    # The F/T reading drops to 0 for 0.3 s (6 mm at c_t = 0.02 m/s): shorter than the 0.5 s
    # timeout. The iron keeps going and finishes; the force it reads afterwards stays below
    # the limit because c_z searches down only at the descent speed meanwhile.
    short = simulate(straight_path(),
                     reading=lambda p, f: 0.0 if 0.1 < p[0] < 0.106 else f)
    assert short.state.phase == Phase.DONE, short.state.fault
    assert np.max(np.abs(short.force_z)) < params.max_force_N
    # A 4 cm hole in the board: 2 s without contact.
    long = simulate(straight_path(), board=lambda p: -0.2 if 0.1 < p[0] < 0.14 else 0.0,
                    stop_when_finished=False, T=30.0)
    assert long.state.phase == Phase.STOPPED
    assert long.state.fault.startswith("contact lost")
    i_stop = long.phase.index(Phase.STOPPED)
    lost = np.flatnonzero(-long.force_z[:i_stop] < params.contact_lost_force_N)
    first_lost = lost[np.searchsorted(lost, long.phase.index(Phase.FOLLOW))]
    assert long.t[i_stop] - long.t[first_lost] == pytest.approx(params.contact_timeout_s,
                                                                abs=0.02)
    assert long.v[i_stop, 2] > 0
    # The same dropout injected into the reading for longer than the timeout stops too.
    injected = simulate(straight_path(), reading=lambda p, f: 0.0 if p[0] > 0.1 else f,
                        stop_when_finished=False, T=30.0)
    assert injected.state.phase == Phase.STOPPED
    assert injected.state.fault.startswith("contact lost")


def test_no_contact_during_descent_is_a_fault_and_an_empty_path_is_done():
    run = simulate(straight_path(), board=lambda p: -10.0, stop_when_finished=False, T=60)
    assert run.state.phase == Phase.STOPPED and "no contact" in run.state.fault
    state = mut.ForceControlState.start(np.zeros((0, 3)))
    assert state.phase == Phase.DONE
    state, cmd = mut.force_control_step(state, mut.ForceMeasurement(0.0, np.zeros(3), 0.0))
    np.testing.assert_array_equal(cmd.v_WT, 0.0)
    with pytest.raises(ValueError):
        mut.ForceControlState.start(np.array([[0.0, np.nan, 0.0]]))


def test_bad_measurement_stops():
    state = mut.ForceControlState.start(straight_path())
    state, _ = mut.force_control_step(state, mut.ForceMeasurement(0.0, np.zeros(3), np.nan))
    assert state.phase == Phase.STOPPED and "bad measurement" in state.fault
    state, cmd = mut.force_control_step(state, mut.ForceMeasurement(0.1, np.zeros(3), 0.0))
    assert cmd.v_WT[2] > 0  # lifts from where it is next seen


def test_leak_damps_the_oscillation_an_arm_lag_excites():
    """With a 30 ms arm lag, eq. 9 as printed (λ = 1) oscillates with growing amplitude on
    a stiff board; a leak λ = 0.9 holds the force within 5 % RMS."""
    path = straight_path()
    plain = simulate(path, k=2e4, lag_s=0.03, stop_when_finished=False, T=25)
    leaky = simulate(path, k=2e4, lag_s=0.03,
                     params=mut.ForceControlParams(force_leak=0.9))
    assert plain.state.phase == Phase.STOPPED
    assert leaky.state.phase == Phase.DONE, leaky.state.fault
    f = following(leaky)
    assert np.sqrt(np.mean(((leaky.force_z[f] + 60) / 60) ** 2)) < 0.05


def test_iron_force_z_from_the_wrist_wrench():
    m_g = 20.0
    R_WS = np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]])  # sensor z pointing down
    tare = np.array([0.0, 0.0, -m_g])  # the iron hanging in free air loads the sensor
    f_S_free = R_WS.T @ tare
    free = np.r_[np.zeros(3), f_S_free]
    assert mut.iron_force_z(free, R_WS, tare) == pytest.approx(0.0)
    # Pressed with 60 N, the board carries 60 N of the load.
    pressed = np.r_[np.zeros(3), R_WS.T @ (tare + np.array([0, 0, 60.0]))]
    assert mut.iron_force_z(pressed, R_WS, tare) == pytest.approx(-60.0)


def test_params_are_checked():
    with pytest.raises(ValueError, match="negative"):
        mut.ForceControlParams(desired_force_z_N=60.0)
    with pytest.raises(ValueError, match="max_force_N"):
        mut.ForceControlParams(max_force_N=50.0)
    with pytest.raises(ValueError, match="force_leak"):
        mut.ForceControlParams(force_leak=1.5)

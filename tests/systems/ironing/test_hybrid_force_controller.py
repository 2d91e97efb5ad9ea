"""HybridForceController (§4.2, eq. 9) on the ironing station's arm, iron and bare board:
the pressure is the plant's real contact force, read through the station's wrist F/T port."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from stations.scenario import load_scenario, scenario_file
from stations.station import make_station, station_plant
from systems.ironing import diff_ik
from systems.ironing import hybrid_force_controller as mut
from systems.ironing.force_control import ForceControlParams

BOARD_Z = 0.9
PATH = np.c_[np.full(17, 0.48), np.linspace(-0.08, 0.08, 17), np.full(17, BOARD_Z)]


class WrenchFault(LeafSystem):
    """wrench_out = wrench if ``mode`` is 0; a fixed reading (``fixed``) if 1; wrench +
    ``offset`` if 2 (fault injection into the controller's wrench input)."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorInputPort("wrench", 6)
        self.DeclareVectorInputPort("mode", 1)
        self.DeclareVectorInputPort("offset", 6)
        self.DeclareVectorOutputPort("wrench_out", 6, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        w = self.get_input_port(0).Eval(context)
        mode = int(self.get_input_port(1).Eval(context)[0])
        offset = self.get_input_port(2).Eval(context)
        output.SetFromVector(offset if mode == 1 else w + offset if mode == 2 else w)


@dataclass
class Rig:
    simulator: Simulator
    controller: mut.HybridForceController
    fault: WrenchFault
    log: object
    plant: object
    station: object

    @property
    def root(self):
        return self.simulator.get_mutable_context()

    def status(self) -> mut.ControllerStatus:
        return self.controller.GetOutputPort("status").Eval(
            self.controller.GetMyContextFromRoot(self.root))

    def run_until(self, predicate, t_max: float, dt: float = 0.1) -> bool:
        while self.root.get_time() < t_max:
            self.simulator.AdvanceTo(self.root.get_time() + dt)
            if predicate(self.status()):
                return True
        return False

    def sole_z(self) -> float:
        context = self.plant.GetMyContextFromRoot(self.root)
        sole = self.plant.GetFrameByName("soleplate", self.plant.GetModelInstanceByName("iron"))
        return float(sole.CalcPoseInWorld(context).translation()[2])

    def R_WS(self) -> np.ndarray:
        context = self.plant.GetMyContextFromRoot(self.root)
        sensor = self.plant.GetFrameByName("ft_sensor", self.plant.GetModelInstanceByName("iron"))
        return sensor.CalcPoseInWorld(context).rotation().matrix()


def make_rig(params: mut.HybridForceControllerParams | None = None) -> Rig:
    scenario = load_scenario(filename=scenario_file("ironing"), scenario_name="default")
    scenario.cameras, scenario.depth_noise = {}, {}
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", make_station(scenario))
    plant = station_plant(station)
    iron = plant.GetModelInstanceByName("iron")
    dut = builder.AddNamedSystem("controller", mut.HybridForceController(
        plant, plant.GetModelInstanceByName("arm"), plant.GetFrameByName("soleplate", iron),
        plant.GetFrameByName("ft_sensor", iron), params))
    fault = builder.AddNamedSystem("fault", WrenchFault())
    builder.Connect(station.GetOutputPort("iron.wrench"), fault.get_input_port(0))
    builder.Connect(fault.get_output_port(0), dut.GetInputPort("wrench"))
    builder.Connect(station.GetOutputPort("arm.state_estimated"), dut.GetInputPort("arm_state"))
    builder.Connect(dut.GetOutputPort("position_command"), station.GetInputPort("arm.position"))
    log = LogVectorOutput(dut.GetOutputPort("telemetry"), builder, 0.01)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    rig = Rig(simulator, dut, fault, log, plant, station)
    fault_context = fault.GetMyContextFromRoot(rig.root)
    fault.get_input_port(1).FixValue(fault_context, [0.0])
    fault.get_input_port(2).FixValue(fault_context, np.zeros(6))
    dut.GetInputPort("stroke").FixValue(dut.GetMyContextFromRoot(rig.root),
                                        mut.IroningStroke(0, PATH))
    return rig


def test_holds_F_dz_within_5_percent_rms_following_a_straight_path_on_a_flat_board():
    rig = make_rig()
    assert rig.run_until(lambda s: s.stroke_id == 0 and s.finished, 40.0), rig.status()
    status = rig.status()
    assert status.fault == "" and status.phase == "done"
    log = rig.log.FindLog(rig.root)
    data = log.data()
    col = {n: i for i, n in enumerate(mut.TELEMETRY)}
    follow = data[col["phase"]] == mut.PHASE_CODES[mut.Phase.FOLLOW]
    assert follow.sum() * 0.01 > 0.16 / 0.02 * 0.8, "followed the 16 cm path at c_t"
    f_d = rig.controller.params.law.desired_force_z_N
    err = (data[col["force_z_N"]][follow] - f_d) / abs(f_d)
    assert np.sqrt(np.mean(err**2)) < 0.05
    # It went along the path: y from −0.08 to 0.08, staying on x = 0.48.
    xy = data[[col["x_m"], col["y_m"]]][:, follow]
    assert xy[1].max() > 0.08 - 0.04 and xy[1].min() < -0.08 + 0.01
    assert np.sqrt(np.mean(data[col["path_error_m"]][follow] ** 2)) < 0.005
    # Parked again, off the board.
    assert rig.sole_z() > BOARD_Z + 0.1


def _start_following(rig: Rig) -> None:
    assert rig.run_until(lambda s: s.phase == "follow", 20.0), rig.status()
    rig.simulator.AdvanceTo(rig.root.get_time() + 1.0)
    assert rig.status().phase == "follow"


def test_over_force_in_the_wrench_port_stops_and_lifts():
    rig = make_rig()
    _start_following(rig)
    context = rig.fault.GetMyContextFromRoot(rig.root)
    # +100 N more of load on the sensor along the world's −z … seen as pressing 160 N.
    extra_W = np.array([0.0, 0.0, 100.0])
    rig.fault.get_input_port(2).FixValue(context, np.r_[np.zeros(3), rig.R_WS().T @ extra_W])
    rig.fault.get_input_port(1).FixValue(context, [2.0])
    assert rig.run_until(lambda s: s.phase == "stopped", rig.root.get_time() + 0.5, 0.02)
    assert "over-force" in rig.status().fault
    z_stop = rig.sole_z()
    rig.simulator.AdvanceTo(rig.root.get_time() + 1.5)
    assert rig.sole_z() > z_stop + 0.04, "lifted off the board"
    assert "over-force" in rig.status().fault


def test_lost_contact_in_the_wrench_port_stops_after_the_timeout_and_lifts():
    rig = make_rig()
    _start_following(rig)
    context = rig.fault.GetMyContextFromRoot(rig.root)
    # The reading of the iron hanging in free air: its weight only, no contact.
    weight_S = rig.R_WS().T @ np.array([0.0, 0.0, -1.5 * 9.81])
    rig.fault.get_input_port(2).FixValue(context, np.r_[np.zeros(3), weight_S])
    rig.fault.get_input_port(1).FixValue(context, [1.0])
    t_fault = rig.root.get_time()
    timeout = rig.controller.params.law.contact_timeout_s
    rig.simulator.AdvanceTo(t_fault + 0.8 * timeout)
    assert rig.status().phase == "follow", "not before the timeout"
    assert rig.run_until(lambda s: s.phase == "stopped", t_fault + timeout + 0.5, 0.02)
    assert "contact lost" in rig.status().fault
    z_stop = rig.sole_z()
    rig.simulator.AdvanceTo(rig.root.get_time() + 1.5)
    assert rig.sole_z() > z_stop + 0.04


def test_position_mode_moves_the_iron_through_ik():
    rig = make_rig(mut.HybridForceControllerParams(mode="position"))
    z0 = rig.sole_z()
    rig.simulator.AdvanceTo(0.5)
    park = np.array(rig.controller.params.park_p_W)
    context = rig.plant.GetMyContextFromRoot(rig.root)
    sole = rig.plant.GetFrameByName("soleplate", rig.plant.GetModelInstanceByName("iron"))
    p0 = np.array([0.349, -0.399, z0])
    p = sole.CalcPoseInWorld(context).translation()
    assert np.linalg.norm(p - park) < np.linalg.norm(p0 - park) - 0.03, "moved toward park"
    R = sole.CalcPoseInWorld(context).rotation().matrix()
    assert R[:, 2] @ np.array([0, 0, -1.0]) > np.cos(np.radians(5)), "soleplate kept level"


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="mode"):
        mut.HybridForceControllerParams(mode="torque")
    with pytest.raises(ValueError, match="period_s"):
        mut.HybridForceControllerParams(period_s=0.0)
    with pytest.raises(ValueError, match="desired_force_z_N"):
        mut.HybridForceControllerParams(law=ForceControlParams(desired_force_z_N=60.0))


def test_damped_pseudoinverse_respects_joint_velocity_limits_and_direction():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 6))
    V = rng.normal(size=6)
    exact = np.linalg.solve(J, V)
    qdot = diff_ik.damped_pseudoinverse_velocities(J, V, 0.0, np.full(6, 1e9))
    np.testing.assert_allclose(qdot, exact, rtol=1e-9)
    limited = diff_ik.damped_pseudoinverse_velocities(J, V, 0.0, np.full(6, 0.1))
    assert np.max(np.abs(limited)) == pytest.approx(0.1)
    np.testing.assert_allclose(limited / np.linalg.norm(limited), exact / np.linalg.norm(exact))
    with pytest.raises(ValueError, match="Jacobian"):
        diff_ik.damped_pseudoinverse_velocities(J, V[:3], 0.0, 1.0)


def test_rotation_error_and_distance_to_path():
    from pydrake.math import RotationMatrix

    R = RotationMatrix.MakeZRotation(0.3).matrix()
    np.testing.assert_allclose(diff_ik.rotation_error(np.eye(3), R), [0, 0, 0.3], atol=1e-12)
    flat = diff_ik.level_rotation(RotationMatrix.MakeXRotation(0.2).matrix(), [0, 0, 1])
    np.testing.assert_allclose(flat[:, 2], [0, 0, -1], atol=1e-12)
    path = np.array([[0, 0, 0.9], [1, 0, 0.9]])
    assert diff_ik.distance_to_path([0.5, 0.2, 0.0], path, [0, 0, 1]) == pytest.approx(0.2)
    assert diff_ik.distance_to_path([-1.0, 0.0, 0.9], path, [0, 0, 1]) == pytest.approx(1.0)


def test_a_nan_wrench_stops_the_stroke_and_the_next_good_reading_restarts_the_filter():
    """A stale F/T channel in hardware mode reads NaN (stations.hardware.wrench)."""
    rig = make_rig()
    _start_following(rig)
    context = rig.fault.GetMyContextFromRoot(rig.root)
    rig.fault.get_input_port(2).FixValue(context, np.full(6, np.nan))
    rig.fault.get_input_port(1).FixValue(context, [1.0])
    assert rig.run_until(lambda s: s.phase == "stopped", rig.root.get_time() + 0.3, 0.02)
    assert "bad measurement" in rig.status().fault
    z_stop = rig.sole_z()
    rig.fault.get_input_port(1).FixValue(context, [0.0])  # good readings again
    rig.simulator.AdvanceTo(rig.root.get_time() + 1.5)
    assert rig.sole_z() > z_stop + 0.04, "lifted off the board"
    assert np.isfinite(rig.status().force_z_N), "the low-pass filter recovered"

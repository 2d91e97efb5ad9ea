"""In-process round trips over ``memq://``: a hardware-mode station drives the hardware-sim."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.hardware_sim import make_hardware_sim
from stations.hardware import HardwareStartupError, wait_for_first_status
from stations.station import make_station
from tests.stations.hardware.conftest import (
    Pair,
    default_positions,
    memq_lcm,
    scenario,
    sim_station,
)

STEP = np.array([0.2, -0.15, 0.1, 0.2, -0.2, 0.3])  # rad


def test_arm_and_gripper_reach_their_commands_and_images_arrive():
    bin_picking = scenario("bin_picking", "ideal_depth", cameras=("bin_camera",))
    probe = make_hardware_sim(bin_picking, lcm=memq_lcm())
    target = default_positions(probe, "arm") + STEP
    pair = Pair(bin_picking, {"arm.position": target, "gripper.position": [0.06],
                              "gripper.force_limit": [30.0]})
    pair.simulator.AdvanceTo(1.07)  # the frame taken at 1.0 s is latched by 1.05 s

    q = pair.hardware("arm.state_estimated")[:6]
    assert np.max(np.abs(q - target)) < 1e-3, "the simulated arm reached the target"
    np.testing.assert_array_equal(q, pair.hardware("arm.state_estimated")[:6])
    np.testing.assert_allclose(pair.hardware("arm.position_commanded"), target)
    np.testing.assert_allclose(pair.hardware("arm.torque_commanded"),
                               pair.simulated("arm.torque_commanded"), atol=0.5)
    width, rate = pair.hardware("gripper.state_measured")
    assert width == pytest.approx(0.06, abs=2e-3)  # metres, through the WSG's millimetres
    assert abs(rate) < 1e-3
    status = pair.hardware("hardware_status")
    assert status.ok and not status.stale, status

    for signal in ("rgb_image", "depth_image", "label_image"):
        hardware = np.asarray(pair.hardware(f"bin_camera.{signal}").data)
        simulated = np.asarray(pair.simulated(f"bin_camera.{signal}").data)
        assert hardware.shape[:2] == (171, 224)
        np.testing.assert_array_equal(hardware, simulated)  # zlib is lossless
    assert np.asarray(pair.hardware("bin_camera.rgb_image").data)[..., :3].std() > 5
    np.testing.assert_allclose(
        pair.hardware("bin_camera.body_pose_in_world").GetAsMatrix4(),
        pair.simulated("bin_camera.body_pose_in_world").GetAsMatrix4(), atol=1e-12)


def test_iron_wrench_arrives_in_station_order_and_units():
    ironing = scenario("ironing")
    pair = Pair(ironing, {"arm.position": default_positions(
        make_hardware_sim(ironing, lcm=memq_lcm()), "arm")})
    pair.simulator.AdvanceTo(0.5)
    hardware, simulated = pair.hardware("iron.wrench"), pair.simulated("iron.wrench")
    assert np.linalg.norm(simulated[3:]) > 5.0  # the iron's weight, newtons
    np.testing.assert_allclose(hardware, simulated, atol=0.02 * np.linalg.norm(simulated[3:]))


def test_camera_on_the_arm_follows_the_measured_arm_and_a_1_dof_arm_works():
    tracing = scenario("contour_tracing", cameras=("finger_camera",))
    tracing.cameras["finger_camera"].fps = 2.0  # the pose is the point here, not the images
    probe = make_hardware_sim(tracing, lcm=memq_lcm())
    commands = {
        "tracing_arm.position": default_positions(probe, "tracing_arm") + STEP,
        "hanging_arm.position": default_positions(probe, "hanging_arm"),
        "hanging_rotator.position": default_positions(probe, "hanging_rotator") + 0.5,
        "tracing_gripper.position": [0.02], "tracing_gripper.force_limit": [20.0],
        "hanging_gripper.position": [0.05], "hanging_gripper.force_limit": [20.0],
    }
    pair = Pair(tracing, commands)
    pair.simulator.AdvanceTo(2.0)
    rotator = pair.hardware("hanging_rotator.state_estimated")
    assert rotator.shape == (2,) and rotator[0] > 0.4, "the 1-DOF rotator turned by 0.5 rad"
    assert rotator[0] == pytest.approx(pair.simulated("hanging_rotator.state_estimated")[0],
                                       abs=1e-3)
    X_WB = pair.hardware("finger_camera.body_pose_in_world")
    X_WB_sim = pair.simulated("finger_camera.body_pose_in_world")
    # The arm has settled: the status's lag of a few milliseconds no longer shows.
    np.testing.assert_allclose(X_WB.translation(), X_WB_sim.translation(), atol=1e-4)
    np.testing.assert_allclose(X_WB.rotation().matrix(), X_WB_sim.rotation().matrix(),
                               atol=1e-4)
    start = make_station(tracing, hardware=True, lcm=memq_lcm())
    X_WB_start = start.GetOutputPort("finger_camera.body_pose_in_world").Eval(
        start.CreateDefaultContext())
    assert np.linalg.norm(X_WB.translation() - X_WB_start.translation()) > 0.05, \
        "the camera moved with the arm"


def test_the_hardware_sim_holds_its_default_positions_until_a_command_arrives():
    bin_picking = scenario("bin_picking")
    hardware_sim = make_hardware_sim(bin_picking, lcm=memq_lcm())
    simulator = Simulator(hardware_sim)
    simulator.AdvanceTo(0.5)
    station = sim_station(hardware_sim)
    context = station.GetMyContextFromRoot(simulator.get_context())
    q = station.GetOutputPort("arm.state_estimated").Eval(context)[:6]
    assert np.max(np.abs(q - default_positions(hardware_sim, "arm"))) < 1e-3
    width = station.GetOutputPort("gripper.state_measured").Eval(context)[0]
    assert width == pytest.approx(np.abs(default_positions(hardware_sim, "gripper")).sum(),
                                  abs=2e-3)


def _client(scenario_, lcm, arm_target):
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario_, hardware=True, lcm=lcm))
    for name, value in {"arm.position": arm_target, "gripper.position": [0.05],
                        "gripper.force_limit": [40.0]}.items():
        source = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), station.GetInputPort(name))
    return station, Simulator(builder.Build())


def test_wait_for_first_status_returns_the_measured_positions():
    bin_picking = scenario("bin_picking", cameras=None)
    lcm = memq_lcm()
    robot = Simulator(make_hardware_sim(bin_picking, lcm=lcm))
    robot_station = sim_station(robot.get_system())
    q_default = default_positions(robot.get_system(), "arm")
    station, client = _client(bin_picking, lcm, q_default)
    context = client.get_mutable_context()
    robot.AdvanceTo(0.12)  # one frame of images (at 0 and 0.1 s) and status messages
    seeds = wait_for_first_status(station, context, timeout_s=1.0)
    measured = robot_station.GetOutputPort("arm.state_estimated").Eval(
        robot_station.GetMyContextFromRoot(robot.get_context()))[:6]
    assert set(seeds) == {"arm", "gripper"}
    np.testing.assert_allclose(seeds["arm"], measured, atol=1e-4)
    assert seeds["gripper"].shape == (1,)
    assert station.GetOutputPort("hardware_status").Eval(
        station.GetMyContextFromRoot(context)).ok


def test_wait_for_first_status_names_the_silent_channels():
    bin_picking = scenario("bin_picking", cameras=None)
    station, client = _client(bin_picking, memq_lcm(), np.zeros(6))
    with pytest.raises(HardwareStartupError,
                       match=r"0\.2 s on arm_STATUS, gripper_STATUS, bin_camera_IMAGES"):
        wait_for_first_status(station, client.get_mutable_context(), timeout_s=0.2)

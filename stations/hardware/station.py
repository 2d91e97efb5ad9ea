"""``make_hardware_station``: the station of a scenario as LCM interface systems.

What ``stations.make_station(scenario, meshcat, hardware=True)`` returns, after the Drake
course's ``MakeHardwareStation(hardware=True)``: a ``Diagram`` named ``station`` exporting the
simulated station's real ports — same names, sizes, types and units — and nothing simulated.
Per model driver and sensor of the scenario:

* ``JointPositionDriver`` ``{arm}``: ``lcmt_iiwa_command`` on ``{arm}_COMMAND`` (200 Hz),
  ``lcmt_iiwa_status`` from ``{arm}_STATUS`` (:mod:`stations.hardware.arm`);
* ``GripperDriver`` ``{g}``: ``lcmt_schunk_wsg_command`` on ``{g}_COMMAND`` (20 Hz),
  ``lcmt_schunk_wsg_status`` from ``{g}_STATUS`` (:mod:`stations.hardware.gripper`);
* force/torque sensor ``{s}``: ``lcmt_force_torque`` from ``{s}_WRENCH``;
* camera ``{c}``: ``lcmt_image_array`` from ``{c}_IMAGES``, and its pose from the scenario
  (fixed cameras) or the measured arm state (cameras on the robot).

Each driver talks on its ``lcm_bus`` (cameras on theirs, F/T sensors on ``default``), opened
from the scenario's ``lcm_buses`` (:mod:`stations.hardware.buses`). One more output exists only
in hardware mode: ``hardware_status`` (:class:`~stations.hardware.status.HardwareStatus`), which
says when a status channel has been silent for longer than its timeout.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, SceneGraph
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder

from stations.cameras import frame_by_scoped_name
from stations.drivers import GripperDriver, JointPositionDriver
from stations.hardware.arm import add_arm_interface
from stations.hardware.buses import add_lcm_buses, find_bus
from stations.hardware.camera import add_camera_interface
from stations.hardware.gripper import add_gripper_interface
from stations.hardware.kinematics import (
    MeasuredPositions,
    default_positions,
    instances_moving,
    make_kinematic_plant,
)
from stations.hardware.params import HardwareParams
from stations.hardware.receiver import LcmReceiver
from stations.hardware.status import HardwareStatusAggregator
from stations.hardware.visualization import add_measured_robot_drawing
from stations.hardware.wrench import add_wrench_interface
from stations.scenario import Scenario

HARDWARE_ONLY_PORTS = ("hardware_status",)


def make_hardware_station(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    *,
    lcm: DrakeLcmInterface | None = None,
    params: HardwareParams | None = None,
) -> Diagram:
    """The hardware-mode station of ``scenario`` (see the module docstring).

    ``lcm``, when given, replaces every bus (in-process tests share one ``memq://`` bus with
    the hardware-sim). With a ``meshcat`` the robot is drawn at its measured state.
    """
    params = params or HardwareParams()
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph()) if meshcat else None
    plant = make_kinematic_plant(scenario, scene_graph)
    buses = add_lcm_buses(scenario.lcm_buses, builder, lcm)

    receivers: list[LcmReceiver] = []
    arm_states, gripper_states = {}, {}
    for name, driver in scenario.model_drivers.items():
        bus = find_bus(buses, driver.lcm_bus, f"model_drivers.{name}")
        q0 = default_positions(plant, name)
        if isinstance(driver, JointPositionDriver):
            receiver = add_arm_interface(builder, name, q0, bus, params)
            arm_states[name] = receiver.GetOutputPort("state_estimated")
        elif isinstance(driver, GripperDriver):
            receiver = add_gripper_interface(builder, name, float(np.abs(q0).sum()),
                                             driver.default_force_limit, bus, params)
            gripper_states[name] = receiver.GetOutputPort("state_measured")
        else:  # pragma: no cover - the scenario schema admits only the two
            raise ValueError(f"model_drivers.{name}: no hardware interface for {driver}")
        receivers.append(receiver)

    for name in scenario.force_torque_sensors:
        bus = find_bus(buses, "default", f"force_torque_sensors.{name}")
        receivers.append(add_wrench_interface(builder, name, bus, params))

    measured = {plant.GetModelInstanceByName(n) for n in [*arm_states, *gripper_states]}
    moving_cameras = False
    for name, camera in scenario.cameras.items():
        moving = instances_moving(plant, frame_by_scoped_name(plant, camera.X_PB.base_frame or ""))
        if moving - measured:
            unmeasured = ", ".join(plant.GetModelInstanceName(i) for i in moving - measured)
            raise ValueError(f"cameras.{name}: its frame is moved by {unmeasured}, which no "
                             "driver of the scenario measures")
        moving_cameras |= bool(moving)
    positions = None
    if moving_cameras or meshcat is not None:
        system = builder.AddNamedSystem(
            "measured_positions", MeasuredPositions(plant, list(arm_states), list(gripper_states)))
        for name, port in [*arm_states.items()]:
            builder.Connect(port, system.GetInputPort(f"{name}.state_estimated"))
        for name, port in gripper_states.items():
            builder.Connect(port, system.GetInputPort(f"{name}.state_measured"))
        positions = system.get_output_port()

    for name, camera in scenario.cameras.items():
        bus = find_bus(buses, camera.lcm_bus, f"cameras.{name}")
        receivers.append(add_camera_interface(builder, camera, plant, positions, bus, params))

    aggregator = builder.AddNamedSystem(
        "hardware_status", HardwareStatusAggregator([r.channel for r in receivers]))
    for receiver in receivers:
        builder.Connect(receiver.GetOutputPort("status"),
                        aggregator.GetInputPort(receiver.channel))
    builder.ExportOutput(aggregator.get_output_port(), "hardware_status")

    if meshcat is not None:
        add_measured_robot_drawing(builder, plant, scene_graph, positions, meshcat)
    diagram = builder.Build()
    diagram.set_name("station")
    return diagram


def station_receivers(station: Diagram) -> list[LcmReceiver]:
    """The LCM receivers inside a hardware-mode station (empty for a simulated one)."""
    return [s for s in station.GetSystems() if isinstance(s, LcmReceiver)]

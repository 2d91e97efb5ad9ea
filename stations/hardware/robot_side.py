"""The robot's end of the LCM interface, around a *simulated* station (``laundry hardware-sim``).

The mirror image of the hardware-mode station: command receivers feed the simulated station's
inputs, status senders publish its real outputs — never its simulation-only ports — on the
same channels (:mod:`stations.hardware.channels`), at the rates of the real drivers:

* arm ``{arm}``: ``{arm}_COMMAND`` → ``{arm}.position`` (the default positions are held
  until the first command); ``{arm}.*`` → ``lcmt_iiwa_status`` on ``{arm}_STATUS`` at 200 Hz
  (or the plant's step, if longer), with Drake's ``IiwaStatusSender``;
* gripper ``{g}``: ``{g}_COMMAND`` → ``{g}.position`` / ``{g}.force_limit`` (default width
  and force limit until the first command); ``{g}.state_measured`` / ``force_measured`` →
  ``lcmt_schunk_wsg_status`` (mm) on ``{g}_STATUS`` at 20 Hz, with ``SchunkWsgStatusSender``;
* F/T sensor ``{s}``: ``{s}.wrench`` → ``lcmt_force_torque`` on ``{s}_WRENCH`` at the arm rate;
* camera ``{c}``: its images → ``lcmt_image_array`` (zlib-compressed, depth as 32F metres) on
  ``{c}_IMAGES`` at the camera's fps, with Drake's ``ImageToLcmImageArrayT``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from drake import (
    lcmt_force_torque,
    lcmt_iiwa_command,
    lcmt_iiwa_status,
    lcmt_image_array,
    lcmt_schunk_wsg_command,
    lcmt_schunk_wsg_status,
)
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import IiwaStatusSender, SchunkWsgStatusSender
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.lcm import LcmPublisherSystem
from pydrake.systems.primitives import Demultiplexer
from pydrake.systems.sensors import ImageToLcmImageArrayT, PixelType

from stations.drivers import GripperDriver, JointPositionDriver
from stations.hardware.buses import find_bus
from stations.hardware.channels import (
    command_channel,
    images_channel,
    status_channel,
    wrench_channel,
)
from stations.hardware.messages import (
    check_iiwa_command,
    check_wsg_command,
    force_torque_message,
    wsg_command,
)
from stations.hardware.params import HardwareParams
from stations.hardware.receiver import LcmReceiver
from stations.scenario import Scenario

ARM_STATUS_PERIOD_S = 0.005  # 200 Hz, as Drake's iiwa driver
GRIPPER_STATUS_PERIOD_S = 0.05  # 20 Hz, as the Schunk WSG driver


class ArmCommandReceiver(LcmReceiver):
    """An arm's commanded joint positions from ``lcmt_iiwa_command`` (``default_positions``
    until the first command; the last one is held when commands stop).

    .. pydrake_system::

        name: ArmCommandReceiver
        output_ports:
        - status
        - position
    """

    def __init__(self, channel: str, lcm: DrakeLcmInterface, default_positions: np.ndarray, *,
                 timeout_s: float, poll_period_s: float):
        n = len(default_positions)
        super().__init__(channel, lcmt_iiwa_command, lcm, lambda m: check_iiwa_command(m, n),
                         timeout_s=timeout_s, poll_period_s=poll_period_s)
        self._default = np.asarray(default_positions, dtype=float)
        self.DeclareVectorOutputPort("position", n, self._calc,
                                     prerequisites_of_calc={self.latched_ticket()})

    def _calc(self, context, output) -> None:
        msg = self.message(context)
        output.SetFromVector(self._default if msg is None else msg.joint_position)


class GripperCommandReceiver(LcmReceiver):
    """A gripper's commanded width (m) and force limit (N) from ``lcmt_schunk_wsg_command``
    (the defaults until the first command).

    .. pydrake_system::

        name: GripperCommandReceiver
        output_ports:
        - status
        - position
        - force_limit
    """

    def __init__(self, channel: str, lcm: DrakeLcmInterface, default_width_m: float,
                 default_force_limit_n: float, *, timeout_s: float, poll_period_s: float):
        super().__init__(channel, lcmt_schunk_wsg_command, lcm, check_wsg_command,
                         timeout_s=timeout_s, poll_period_s=poll_period_s)
        self._default = (float(default_width_m), float(default_force_limit_n))
        self.DeclareVectorOutputPort("position", 1, lambda c, o: o.SetFromVector(
            [self._command(c)[0]]), prerequisites_of_calc={self.latched_ticket()})
        self.DeclareVectorOutputPort("force_limit", 1, lambda c, o: o.SetFromVector(
            [self._command(c)[1]]), prerequisites_of_calc={self.latched_ticket()})

    def _command(self, context) -> tuple[float, float]:
        msg = self.message(context)
        return self._default if msg is None else wsg_command(msg)


class WrenchToForceTorque(LeafSystem):
    """A station wrench ``[τ; f]`` as an ``lcmt_force_torque`` message.

    .. pydrake_system::

        name: WrenchToForceTorque
        input_ports:
        - wrench
        output_ports:
        - lcmt_force_torque
    """

    def __init__(self):
        super().__init__()
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self.DeclareAbstractOutputPort(
            "lcmt_force_torque", lambda: AbstractValue.Make(lcmt_force_torque()), self._calc)

    def _calc(self, context, output) -> None:
        output.set_value(force_torque_message(self._wrench.Eval(context), context.get_time()))


def _publisher(builder, name, channel, lcm_type, lcm, period, cpp=True):
    return builder.AddNamedSystem(name, LcmPublisherSystem.Make(
        channel=channel, lcm_type=lcm_type, lcm=lcm, publish_period=period,
        use_cpp_serializer=cpp))


def _add_arm(builder, station, name, q0, lcm, params, status_period):
    n = len(q0)
    command = builder.AddNamedSystem(f"{name}.command_receiver", ArmCommandReceiver(
        command_channel(name), lcm, q0, timeout_s=params.status_timeout_s,
        poll_period_s=params.poll_period_s))
    builder.Connect(command.GetOutputPort("position"), station.GetInputPort(f"{name}.position"))
    sender = builder.AddNamedSystem(f"{name}.status_sender", IiwaStatusSender(n))
    split = builder.AddNamedSystem(f"{name}.split_state", Demultiplexer([n, n]))
    builder.Connect(station.GetOutputPort(f"{name}.state_estimated"), split.get_input_port())
    builder.Connect(split.get_output_port(0), sender.get_position_measured_input_port())
    builder.Connect(split.get_output_port(1), sender.get_velocity_estimated_input_port())
    builder.Connect(station.GetOutputPort(f"{name}.position_commanded"),
                    sender.get_position_commanded_input_port())
    builder.Connect(station.GetOutputPort(f"{name}.torque_commanded"),
                    sender.get_torque_commanded_input_port())
    builder.Connect(station.GetOutputPort(f"{name}.torque_external"),
                    sender.get_torque_external_input_port())
    publisher = _publisher(builder, f"{name}.status_publisher", status_channel(name),
                           lcmt_iiwa_status, lcm, status_period)
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    return command


def _add_gripper(builder, station, name, width, force, lcm, params):
    command = builder.AddNamedSystem(f"{name}.command_receiver", GripperCommandReceiver(
        command_channel(name), lcm, width, force, timeout_s=params.status_timeout_s,
        poll_period_s=params.poll_period_s))
    builder.Connect(command.GetOutputPort("position"), station.GetInputPort(f"{name}.position"))
    builder.Connect(command.GetOutputPort("force_limit"),
                    station.GetInputPort(f"{name}.force_limit"))
    sender = builder.AddNamedSystem(f"{name}.status_sender", SchunkWsgStatusSender())
    builder.Connect(station.GetOutputPort(f"{name}.state_measured"),
                    sender.get_state_input_port())
    builder.Connect(station.GetOutputPort(f"{name}.force_measured"),
                    sender.get_force_input_port())
    publisher = _publisher(builder, f"{name}.status_publisher", status_channel(name),
                           lcmt_schunk_wsg_status, lcm, GRIPPER_STATUS_PERIOD_S)
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    return command


def _add_camera(builder, station, config, lcm):
    name = config.name
    to_lcm = builder.AddNamedSystem(f"{name}.to_image_array", ImageToLcmImageArrayT(
        do_compress=True))
    for enabled, signal, pixel in ((config.rgb, "rgb_image", PixelType.kRgba8U),
                                   (config.depth, "depth_image", PixelType.kDepth32F),
                                   (config.label, "label_image", PixelType.kLabel16I)):
        if enabled:
            port = to_lcm.DeclareImageInputPort[pixel](f"{name}.{signal}")
            builder.Connect(station.GetOutputPort(f"{name}.{signal}"), port)
    publisher = _publisher(builder, f"{name}.images_publisher", images_channel(name),
                           lcmt_image_array, lcm, 1.0 / config.fps)
    builder.Connect(to_lcm.image_array_t_msg_output_port(), publisher.get_input_port())


def add_robot_side(
    builder: DiagramBuilder,
    station: Diagram,
    scenario: Scenario,
    buses: Mapping[str, DrakeLcmInterface],
    params: HardwareParams | None = None,
) -> list[LcmReceiver]:
    """Wires the simulated ``station`` (already in ``builder``) to LCM; returns the command
    receivers. ``buses`` maps bus names to open buses (:func:`buses.add_lcm_buses`)."""
    params = params or HardwareParams()
    plant = station.GetSubsystemByName("plant")
    plant_context = plant.CreateDefaultContext()
    status_period = max(ARM_STATUS_PERIOD_S, scenario.plant_config.time_step)
    receivers = []
    for name, driver in scenario.model_drivers.items():
        lcm = find_bus(buses, driver.lcm_bus, f"model_drivers.{name}")
        q0 = plant.GetPositions(plant_context, plant.GetModelInstanceByName(name))
        if isinstance(driver, JointPositionDriver):
            receivers.append(_add_arm(builder, station, name, q0, lcm, params, status_period))
        elif isinstance(driver, GripperDriver):
            receivers.append(_add_gripper(builder, station, name, float(np.abs(q0).sum()),
                                          driver.default_force_limit, lcm, params))
    for name in scenario.force_torque_sensors:
        lcm = find_bus(buses, "default", f"force_torque_sensors.{name}")
        to_message = builder.AddNamedSystem(f"{name}.to_force_torque", WrenchToForceTorque())
        builder.Connect(station.GetOutputPort(f"{name}.wrench"), to_message.get_input_port())
        publisher = _publisher(builder, f"{name}.wrench_publisher", wrench_channel(name),
                               lcmt_force_torque, lcm, status_period, cpp=False)
        builder.Connect(to_message.get_output_port(), publisher.get_input_port())
    for name, camera in scenario.cameras.items():
        _add_camera(builder, station, camera, find_bus(buses, camera.lcm_bus, f"cameras.{name}"))
    return receivers

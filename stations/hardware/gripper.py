"""The gripper's LCM interface (``GripperDriver`` instances): Schunk WSG messages.

Ports (as the simulated station's): inputs ``{g}.position`` (finger width, m) and
``{g}.force_limit`` (N); outputs ``{g}.state_measured`` ([width (m), width rate (m/s)]) and
``{g}.force_measured`` (N). On the wire the WSG messages carry millimetres: Drake's
``SchunkWsgCommandSender`` converts the command, :func:`wsg_state_measured` the status.
"""

from __future__ import annotations

import numpy as np
from drake import lcmt_schunk_wsg_command, lcmt_schunk_wsg_status
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import SchunkWsgCommandSender
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmPublisherSystem

from stations.hardware.channels import command_channel, status_channel
from stations.hardware.messages import check_wsg_status, wsg_state_measured
from stations.hardware.params import HardwareParams
from stations.hardware.receiver import LcmReceiver


class GripperStatusReceiver(LcmReceiver):
    """A gripper's measured width, rate and grip force from ``lcmt_schunk_wsg_status``.

    Before the first status: ``default_width_m`` at rest, no force.

    .. pydrake_system::

        name: GripperStatusReceiver
        output_ports:
        - status
        - state_measured
        - force_measured
    """

    def __init__(self, channel: str, lcm: DrakeLcmInterface, default_width_m: float, *,
                 timeout_s: float, poll_period_s: float):
        super().__init__(channel, lcmt_schunk_wsg_status, lcm, check_wsg_status,
                         timeout_s=timeout_s, poll_period_s=poll_period_s)
        self._default_width = float(default_width_m)
        self.DeclareVectorOutputPort("state_measured", 2, self._calc_state,
                                     prerequisites_of_calc={self.latched_ticket()})
        self.DeclareVectorOutputPort("force_measured", 1, self._calc_force,
                                     prerequisites_of_calc={self.latched_ticket()})

    def _calc_state(self, context, output) -> None:
        msg = self.message(context)
        output.SetFromVector([self._default_width, 0.0] if msg is None
                             else wsg_state_measured(msg))

    def _calc_force(self, context, output) -> None:
        msg = self.message(context)
        output.SetFromVector([0.0 if msg is None else float(msg.actual_force)])


def add_gripper_interface(builder: DiagramBuilder, name: str, default_width_m: float,
                          default_force_limit_n: float, lcm: DrakeLcmInterface,
                          params: HardwareParams) -> GripperStatusReceiver:
    """Adds gripper ``name``'s command publisher and status receiver and exports their ports."""
    sender = builder.AddNamedSystem(f"{name}.command_sender",
                                    SchunkWsgCommandSender(default_force_limit_n))
    publisher = builder.AddNamedSystem(
        f"{name}.command_publisher",
        LcmPublisherSystem.Make(channel=command_channel(name), lcm_type=lcmt_schunk_wsg_command,
                                lcm=lcm, publish_period=params.gripper_command_period_s,
                                use_cpp_serializer=True),
    )
    builder.Connect(sender.get_command_output_port(), publisher.get_input_port())
    builder.ExportInput(sender.get_position_input_port(), f"{name}.position")
    builder.ExportInput(sender.get_force_limit_input_port(), f"{name}.force_limit")
    receiver = builder.AddNamedSystem(
        f"{name}.status_receiver",
        GripperStatusReceiver(status_channel(name), lcm, default_width_m,
                              timeout_s=params.status_timeout_s,
                              poll_period_s=params.poll_period_s),
    )
    builder.ExportOutput(receiver.GetOutputPort("state_measured"), f"{name}.state_measured")
    builder.ExportOutput(receiver.GetOutputPort("force_measured"), f"{name}.force_measured")
    return receiver


def finger_positions(width_m: float, num_fingers: int) -> np.ndarray:
    """The finger joint positions of a measured width (the drivers' WSG convention:
    two fingers at ∓width/2, one moving finger at the width)."""
    if num_fingers == 2:
        return np.array([-0.5 * width_m, 0.5 * width_m])
    if num_fingers == 1:
        return np.array([width_m])
    raise ValueError(f"a gripper has 1 or 2 finger joints, not {num_fingers}")

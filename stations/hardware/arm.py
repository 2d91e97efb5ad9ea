"""The arm's LCM interface (``JointPositionDriver`` instances): position commands out,
``lcmt_iiwa_status`` in — the iiwa messages carry any number of joints.

Ports (as the simulated station's, ARCHITECTURE §5): input ``{arm}.position`` (n, rad);
outputs ``{arm}.state_estimated`` ([q; v]), ``{arm}.position_commanded``,
``{arm}.torque_commanded`` and ``{arm}.torque_external`` (N·m).
"""

from __future__ import annotations

import functools

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import IiwaCommandSender, IiwaControlMode
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmPublisherSystem

from stations.hardware.channels import command_channel, status_channel
from stations.hardware.messages import ArmStatus, arm_status, check_iiwa_status
from stations.hardware.params import HardwareParams
from stations.hardware.receiver import LcmReceiver

ARM_OUTPUTS = ("state_estimated", "position_commanded", "torque_commanded", "torque_external")


class ArmStatusReceiver(LcmReceiver):
    """An arm's measured state from ``lcmt_iiwa_status`` with exactly ``num_joints`` joints.

    Before the first status the outputs hold ``default_positions`` at rest (and zero
    torques); ``status`` says nothing has arrived.

    .. pydrake_system::

        name: ArmStatusReceiver
        output_ports:
        - status
        - state_estimated
        - position_commanded
        - torque_commanded
        - torque_external
    """

    def __init__(self, channel: str, lcm: DrakeLcmInterface, default_positions: np.ndarray, *,
                 timeout_s: float, poll_period_s: float):
        n = len(default_positions)
        super().__init__(channel, lcmt_iiwa_status, lcm, lambda m: check_iiwa_status(m, n),
                         timeout_s=timeout_s, poll_period_s=poll_period_s)
        q0 = np.asarray(default_positions, dtype=float)
        self._default = ArmStatus(np.concatenate([q0, np.zeros(n)]), q0, np.zeros(n),
                                  np.zeros(n))
        for name in ARM_OUTPUTS:
            self.DeclareVectorOutputPort(
                name, len(getattr(self._default, name)), functools.partial(self._calc, name),
                prerequisites_of_calc={self.latched_ticket()},
            )

    def _calc(self, name: str, context, output) -> None:
        msg = self.message(context)
        status = self._default if msg is None else arm_status(msg)
        output.SetFromVector(getattr(status, name))


def add_arm_interface(builder: DiagramBuilder, name: str, default_positions: np.ndarray,
                      lcm: DrakeLcmInterface, params: HardwareParams) -> ArmStatusReceiver:
    """Adds arm ``name``'s command publisher and status receiver and exports their ports."""
    n = len(default_positions)
    sender = builder.AddNamedSystem(f"{name}.command_sender",
                                    IiwaCommandSender(n, IiwaControlMode.kPositionOnly))
    publisher = builder.AddNamedSystem(
        f"{name}.command_publisher",
        LcmPublisherSystem.Make(channel=command_channel(name), lcm_type=lcmt_iiwa_command,
                                lcm=lcm, publish_period=params.arm_command_period_s,
                                use_cpp_serializer=True),
    )
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    builder.ExportInput(sender.get_position_input_port(), f"{name}.position")
    receiver = builder.AddNamedSystem(
        f"{name}.status_receiver",
        ArmStatusReceiver(status_channel(name), lcm, default_positions,
                          timeout_s=params.status_timeout_s, poll_period_s=params.poll_period_s),
    )
    for output in ARM_OUTPUTS:
        builder.ExportOutput(receiver.GetOutputPort(output), f"{name}.{output}")
    return receiver

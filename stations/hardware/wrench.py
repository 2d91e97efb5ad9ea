"""The wrist force/torque sensor's LCM interface: ``lcmt_force_torque`` in.

Port (as the simulated station's): ``{s}.wrench`` = ``[τx, τy, τz, fx, fy, fz]`` (N·m, N),
the wrench the tool exerts on the sensor, in the sensor frame. F/T sensors use the scenario's
``default`` bus.
"""

from __future__ import annotations

import numpy as np
from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import DiagramBuilder

from stations.hardware.channels import wrench_channel
from stations.hardware.messages import check_force_torque, wrench
from stations.hardware.params import HardwareParams
from stations.hardware.receiver import LcmReceiver


class WrenchReceiver(LcmReceiver):
    """A wrist F/T reading from ``lcmt_force_torque``; NaN before the first and while the
    channel is stale (older than its timeout), so that a force controller faults on it
    instead of pressing on a reading it cannot trust.

    .. pydrake_system::

        name: WrenchReceiver
        output_ports:
        - status
        - wrench
    """

    def __init__(self, channel: str, lcm: DrakeLcmInterface, *, timeout_s: float,
                 poll_period_s: float):
        super().__init__(channel, lcmt_force_torque, lcm, check_force_torque,
                         timeout_s=timeout_s, poll_period_s=poll_period_s)
        self.DeclareVectorOutputPort("wrench", 6, self._calc,
                                     prerequisites_of_calc={self.latched_ticket(),
                                                            self.time_ticket()})

    def _calc(self, context, output) -> None:
        msg = self.message(context)
        if msg is None or self.channel_status(context).stale:
            output.SetFromVector(np.full(6, np.nan))
        else:
            output.SetFromVector(wrench(msg))


def add_wrench_interface(builder: DiagramBuilder, name: str, lcm: DrakeLcmInterface,
                         params: HardwareParams) -> WrenchReceiver:
    """Adds sensor ``name``'s receiver and exports ``{name}.wrench``."""
    receiver = builder.AddNamedSystem(
        f"{name}.wrench_receiver",
        WrenchReceiver(wrench_channel(name), lcm, timeout_s=params.status_timeout_s,
                       poll_period_s=params.poll_period_s),
    )
    builder.ExportOutput(receiver.GetOutputPort("wrench"), f"{name}.wrench")
    return receiver

"""Hardware mode: the station's real ports over LCM, and the robot's end of that interface.

``stations.station.make_station(scenario, meshcat, hardware=True)`` builds
:func:`make_hardware_station`; ``laundry hardware-sim`` (``diagrams/hardware_sim.py``) puts
:func:`add_robot_side` around a simulated station. Channels: :mod:`.channels`; buses:
:mod:`.buses`; start-up: :func:`wait_for_first_status`; faults: the ``hardware_status`` port
(:class:`HardwareStatus`) and receivers that log and drop malformed messages.
"""

from stations.hardware.buses import DEFAULT_HARDWARE_LCM_URL, add_lcm_buses, hardware_lcm_url
from stations.hardware.channels import (
    command_channel,
    images_channel,
    status_channel,
    wrench_channel,
)
from stations.hardware.params import HardwareParams
from stations.hardware.robot_side import add_robot_side
from stations.hardware.startup import (
    HardwareStartupError,
    measured_initial_positions,
    stop_when_stale,
    wait_for_first_status,
)
from stations.hardware.station import (
    HARDWARE_ONLY_PORTS,
    make_hardware_station,
    station_receivers,
)
from stations.hardware.status import ChannelStatus, HardwareStatus

__all__ = [
    "DEFAULT_HARDWARE_LCM_URL",
    "HARDWARE_ONLY_PORTS",
    "ChannelStatus",
    "HardwareParams",
    "HardwareStartupError",
    "HardwareStatus",
    "add_lcm_buses",
    "add_robot_side",
    "command_channel",
    "hardware_lcm_url",
    "images_channel",
    "make_hardware_station",
    "measured_initial_positions",
    "station_receivers",
    "status_channel",
    "stop_when_stale",
    "wait_for_first_status",
    "wrench_channel",
]

"""Start-up in hardware mode: wait for the robot's first status, then seed the commands.

ARCHITECTURE §8: "On start-up in hardware mode, read the measured state first and seed every
command source from it." A task diagram does, after building its simulator::

    context = simulator.get_mutable_context()
    if hardware:
        seeds = wait_for_first_status(station, context)   # raises on timeout
    else:
        seeds = measured_initial_positions(station, context)
    # seeds["arm"] (n joint positions), seeds["gripper"] ([width]): initial commands

and then simulates at real-time rate (``simulator.set_target_realtime_rate(1)``), stopping
when ``station.hardware_status`` says ``stale``, e.g. with :func:`stop_when_stale`: the
simulation (and with it the command stream) stops and the robot holds its last command.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, EventStatus

from stations.hardware.camera import ImageArrayReceiver
from stations.hardware.station import station_receivers


class HardwareStartupError(TimeoutError):
    """Some status channel delivered nothing within the start-up timeout."""


def measured_initial_positions(station: Diagram, context: Context) -> dict[str, np.ndarray]:
    """The measured value of every command input ``{name}.position`` of ``station``, by
    ``name``: an arm's joint positions (rad) from ``{name}.state_estimated``, a gripper's
    finger width ``[w]`` (m) from ``{name}.state_measured``. For simulated and hardware-mode
    stations alike; ``context`` is the root context (or the station's own, when it is root).
    """
    station_context = station.GetMyContextFromRoot(context)
    seeds = {}
    for i in range(station.num_input_ports()):
        port = station.get_input_port(i)
        name, _, signal = port.get_name().rpartition(".")
        if signal != "position":
            continue
        for measured in (f"{name}.state_estimated", f"{name}.state_measured"):
            if station.HasOutputPort(measured):
                value = station.GetOutputPort(measured).Eval(station_context)
                seeds[name] = np.array(value[:port.size()], dtype=float)
                break
    return seeds


def wait_for_first_status(
    station: Diagram,
    context: Context,
    timeout_s: float = 10.0,
    *,
    include_cameras: bool = True,
) -> dict[str, np.ndarray]:
    """Pumps a hardware-mode ``station``'s LCM buses until every status channel (and, with
    ``include_cameras``, every camera) has delivered a good message, latches the messages
    into ``context`` (the root context) and returns :func:`measured_initial_positions`.

    Raises :class:`HardwareStartupError` naming the channels that never delivered.
    """
    receivers = station_receivers(station)
    if not receivers:
        raise ValueError("wait_for_first_status: the station has no LCM receivers "
                         "(not a hardware-mode station)")
    awaited = [r for r in receivers if include_cameras or not isinstance(r, ImageArrayReceiver)]
    buses = list({id(r.lcm): r.lcm for r in receivers}.values())
    deadline = time.monotonic() + timeout_s
    while missing := [r.channel for r in awaited if not r.has_message()]:
        if time.monotonic() >= deadline:
            raise HardwareStartupError(
                f"no message within {timeout_s:g} s on {', '.join(missing)} (is the robot's "
                "driver, or `laundry hardware-sim`, running on the same LCM URL?)")
        for bus in buses:
            bus.HandleSubscriptions(10)
    for receiver in receivers:
        receiver.latch(receiver.GetMyMutableContextFromRoot(context))
    return measured_initial_positions(station, context)


def stop_when_stale(simulator: Simulator, station: Diagram) -> None:
    """Makes ``simulator`` stop as soon as ``station``'s ``hardware_status`` is stale.

    A simulator monitor: ``AdvanceTo`` then returns early with a ``SimulatorStatus`` whose
    ``reason()`` is ``kReachedTerminationCondition`` and whose ``message()`` names the
    silent channels (``HardwareStatus.reason()``). Replaces any monitor already set.
    """
    port = station.GetOutputPort("hardware_status")

    def monitor(root_context) -> EventStatus:
        status = port.Eval(station.GetMyContextFromRoot(root_context))
        if status.stale:
            return EventStatus.ReachedTermination(station, "stale hardware status: "
                                                  + status.reason())
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)

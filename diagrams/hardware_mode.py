"""A task diagram in hardware mode: the same diagram, its station the LCM interface.

ARCHITECTURE §8 and issue #8. ``laundry run TASK --hardware`` builds the task's diagram
around ``make_station(scenario, meshcat, hardware=True)`` instead of the simulated station
(:func:`add_task_station`), and then, before the first step (:func:`start_task`):

1. waits — up to ``HardwareMode.startup_timeout_s``, else :class:`HardwareStartupError`
   naming the silent channels — until every status channel and camera has delivered, and
   latches those messages into the context;
2. initializes the simulator: every command source seeds itself from the measured state in
   its initialization event (the sequencers and the force controller hold the measured arm
   configuration until their first plan);
3. paces the diagram at ``realtime_rate`` (1 on a real robot; a slower stand-in such as
   ``laundry hardware-sim`` of a cloth scene may need both ends at the rate it achieves);
4. stops it as soon as ``hardware_status`` is stale: :func:`advance_to` then raises
   :class:`HardwareStaleError` with the stale-status message, the task's command stream ends
   and the robot holds its last command.

Scoring against ground truth (``cloth.ground_truth``, ``cloth.positions`` ...) exists only in
simulation: a task asks :func:`has_ground_truth` and reports what its own perception saw.
"""

from __future__ import annotations

import dataclasses as dc
import sys

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder

from stations.hardware import (
    HardwareParams,
    HardwareStartupError,
    stop_when_stale,
    wait_for_first_status,
)
from stations.scenario import Scenario
from stations.station import make_station

__all__ = [
    "HardwareMode",
    "HardwareStaleError",
    "HardwareStartupError",
    "add_task_station",
    "advance_to",
    "has_ground_truth",
    "start_task",
]


@dc.dataclass(frozen=True)
class HardwareMode:
    """How a task diagram runs against the robot (see the module docstring).

    ``lcm`` replaces every bus of the scenario (in-process tests share a ``memq://`` bus
    with the hardware-sim); ``params`` the interface's rates and timeouts.
    """

    startup_timeout_s: float = 10.0
    realtime_rate: float = 1.0
    lcm: DrakeLcmInterface | None = None
    params: HardwareParams | None = None

    def __post_init__(self) -> None:
        if not self.startup_timeout_s > 0:
            raise ValueError(f"hardware start-up timeout {self.startup_timeout_s}: must be > 0")
        if not self.realtime_rate > 0:
            raise ValueError(f"--realtime-rate {self.realtime_rate}: must be > 0 in hardware "
                             "mode (the robot runs on the wall clock)")


class HardwareStaleError(RuntimeError):
    """The robot's status went stale mid-run: the task stopped, the robot holds position."""


def add_task_station(builder: DiagramBuilder, scenario: Scenario, meshcat: Meshcat | None,
                     hardware: HardwareMode | None) -> Diagram:
    """The station of a task diagram, named ``station``: simulated (``hardware`` None) or
    the hardware interface with the same real ports."""
    if hardware is None:
        station = make_station(scenario, meshcat)
    else:
        station = make_station(scenario, meshcat, hardware=True, lcm=hardware.lcm,
                               hardware_params=hardware.params)
    return builder.AddNamedSystem("station", station)


def start_task(simulator: Simulator, station: Diagram, hardware: HardwareMode | None) -> None:
    """Initializes ``simulator`` of a task diagram (in hardware mode: steps 1–4 of the
    module docstring; raises :class:`HardwareStartupError` on start-up timeout)."""
    if hardware is not None:
        seeds = wait_for_first_status(station, simulator.get_mutable_context(),
                                      hardware.startup_timeout_s)
        simulator.set_target_realtime_rate(hardware.realtime_rate)
        stop_when_stale(simulator, station)
        measured = "; ".join(f"{name} {np.array2string(q, precision=3)}"
                             for name, q in seeds.items())
        print(f"laundry: hardware: every status channel delivered; measured {measured}; "
              f"running at real-time rate {hardware.realtime_rate:g}", file=sys.stderr,
              flush=True)
    simulator.Initialize()


def advance_to(simulator: Simulator, time_s: float) -> None:
    """``simulator.AdvanceTo(time_s)``; raises :class:`HardwareStaleError` (with the stale
    channels) when the hardware status went stale on the way."""
    status = simulator.AdvanceTo(time_s)
    if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
        raise HardwareStaleError(f"{status.message()} at t = "
                              f"{simulator.get_context().get_time():.3f} s; the task stopped "
                              "and the robot holds its last command")


def has_ground_truth(station: Diagram) -> bool:
    """The station is simulated and has the cloth's ground truth (sim-only scoring)."""
    return station.HasOutputPort("cloth.ground_truth")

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
4. stops it as soon as ``hardware_status`` is stale: :meth:`TaskClock.advance_to` raises
   :class:`HardwareStaleError` with the stale-status message, the task's command stream ends
   and the robot holds its last command.

Scoring against ground truth (``cloth.ground_truth``, ``cloth.positions`` ...) exists only in
simulation: a task asks :func:`has_ground_truth` and reports what its own perception saw.
"""

from __future__ import annotations

import dataclasses as dc
import sys
import time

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

__all__ = ["HardwareMode", "HardwareStaleError", "HardwareStartupError", "TaskClock",
           "add_task_station", "has_ground_truth", "start_task"]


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


def start_task(simulator: Simulator, station: Diagram, hardware: HardwareMode | None
               ) -> TaskClock:
    """Initializes ``simulator`` of a task diagram (in hardware mode: steps 1–4 of the
    module docstring; raises :class:`HardwareStartupError` on start-up timeout) and returns
    the clock to advance it with."""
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
    return TaskClock(simulator, hardware)


class TaskClock:
    """Advances a task diagram; in hardware mode on the wall clock.

    A task step that blocks (a perception taking seconds of wall time) must not make the
    diagram race to catch up afterwards: the robot's messages keep arriving at their wall
    rate, and a diagram running faster than real time would see them as stale. So in
    hardware mode the diagram advances in ``SLICE_S`` steps, and whenever it has fallen more
    than ``MAX_LAG_S`` of diagram time behind the wall clock it drops the lag (Drake's
    ``Simulator.ResetStatistics`` restarts its real-time pacing): diagram time pauses while a
    step blocks. ``paused_s`` is the diagram time given up that way.
    """

    SLICE_S = 0.02
    MAX_LAG_S = 0.05

    def __init__(self, simulator: Simulator, hardware: HardwareMode | None):
        self._simulator = simulator
        self._hardware = hardware
        self.paused_s = 0.0
        self._restart()

    def _restart(self) -> None:
        self._t0 = self._simulator.get_context().get_time()
        self._wall0 = time.perf_counter()

    def advance_to(self, time_s: float) -> None:
        """``simulator.AdvanceTo(time_s)``; raises :class:`HardwareStaleError` (naming the
        stale channels) when the hardware status went stale on the way."""
        if self._hardware is None:
            self._simulator.AdvanceTo(time_s)
            return
        context = self._simulator.get_context()
        while context.get_time() < time_s:
            status = self._simulator.AdvanceTo(min(time_s, context.get_time() + self.SLICE_S))
            if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                raise HardwareStaleError(
                    f"{status.message()} at t = {context.get_time():.3f} s; the task stopped "
                    "and the robot holds its last command")
            lag = ((time.perf_counter() - self._wall0) * self._hardware.realtime_rate
                   - (context.get_time() - self._t0))
            if lag > self.MAX_LAG_S:
                self.paused_s += lag
                self._simulator.ResetStatistics()
                self._restart()


def has_ground_truth(station: Diagram) -> bool:
    """The station is simulated and has the cloth's ground truth (sim-only scoring)."""
    return station.HasOutputPort("cloth.ground_truth")

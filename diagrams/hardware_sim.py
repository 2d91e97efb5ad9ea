"""``laundry hardware-sim``: the simulated station behind the hardware LCM interface.

A stand-in for the real robot on one machine (ARCHITECTURE §8), after Drake's
``examples/hardware_sim``: it simulates the whole station of a scenario — plant, drivers,
cloth, cameras — obeys the commands that a hardware-mode station publishes and publishes the
status, wrench and image messages it listens to (``stations/hardware/robot_side.py``), at
real-time rate. Before the first command arrives every arm and gripper holds its default
position. Nothing simulation-only goes on the wire.

    laundry hardware-sim --scenario-file models/scenarios/ironing.scenarios.yaml \\
        --scenario-name default [--scenario-text YAML] [--duration T]

The buses are the scenario's ``lcm_buses``; the default ``memq://null`` means LCM's default
URL ``udpm://239.255.76.67:7667?ttl=0`` (this machine only).
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import logging
import math
import sys
import time
from pathlib import Path

from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcmInterface, DrakeLcmParams
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmBuses

from diagrams.runner import RunTiming, make_simulator
from stations.hardware import HardwareParams, add_lcm_buses, add_robot_side, hardware_lcm_url
from stations.hardware.channels import (
    command_channel,
    images_channel,
    status_channel,
    wrench_channel,
)
from stations.scenario import Scenario, load_scenario
from stations.station import make_station

logger = logging.getLogger(__name__)


def make_hardware_sim(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    *,
    lcm: DrakeLcmInterface | None = None,
    params: HardwareParams | None = None,
) -> Diagram:
    """The simulated station of ``scenario`` wired to LCM, as a ``Diagram`` named
    ``hardware_sim`` (its ``station`` subsystem is the simulated station). ``lcm`` replaces
    every bus (in-process tests)."""
    builder = DiagramBuilder()
    # The simulated station itself stays off LCM: only the robot side talks.
    offline = {name: DrakeLcmParams(lcm_url=LcmBuses.kLcmUrlMemqNull)
               for name in scenario.lcm_buses}
    station = builder.AddSystem(make_station(dc.replace(scenario, lcm_buses=offline), meshcat))
    buses = add_lcm_buses(scenario.lcm_buses, builder, lcm)
    add_robot_side(builder, station, scenario, buses, params)
    diagram = builder.Build()
    diagram.set_name("hardware_sim")
    return diagram


def channel_summary(scenario: Scenario) -> str:
    """One line naming what the hardware-sim listens to and publishes, per bus URL."""
    subscribed = [command_channel(n) for n in scenario.model_drivers]
    published = [status_channel(n) for n in scenario.model_drivers]
    published += [wrench_channel(n) for n in scenario.force_torque_sensors]
    published += [images_channel(n) for n in scenario.cameras]
    urls = sorted({hardware_lcm_url(p) for p in scenario.lcm_buses.values()})
    return (f"listening to {', '.join(subscribed) or 'nothing'}; publishing "
            f"{', '.join(published) or 'nothing'}; on {', '.join(urls)}")


def run_hardware_sim(
    scenario: Scenario,
    duration_s: float = math.inf,
    *,
    meshcat: Meshcat | None = None,
    lcm: DrakeLcmInterface | None = None,
    realtime_rate: float = 1.0,
) -> RunTiming:
    """Builds and runs the hardware-sim for ``duration_s`` of simulated time (until
    interrupted, by default) at ``realtime_rate`` (0: as fast as possible)."""
    diagram = make_hardware_sim(scenario, meshcat, lcm=lcm)
    simulator: Simulator = make_simulator(diagram, scenario)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_context()
    simulator.Initialize()
    logger.info("hardware-sim: %s", channel_summary(scenario))
    start = time.perf_counter()
    try:
        while context.get_time() < duration_s:
            simulator.AdvanceTo(min(duration_s, context.get_time() + 1.0))
    except KeyboardInterrupt:
        logger.info("hardware-sim: interrupted at t = %.3f s", context.get_time())
    return RunTiming(context.get_time(), time.perf_counter() - start)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``laundry hardware-sim`` options."""
    parser.add_argument("--scenario-file", type=Path, required=True)
    parser.add_argument("--scenario-name", default="default")
    parser.add_argument("--scenario-text", default="{}", help="YAML overrides of the scenario "
                        "(e.g. its lcm_buses)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated seconds to run (default: until interrupted)")
    parser.add_argument("--realtime-rate", type=float, default=1.0,
                        help="target real-time rate (default 1; 0 = as fast as possible)")
    parser.add_argument("--meshcat", action="store_true", help="show the simulation in Meshcat")


def run_command(args: argparse.Namespace) -> dict:
    """``laundry hardware-sim``: runs until ``--duration`` or Ctrl-C; returns its timing."""
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration {args.duration}: must be > 0")
    if not args.realtime_rate >= 0:
        raise ValueError(f"--realtime-rate {args.realtime_rate}: must be >= 0")
    scenario = load_scenario(filename=args.scenario_file, scenario_name=args.scenario_name,
                             scenario_text=args.scenario_text)
    meshcat = Meshcat() if args.meshcat else None
    print(f"laundry hardware-sim: {args.scenario_name}: {channel_summary(scenario)}",
          file=sys.stderr, flush=True)
    timing = run_hardware_sim(scenario, math.inf if args.duration is None else args.duration,
                              meshcat=meshcat, realtime_rate=args.realtime_rate)
    return {"command": "hardware-sim", "scenario": args.scenario_name, **timing.as_metrics()}

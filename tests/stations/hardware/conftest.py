"""Helpers: a hardware-mode station and the hardware-sim sharing one in-process bus."""

from __future__ import annotations

import itertools

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from diagrams.hardware_sim import make_hardware_sim
from stations.scenario import load_scenario, scenario_file
from stations.station import make_station

_urls = itertools.count()


def memq_lcm() -> DrakeLcm:
    """A fresh in-process bus."""
    return DrakeLcm(f"memq://hardware_test_{next(_urls)}")


def scenario(task: str, name: str = "default", cameras: tuple[str, ...] | None = ()):
    """A bundled scenario without garments; only the named ``cameras`` (None: all)."""
    result = load_scenario(filename=scenario_file(task), scenario_name=name)
    result.garments = []
    if cameras is not None:
        result.cameras = {k: v for k, v in result.cameras.items() if k in cameras}
        result.depth_noise = {k: v for k, v in result.depth_noise.items() if k in cameras}
    return result


def sim_station(hardware_sim):
    return hardware_sim.GetSubsystemByName("station")


def default_positions(hardware_sim, instance: str) -> np.ndarray:
    plant = sim_station(hardware_sim).GetSubsystemByName("plant")
    return plant.GetPositions(plant.CreateDefaultContext(), plant.GetModelInstanceByName(instance))


class Pair:
    """One diagram holding the hardware-sim and a hardware-mode station on one memq bus, the
    station's command inputs fed by constant sources (``commands``: input name → value)."""

    def __init__(self, scenario_, commands: dict[str, np.ndarray]):
        lcm = memq_lcm()
        builder = DiagramBuilder()
        self.sim = builder.AddSystem(make_hardware_sim(scenario_, lcm=lcm))
        self.station = builder.AddSystem(make_station(scenario_, hardware=True, lcm=lcm))
        for name, value in commands.items():
            source = builder.AddSystem(ConstantVectorSource(np.atleast_1d(value)))
            builder.Connect(source.get_output_port(), self.station.GetInputPort(name))
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()

    def hardware(self, port: str):
        """A hardware-mode station output, as the task would read it."""
        return self.station.GetOutputPort(port).Eval(self.station.GetMyContextFromRoot(
            self.context))

    def simulated(self, port: str):
        """The simulated station's own output (ground truth for the comparison)."""
        station = sim_station(self.sim)
        return station.GetOutputPort(port).Eval(station.GetMyContextFromRoot(self.context))

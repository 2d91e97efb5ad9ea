"""What every ``laundry run TASK`` shares: the simulator, its timing, and run outputs.

Each run writes into its output folder ``metrics.json`` (always with ``task``, ``seed``,
``sim_time_s``, ``wall_time_s``, ``real_time_factor``), ``replay.html`` and one PNG per
camera image (ARCHITECTURE §10).
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram

from stations.scenario import Scenario


@dataclass
class RunTiming:
    """Simulated and wall-clock time of one simulation."""

    sim_time_s: float
    wall_time_s: float

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def as_metrics(self) -> dict:
        return {
            "sim_time_s": round(self.sim_time_s, 6),
            "wall_time_s": round(self.wall_time_s, 4),
            "real_time_factor": round(self.real_time_factor, 4),
        }


@dataclass
class RunOutputs:
    """Where a run's files go."""

    out_dir: Path
    files: list[Path] = field(default_factory=list)

    def write_metrics(self, metrics: dict) -> Path:
        path = self.out_dir / "metrics.json"
        self.out_dir.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(metrics, indent=2) + "\n")
        self.files.append(path)
        return path


def make_simulator(diagram: Diagram, scenario: Scenario) -> Simulator:
    """A simulator for ``diagram`` with the scenario's ``simulator_config`` applied."""
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    return simulator


def wait_for_meshcat_viewer(meshcat, live: bool) -> None:
    """After a live (``--meshcat``) run on a terminal, keeps the server up until Enter."""
    if live and sys.stdin.isatty():
        input(f"Meshcat still serves {meshcat.web_url()} (replay: Open Controls → Animation); "
              "press Enter to exit. ")

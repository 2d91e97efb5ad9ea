"""The planning model of a station: the scenario's rigid world as its own plant.

Task planners (IK, collision checks) run on this model, never on the simulated plant inside
the station, so the same task diagram runs against hardware. It holds the scenario's
directives (arms, tools, furniture) at their default positions — no drivers, cameras, cloth
or LCM — in a Drake ``RobotDiagram`` (plant + scene graph, for collision queries).
"""

from __future__ import annotations

from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.planning import RobotDiagram, RobotDiagramBuilder

from stations.packages import make_parser
from stations.scenario import Scenario


def make_planning_model(scenario: Scenario) -> RobotDiagram:
    """The scenario's directives in a finalized ``RobotDiagram`` (``.plant()``,
    ``.scene_graph()``), with the scenario's plant time step 0 (a continuous model: only
    kinematics and geometry are used)."""
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                           make_parser(plant))
    plant.Finalize()
    return builder.Build()

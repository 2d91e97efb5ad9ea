"""The washer-loading task diagram.

Today: the station and a scripted reach — the arm moves its gripper from the home pose to a
pre-entry point on the drum axis, into the drum and back out, with the gripper open. The
targets come from the washer model's ``drum_opening_center`` frame and the joint positions
from Drake's inverse kinematics (:mod:`systems.planning.tool_ik`); no perception yet.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from diagrams.camera_pictures import write_camera_pictures
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, make_simulator, simulate, wait_for_meshcat_viewer
from diagrams.task_run import RunOptions
from stations.scenario import Scenario
from stations.station import make_station, station_plant
from systems.planning.tool_ik import solve_tool_ik

PRE_ENTRY_DISTANCE_M = 0.15  # in front of the door, on the drum axis
ENTRY_DEPTH_M = 0.10  # past the door plane, inside the drum
OPEN_WIDTH_M = 0.08
GRIP_FORCE_LIMIT_N = 40.0


@dataclass(frozen=True)
class ScriptedReach:
    """Joint-space knots of the reach and their times."""

    times_s: np.ndarray
    q_knots: np.ndarray  # (num_knots, num_arm_joints)

    def trajectory(self) -> PiecewisePolynomial:
        return PiecewisePolynomial.CubicShapePreserving(self.times_s, self.q_knots.T, True)


def plan_scripted_reach(station: Diagram, duration_s: float) -> ScriptedReach:
    """Home → pre-entry → inside the drum → pre-entry → home, spread over ``duration_s``."""
    plant = station_plant(station)
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    X_WO = plant.CalcRelativeTransform(
        context, plant.world_frame(),
        plant.GetFrameByName("drum_opening_center", plant.GetModelInstanceByName("washer")),
    )
    axis_out = X_WO.rotation().col(0)  # +x of the opening frame points out of the washer
    q_home = plant.GetPositions(context, arm)
    knots = [q_home]
    for p_WT in (
        X_WO.translation() + PRE_ENTRY_DISTANCE_M * axis_out,
        X_WO.translation() - ENTRY_DEPTH_M * axis_out,
    ):
        plant.SetPositions(context, arm, knots[-1])
        result = solve_tool_ik(plant, context, arm, tcp, p_WT, -axis_out)
        if not result.success:
            raise RuntimeError(f"scripted reach: no IK solution for {p_WT}: {result.reason}")
        knots.append(result.q)
    knots += [knots[1], q_home]
    fractions = np.array([0.0, 0.3, 0.5, 0.7, 1.0])
    return ScriptedReach(fractions * duration_s, np.array(knots))


def build_washer_loading(
    scenario: Scenario, meshcat: Meshcat | None = None
) -> tuple[Diagram, Diagram, ScriptedReach]:
    """The task diagram (station + reach trajectory + open gripper), the station, the plan."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", make_station(scenario, meshcat))
    reach = plan_scripted_reach(station, scenario.simulation_duration)
    q_source = builder.AddNamedSystem("reach", TrajectorySource(reach.trajectory()))
    builder.Connect(q_source.get_output_port(), station.GetInputPort("arm.position"))
    width = builder.AddNamedSystem("gripper_width", ConstantVectorSource([OPEN_WIDTH_M]))
    builder.Connect(width.get_output_port(), station.GetInputPort("gripper.position"))
    force = builder.AddNamedSystem("gripper_force", ConstantVectorSource([GRIP_FORCE_LIMIT_N]))
    builder.Connect(force.get_output_port(), station.GetInputPort("gripper.force_limit"))
    diagram = builder.Build()
    diagram.set_name("washer_loading")
    return diagram, station, reach


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run washer-loading``: the scripted reach, its replay and camera pictures."""
    if options.episodes != 1:
        raise ValueError(f"--episodes {options.episodes}: washer-loading runs one episode")
    if options.garments is not None:
        raise ValueError("--garments: the scripted reach takes the scenario's garments")
    meshcat = make_meshcat()
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    build_start = time.perf_counter()
    diagram, station, _ = build_washer_loading(scenario, meshcat)
    build_s = time.perf_counter() - build_start
    simulator = make_simulator(diagram, scenario)
    if options.meshcat:
        simulator.set_target_realtime_rate(1.0)
    start_recording(meshcat, live=options.meshcat)
    timing = simulate(simulator, scenario.simulation_duration, progress=options.progress,
                      label=options.task)
    out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    station_context = station.GetMyContextFromRoot(simulator.get_context())
    out.files += write_camera_pictures(station, station_context, out.out_dir)
    garments = sum(g.count for g in scenario.garments)
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    return {
        **timing.as_metrics(),
        "build_time_s": round(build_s, 4),
        "mode": "scripted_reach",
        "garments": garments,  # the scripted reach loads none of them
        "attempts": 0,
        "complete": 0,
        "partial": 0,
        "fell": 0,
        "recoveries": 0,
        "garments_left": garments,
        "all_loaded": garments == 0,
    }

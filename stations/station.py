"""``make_station``: the station diagram of a scenario.

The plant is built the way Drake's ``examples/hardware_sim/hardware_sim.py`` builds it:
``AddMultibodyPlant`` → ``ProcessModelDirectives`` → ``Finalize`` → ``ApplyLcmBusConfig`` →
drivers → sensors and cameras → ``ApplyVisualizationConfig`` (only with a Meshcat). The
simulator settings (``scenario.simulator_config``) are applied by whoever simulates the
diagram (:func:`stations.simulate.make_simulator`).
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.lcm import DrakeLcmInterface
from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import ApplyLcmBusConfig
from pydrake.visualization import ApplyVisualizationConfig

from stations.cameras import add_camera
from stations.cloth_setup import add_cloth
from stations.depth_noise import DepthNoiseParams
from stations.drivers import (
    GripperDriver,
    JointPositionDriver,
    apply_gripper_driver,
    apply_joint_position_driver,
)
from stations.hardware import HARDWARE_ONLY_PORTS, HardwareParams, make_hardware_station
from stations.packages import make_parser
from stations.scenario import DepthNoiseConfig, Scenario
from stations.wrench import WeldReactionWrench, find_weld_to

SIM_ONLY_PORTS = ("body_poses", "query_object", "contact_results", "plant_state")
__all__ = ["HARDWARE_ONLY_PORTS", "SIM_ONLY_PORTS", "depth_noise_params", "hold_default_commands",
           "make_station", "station_plant"]


def make_station(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    *,
    hardware: bool = False,
    lcm: DrakeLcmInterface | None = None,
    hardware_params: HardwareParams | None = None,
) -> Diagram:
    """The station of ``scenario`` as a ``Diagram`` named ``station``.

    Exported ports (ARCHITECTURE §5), all SI units:

    * per joint-driven instance ``{arm}`` (``JointPositionDriver``): input ``{arm}.position``;
      outputs ``{arm}.state_estimated`` ([q; v]), ``{arm}.position_commanded``,
      ``{arm}.torque_commanded``, ``{arm}.torque_external`` (contact torques);
    * per gripper ``{g}`` (``GripperDriver``): inputs ``{g}.position`` (finger width, m) and
      ``{g}.force_limit`` (N); outputs ``{g}.state_measured`` ([width, width rate]) and
      ``{g}.force_measured``;
    * per force/torque sensor ``{s}``: ``{s}.wrench`` ([τ; f] on the sensor, sensor frame);
    * per camera ``{c}``: ``{c}.rgb_image``, ``{c}.depth_image`` (32F, m), ``{c}.label_image``,
      ``{c}.body_pose_in_world``.

    Simulation-only ports (for benchmarks scoring against ground truth, never for the
    algorithms): ``body_poses``, ``query_object``, ``contact_results``, ``plant_state``, and
    with garments ``cloth.positions``, ``cloth.attached``, ``cloth.ground_truth``.

    ``hardware=True`` returns the same real ports (none of the simulation-only ones) served
    by LCM interface systems and nothing simulated, plus the hardware-only
    ``hardware_status`` (``stations.hardware.make_hardware_station``): ``lcm`` then replaces
    every bus of the scenario (in-process tests), ``hardware_params`` sets rates and
    timeouts. Both are errors without ``hardware=True``.
    """
    if hardware:
        return make_hardware_station(scenario, meshcat, lcm=lcm, params=hardware_params)
    if lcm is not None or hardware_params is not None:
        raise ValueError("make_station: lcm and hardware_params apply to hardware=True only")
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    models = ProcessModelDirectives(
        ModelDirectives(directives=scenario.directives), plant, make_parser(plant)
    )
    plant.Finalize()
    lcm_buses = ApplyLcmBusConfig(scenario.lcm_buses, builder)

    model_paths = {info.model_name: info.model_path for info in models}
    for name, driver in scenario.model_drivers.items():
        if isinstance(driver, JointPositionDriver):
            apply_joint_position_driver(name, driver, plant, model_paths[name], builder)
        elif isinstance(driver, GripperDriver):
            apply_gripper_driver(name, driver, plant, builder)

    grippers = [n for n, d in scenario.model_drivers.items() if isinstance(d, GripperDriver)]
    add_cloth(builder, scenario, plant, scene_graph, grippers, meshcat)

    for name, sensor in scenario.force_torque_sensors.items():
        ft = builder.AddNamedSystem(
            f"{name}.ft_sensor", WeldReactionWrench(plant, find_weld_to(plant, sensor.child_frame))
        )
        builder.Connect(plant.get_reaction_forces_output_port(), ft.get_input_port())
        builder.ExportOutput(ft.get_output_port(), f"{name}.wrench")

    for i, (name, camera) in enumerate(scenario.cameras.items()):
        noise = depth_noise_params(scenario.depth_noise.get(name))
        add_camera(builder, camera, plant, scene_graph, noise, seed=scenario.random_seed + i)

    if meshcat is not None:
        ApplyVisualizationConfig(scenario.visualization, builder, lcm_buses=lcm_buses,
                                 meshcat=meshcat)

    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    diagram = builder.Build()
    diagram.set_name("station")
    return diagram


def depth_noise_params(config: DepthNoiseConfig | None) -> DepthNoiseParams | None:
    """The noise parameters of a scenario's ``depth_noise`` entry (None: ideal depth)."""
    if config is None or not config.enabled:
        return None
    return DepthNoiseParams.for_sensor(config.sensor)


def hold_default_commands(station: Diagram, context, force_limit_n: float = 40.0) -> None:
    """Fixes every command input of ``station``: arms at their default joint positions,
    grippers at their default finger width (Σ|q| of the finger joints) and ``force_limit_n``.

    For tests, benchmarks and a station that should simply stand still.
    """
    plant = station_plant(station)
    plant_context = plant.CreateDefaultContext()
    for i in range(station.num_input_ports()):
        port = station.get_input_port(i)
        instance, _, signal = port.get_name().rpartition(".")
        q = plant.GetPositions(plant_context, plant.GetModelInstanceByName(instance))
        if signal == "position":
            port.FixValue(context, q if port.size() == len(q) else [float(np.abs(q).sum())])
        elif signal == "force_limit":
            port.FixValue(context, [force_limit_n])


def station_plant(station: Diagram) -> MultibodyPlant:
    """The ``MultibodyPlant`` inside a simulated station (for sim-only scoring and tests)."""
    return station.GetSubsystemByName("plant")

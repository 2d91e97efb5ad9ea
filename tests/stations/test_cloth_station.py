"""The cloth inside the station: rendered by the cameras, held and released by grippers."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from stations.cameras import camera_info
from stations.scenario import ScenarioError, load_scenario, scenario_file
from stations.station import hold_default_commands, make_station
from systems.cloth.cloth_system import CLOTH_LABEL_BASE


def _station(task, name, garments, cameras=()):
    scenario = load_scenario(filename=scenario_file(task), scenario_name=name)
    scenario.garments = load_scenario(scenario_text=f"{{garments: [{garments}]}}").garments
    scenario.cameras = {c: scenario.cameras[c] for c in cameras}
    scenario.depth_noise = {c: n for c, n in scenario.depth_noise.items() if c in cameras}
    return scenario, make_station(scenario)


def test_depth_camera_sees_the_cloth_and_labels_separate_garments():
    scenario, station = _station("washer_loading", "ideal_depth",
                                 "{kind: towel, placement: basket, count: 2}",
                                 cameras=("overhead_camera",))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    simulator.AdvanceTo(0.15)
    config = scenario.cameras["overhead_camera"]
    depth = np.asarray(station.GetOutputPort("overhead_camera.depth_image").Eval(context).data)
    labels = np.asarray(station.GetOutputPort("overhead_camera.label_image").Eval(context).data)
    depth, labels = depth[..., 0], labels[..., 0]
    truth = station.GetOutputPort("cloth.ground_truth").Eval(context)
    assert {CLOTH_LABEL_BASE, CLOTH_LABEL_BASE + 1} <= set(np.unique(labels).tolist())

    info = camera_info(config)
    X_WC = config.X_PB.GetDeterministicValue().GetAsMatrix4()
    rows, cols = np.nonzero(labels >= CLOTH_LABEL_BASE)
    z = depth[rows, cols]
    p_C = np.column_stack([(cols + 0.5 - info.center_x()) * z / info.focal_x(),
                           (rows + 0.5 - info.center_y()) * z / info.focal_y(), z])
    p_W = p_C @ X_WC[:3, :3].T + X_WC[:3, 3]
    # The camera sees the top layer: the highest particle within a particle spacing in the
    # horizontal plane, plus half the cloth thickness (the top of the rendered shell).
    xy = np.linalg.norm(p_W[::7, None, :2] - truth.positions[None, :, :2], axis=2)
    thickness = station.GetSubsystemByName("cloth").model.thickness.max()
    z = np.where(xy < 0.012, truth.positions[None, :, 2], -np.inf).max(axis=1)
    seen = np.isfinite(z)
    assert seen.mean() > 0.95
    height_error = p_W[::7, 2][seen] - (z[seen] + 0.5 * thickness)
    assert np.median(np.abs(height_error)) < 0.004
    assert np.percentile(np.abs(height_error), 90) < 0.01
    garment_of_pixel = labels[rows, cols][::7] - CLOTH_LABEL_BASE
    top = np.argmax(np.where(xy < 0.012, truth.positions[None, :, 2], -np.inf), axis=1)
    assert np.mean(truth.garment_id[top][seen] == garment_of_pixel[seen]) > 0.9


def test_hanging_towel_is_held_and_falls_when_the_gripper_opens():
    _, station = _station("contour_tracing", "default",
                          "{kind: osawa_rectangle, placement: hanging, gripper: hanging_gripper}")
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    simulator.AdvanceTo(0.5)
    attached = station.GetOutputPort("cloth.attached").Eval(context)["hanging_gripper"]
    held = station.GetOutputPort("cloth.ground_truth").Eval(context).positions
    assert len(attached) > 0
    station.GetInputPort("hanging_gripper.position").FixValue(context, [0.1])
    simulator.AdvanceTo(1.0)
    assert len(station.GetOutputPort("cloth.attached").Eval(context)["hanging_gripper"]) == 0
    fallen = station.GetOutputPort("cloth.ground_truth").Eval(context).positions
    assert fallen[:, 2].mean() < held[:, 2].mean() - 0.3


def test_unknown_garment_is_named():
    with pytest.raises(ScenarioError, match=r"garments\[0\]\.kind.*sock"):
        load_scenario(filename=scenario_file("washer_loading"), scenario_name="default",
                      scenario_text="{garments: [{kind: sock}]}")


def test_cloth_thrown_through_the_real_washer_door_ends_in_the_drum():
    """The washer model's own collision geometry (from the scene graph) holds the cloth."""
    from stations.cloth_setup import default_collider_poses
    from stations.station import station_plant
    from systems.cloth.garments import GARMENTS
    from systems.cloth.model import build_model
    from systems.cloth.scene_graph_colliders import colliders_from_scene_graph
    from systems.cloth.solver import step
    from systems.cloth.state import ClothParams, ClothState

    _, station = _station("washer_loading", "default", "", cameras=())
    plant = station_plant(station)
    scene_graph = station.GetSubsystemByName("scene_graph")
    scene = colliders_from_scene_graph(scene_graph.model_inspector())
    X_WS = default_collider_poses(plant, scene_graph, scene.geometry_ids)
    X_WO = plant.GetFrameByName("drum_opening_center", plant.GetModelInstanceByName("washer")
                                ).CalcPoseInWorld(plant.CreateDefaultContext())
    into = -X_WO.rotation().col(0)  # +x of the opening frame points out of the washer
    model = build_model([GARMENTS["osawa_rectangle"]])
    start = (model.mesh.rest_positions - model.mesh.rest_positions.mean(axis=0)
             + X_WO.translation() - 0.2 * into)
    state = ClothState.at_rest(model, start)
    state = ClothState(state.positions, np.tile(2.0 * into + [0, 0, 0.4], (model.n_particles, 1)),
                       state.rest_length, state.rest_angle)
    for _ in range(150):
        state = step(model, state, ClothParams(), scene.colliders, X_WS, 0.01).state
    p_O = (state.positions - X_WO.translation()) @ X_WO.rotation().matrix()
    assert np.all(p_O[:, 0] < 0.0), "every particle is past the door plane"
    # The drum wall is 24 flat staves tangent to the Ø 0.50 m cylinder: between staves the
    # wall lies up to 0.25 (1/cos 7.5° − 1) ≈ 2 mm further out, plus half the cloth thickness.
    assert np.all(np.hypot(p_O[:, 1], p_O[:, 2]) < 0.255), "and inside the drum's wall"
    centre_O = X_WO.inverse() @ plant.GetFrameByName(
        "drum_center", plant.GetModelInstanceByName("washer")).CalcPoseInWorld(
        plant.CreateDefaultContext()).translation()
    assert np.all(p_O[:, 0] > 2 * centre_O[0] - 0.005), "and in front of its back wall"


def test_closing_the_gripper_pinches_the_cloth_between_its_fingers_and_opening_releases():
    """ClothSystem's own close/open detection, from the finger frames in the scene graph."""
    from dataclasses import replace

    from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
    from pydrake.multibody.plant import AddMultibodyPlant
    from pydrake.systems.framework import DiagramBuilder

    from stations.cloth_setup import cloth_grippers, default_collider_poses
    from stations.drivers import GripperDriver, apply_gripper_driver
    from stations.packages import make_parser
    from systems.cloth.cloth_system import ClothSystem
    from systems.cloth.garments import GARMENTS
    from systems.cloth.scene_graph_colliders import colliders_from_scene_graph
    from systems.cloth.scenes import hang_by_corner

    scenario = load_scenario(scenario_text="""{
      directives: [
        {add_model: {name: gripper, file: package://laundry_station/grippers/parallel_gripper.sdf,
          default_joint_positions: {left_finger_sliding_joint: [-0.04],
                                    right_finger_sliding_joint: [0.04]}}},
        {add_weld: {parent: world, child: gripper::mount,
          X_PC: {translation: [0, 0, 1.0], rotation: !Rpy {deg: [180, 0, 0]}}}}]}""")
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                           make_parser(plant))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])  # the cloth floats
    plant.Finalize()
    apply_gripper_driver("gripper", GripperDriver(), plant, builder)
    (gripper,) = cloth_grippers(plant, scene_graph, ["gripper"])
    scene_colliders = colliders_from_scene_graph(scene_graph.model_inspector())
    X_WS = default_collider_poses(plant, scene_graph, scene_colliders.geometry_ids)
    X_WG = (plant.EvalBodyPoseInWorld(plant.CreateDefaultContext(),
                                      plant.GetBodyFromFrameId(gripper.body_frame))
            .GetAsMatrix4() @ gripper.X_BG)
    params = replace(hang_by_corner(GARMENTS["osawa_rectangle"], X_WG, scene_colliders.colliders,
                                    X_WS, settle_s=0.0).params, gravity_m_s2=(0.0, 0.0, 0.0))
    scene = hang_by_corner(GARMENTS["osawa_rectangle"], X_WG, scene_colliders.colliders, X_WS,
                           settle_s=0.0, params=params)
    cloth = builder.AddSystem(ClothSystem(scene.model, scene.state, params, scene_graph,
                                          grippers=(gripper,)))  # no initial pinch
    builder.Connect(scene_graph.get_query_output_port(), cloth.GetInputPort("query_object"))
    builder.Connect(plant.get_contact_results_output_port(),
                    cloth.GetInputPort("contact_results"))
    builder.Connect(cloth.GetOutputPort("configuration"),
                    scene_graph.get_source_configuration_port(cloth.source_id))
    builder.ConnectInput("gripper.force_limit", cloth.GetInputPort("gripper.grip_force"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.GetInputPort("gripper.force_limit").FixValue(context, [40.0])
    command = diagram.GetInputPort("gripper.position")
    command.FixValue(context, [0.08])
    simulator.AdvanceTo(0.2)
    attached = cloth.GetOutputPort("attached")
    assert len(attached.Eval(cloth.GetMyContextFromRoot(context))["gripper"]) == 0, "open"
    command.FixValue(context, [0.0])
    simulator.AdvanceTo(1.0)
    pinched = attached.Eval(cloth.GetMyContextFromRoot(context))["gripper"]
    assert len(pinched) > 0, "closing caught the cloth between the pads"
    command.FixValue(context, [0.08])
    simulator.AdvanceTo(1.8)
    assert len(attached.Eval(cloth.GetMyContextFromRoot(context))["gripper"]) == 0, "released"


PRESS_DEPTH_M = 0.05


def test_iron_pressed_on_the_board_flattens_the_wrinkle_under_it():
    """The iron's real contact force with the board (from the plant) drives the ironing."""
    from systems.planning.tool_ik import solve_tool_ik

    _, station = _station("ironing", "default", "{kind: towel, placement: board, "
                                 "wrinkles: 1}", cameras=())
    plant = station.GetSubsystemByName("plant")
    plant_context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    sole = plant.GetFrameByName("soleplate", plant.GetModelInstanceByName("iron"))
    top = plant.GetFrameByName("top_center", plant.GetModelInstanceByName("board")
                               ).CalcPoseInWorld(plant_context).translation()
    truth0 = station.GetOutputPort("cloth.ground_truth").Eval(station.CreateDefaultContext())
    ridge = truth0.wrinkle_field > 0.05
    assert ridge.any(), "the generated garment has a wrinkle"
    centre = truth0.positions[ridge].mean(axis=0)
    # Command the soleplate into the board over the wrinkle: the arm's PD presses it.
    target = np.array([centre[0], centre[1], top[2] - PRESS_DEPTH_M])
    ik = solve_tool_ik(plant, plant_context, arm, sole, target, [0, 0, -1.0],
                       angle_tolerance_rad=np.radians(1.0))
    assert ik.success, ik.reason
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    station.GetInputPort("arm.position").FixValue(context, ik.q)
    simulator.AdvanceTo(2.0)
    truth = station.GetOutputPort("cloth.ground_truth").Eval(context)
    X_WI = sole.CalcPoseInWorld(plant.GetMyContextFromRoot(context))
    p_I = (truth.positions - X_WI.translation()) @ X_WI.rotation().matrix()
    # Well inside the 0.25 x 0.12 m footprint: every bending constraint around these
    # particles lies under the soleplate.
    under = (np.abs(p_I[:, 0]) < 0.08) & (np.abs(p_I[:, 1]) < 0.03)
    assert (ridge & under).any()
    flat = truth.wrinkle_field[ridge & under] < 1e-6
    assert flat.mean() > 0.8, f"only {flat.mean():.0%} of the ironed ridge was heat-set"
    beyond = (np.abs(p_I[:, 0]) > 0.16) | (np.abs(p_I[:, 1]) > 0.09)  # clear of the footprint
    elsewhere = ridge & beyond
    assert (truth.wrinkle_field[elsewhere] > 0.05).any(), "the ridge away from the iron stays"
    heights = truth.positions[:, 2] - top[2]
    assert heights[ridge & under].max() < 0.01

"""The scenario's garments: generate the cloth scene and wire the cloth model into a station.

``garments`` entries of a scenario name a garment of the cloth library
(``systems.cloth.garments.GARMENTS``), how many, and where they start:

* ``basket``: dropped into the laundry basket and settled (``drop_into_basket``);
* ``table``: laid flat on the table with ``folds`` folds (``lay_flat``), centred on the
  table's ``garment_center`` frame if the scenario adds one (an ``add_frame`` directive),
  else on its ``top_center``;
* ``crumpled``: dropped crumpled onto the table and settled (``drop_on_table``, as the
  collar dataset's drops; several garments pile up), around the table's ``top_center``;
* ``board``: flat on the ironing board with ``wrinkles`` ridges (``wrinkled_on_board``);
* ``hanging``: held by one corner in the closed ``gripper`` (``hang_by_corner``);
* ``drum``: dropped inside the washer's drum and settled (``drop_into_drum``);
* ``door_rim``: hanging over the door's lower lip, part inside the drum and part down the
  front face (``hang_over_door_rim``);
* ``floor``: dropped on the floor in front of the washer and settled (``drop_on_floor``).

Everything the cloth touches or is held by is read from the plant and scene graph: the
colliders from the proximity geometry, the basket opening from the basket's ``rim_inner_*``
frames, surfaces from ``top_center`` frames, gripper pads from the fingers' ``*pad*`` boxes
and the cloth grasp frame from each gripper's ``pinch`` frame; the washer's opening and drum
from its ``drum_opening_center`` and ``drum_center`` frames, and the floor's height from the
``floor`` model's body frame (its top face).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.yaml import yaml_dump_typed
from pydrake.geometry import Box, Meshcat, SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint
from pydrake.systems.framework import DiagramBuilder

from stations.scenario import ClothPinchConfig, GarmentConfig, Scenario
from systems.cloth.cloth_meshcat import ClothMeshcatVisualizer
from systems.cloth.cloth_system import ClothGripper, ClothIron, ClothSystem
from systems.cloth.colliders import Colliders
from systems.cloth.garments import GARMENTS, GarmentSpec
from systems.cloth.grasp import GripperGeometry
from systems.cloth.ironing import Soleplate
from systems.cloth.scene_graph_colliders import colliders_from_scene_graph
from systems.cloth.scenes import (
    Scene,
    drop_into_basket,
    drop_on_table,
    hang_by_corner,
    lay_flat,
    wrinkled_on_board,
)
from systems.cloth.washer_scenes import (
    WasherOpening,
    drop_into_drum,
    drop_on_floor,
    hang_over_door_rim,
)

# Where a fallen garment lands (placement ``floor``): this far in front of the washer's front
# face (along the drum axis, m), and this far to either side of the axis at most.
FLOOR_DISTANCE_M = (0.15, 0.25)
FLOOR_SIDEWAYS_M = 0.12


@dataclass(frozen=True)
class ClothWiring:
    """The cloth system of a station and the scene it started from."""

    cloth: ClothSystem
    scene: Scene


def garment_specs(garments: list[GarmentConfig]) -> list[GarmentSpec]:
    """The library specs of the scenario's garment entries (``count`` copies each); the
    entries were validated with the scenario (``stations.scenario.validate_scenario``)."""
    return [GARMENTS[g.kind] for g in garments for _ in range(g.count)]


def _frame_pose(plant: MultibodyPlant, context, model: str, frame: str) -> RigidTransform:
    if not plant.HasModelInstanceNamed(model):
        raise ValueError(f"garments need a model named '{model}' in the directives")
    return plant.GetFrameByName(frame, plant.GetModelInstanceByName(model)).CalcPoseInWorld(
        context)


def default_collider_poses(plant: MultibodyPlant, scene_graph: SceneGraph, geometry_ids
                           ) -> np.ndarray:
    """(S, 4, 4) collider poses in the plant's default configuration (for scene set-up)."""
    context = plant.CreateDefaultContext()
    inspector = scene_graph.model_inspector()
    X = np.empty((len(geometry_ids), 4, 4))
    for k, gid in enumerate(geometry_ids):
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(gid))
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        X[k] = (X_WB @ inspector.GetPoseInFrame(gid)).GetAsMatrix4()
    return X


def _pad_box(plant: MultibodyPlant, scene_graph: SceneGraph, body) -> Box:
    inspector = scene_graph.model_inspector()
    for gid in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(gid)
        if "pad" in inspector.GetName(gid) and isinstance(shape, Box):
            return shape
    raise ValueError(f"gripper finger '{body.scoped_name()}' has no '*pad*' collision box")


def cloth_grippers(plant: MultibodyPlant, scene_graph: SceneGraph, names: list[str],
                   pinch_configs: dict[str, ClothPinchConfig] | None = None
                   ) -> tuple[ClothGripper, ...]:
    """The cloth's view of each gripper: pinch frame, finger frames, pad size, opening, and
    the pad clearance of ``pinch_configs[name]`` (default `ClothPinchConfig`)."""
    pinch_configs = pinch_configs or {}
    grippers = []
    for name in names:
        instance = plant.GetModelInstanceByName(name)
        pinch = plant.GetFrameByName("pinch", instance)
        joints = [plant.get_joint(j) for j in plant.GetJointIndices(instance)
                  if isinstance(plant.get_joint(j), PrismaticJoint)]
        fingers = [j.child_body() for j in joints]
        pad = _pad_box(plant, scene_graph, fingers[0])
        stroke = sum(float(j.position_upper_limits()[0] - j.position_lower_limits()[0])
                     for j in joints)
        grippers.append(ClothGripper(
            name=name,
            body_frame=plant.GetBodyFrameIdOrThrow(pinch.body().index()),
            X_BG=pinch.GetFixedPoseInBodyFrame().GetAsMatrix4(),
            finger_frames=tuple(plant.GetBodyFrameIdOrThrow(b.index()) for b in fingers),
            geometry=GripperGeometry(
                pad_width_m=pad.depth(), pad_length_m=pad.height(), max_opening_m=stroke,
                pad_clearance_m=pinch_configs.get(name, ClothPinchConfig()).pad_clearance_m),
        ))
    return tuple(grippers)


def cloth_iron(plant: MultibodyPlant, scene_graph: SceneGraph) -> ClothIron | None:
    """The iron and board, if the station has both."""
    if not (plant.HasModelInstanceNamed("iron") and plant.HasModelInstanceNamed("board")):
        return None
    context = plant.CreateDefaultContext()
    sole = plant.GetFrameByName("soleplate", plant.GetModelInstanceByName("iron"))
    inspector = scene_graph.model_inspector()
    boxes = [inspector.GetShape(g) for g in plant.GetCollisionGeometriesForBody(sole.body())
             if "soleplate" in inspector.GetName(g)]
    if not boxes or not isinstance(boxes[0], Box):
        raise ValueError("iron: no 'soleplate' collision box on the iron body")
    flip = RigidTransform(RotationMatrix.MakeXRotation(np.pi))  # cloth I: +z away from board
    return ClothIron(
        body_frame=plant.GetBodyFrameIdOrThrow(sole.body().index()),
        X_BI=(sole.GetFixedPoseInBodyFrame() @ flip).GetAsMatrix4(),
        X_WB=_frame_pose(plant, context, "board", "top_center").GetAsMatrix4(),
        body_index=int(sole.body().index()),
        soleplate=Soleplate(length_m=boxes[0].width(), width_m=boxes[0].depth()),
    )


_SCENE_CACHE: dict[str, Scene] = {}
SCENE_CACHE_SIZE = 4


def generate_scene(scenario: Scenario, plant: MultibodyPlant, colliders: Colliders,
                   X_WS: np.ndarray, grippers: tuple[ClothGripper, ...]) -> Scene:
    """The initial cloth of the scenario's garments, settled where they start.

    The scene is a pure function of the scenario (its directives give the plant, colliders
    and grippers; its garments and seed the cloth), so the last ``SCENE_CACHE_SIZE`` scenes
    are kept, keyed by the scenario's YAML: building the same scenario's station again (one
    episode tried with several methods) does not settle the pile again.
    """
    key = yaml_dump_typed(scenario)
    if key not in _SCENE_CACHE:
        if len(_SCENE_CACHE) >= SCENE_CACHE_SIZE:
            del _SCENE_CACHE[next(iter(_SCENE_CACHE))]
        _SCENE_CACHE[key] = _generate_scene(scenario, plant, colliders, X_WS, grippers)
    return _SCENE_CACHE[key]


def _generate_scene(scenario: Scenario, plant: MultibodyPlant, colliders: Colliders,
                    X_WS: np.ndarray, grippers: tuple[ClothGripper, ...]) -> Scene:
    specs = garment_specs(scenario.garments)
    first = scenario.garments[0]
    seed = scenario.random_seed
    context = plant.CreateDefaultContext()
    if first.placement == "basket":
        lo = _frame_pose(plant, context, "basket", "rim_inner_min").translation()
        hi = _frame_pose(plant, context, "basket", "rim_inner_max").translation()
        return drop_into_basket(specs, colliders, X_WS, 0.5 * (lo + hi), np.abs(hi - lo)[:2],
                                seed=seed)
    if first.placement == "crumpled":
        top = _frame_pose(plant, context, "table", "top_center").translation()
        return drop_on_table(specs, colliders, X_WS, float(top[2]), top[:2], seed=seed)
    if len(specs) != 1:
        raise ValueError(f"garments: placement '{first.placement}' takes one garment")
    if first.placement == "table":
        table = plant.GetModelInstanceByName("table") if plant.HasModelInstanceNamed(
            "table") else None
        frame = ("garment_center" if table is not None
                 and plant.HasFrameNamed("garment_center", table) else "top_center")
        top = _frame_pose(plant, context, "table", frame).translation()
        return lay_flat(specs[0], top[2], top[:2], folds=first.folds, seed=seed,
                        colliders=colliders, X_WS=X_WS)
    if first.placement == "board":
        X_WB = _frame_pose(plant, context, "board", "top_center")
        yaw = float(np.arctan2(X_WB.rotation().matrix()[1, 0], X_WB.rotation().matrix()[0, 0]))
        return wrinkled_on_board(specs[0], X_WB.translation()[2], X_WB.translation()[:2],
                                 first.wrinkles, seed=seed, yaw_rad=yaw, colliders=colliders,
                                 X_WS=X_WS)
    if first.placement in ("drum", "door_rim", "floor"):
        return _washer_scene(first.placement, specs[0], plant, context, colliders, X_WS, seed)
    names = [g.name for g in grippers]
    if first.gripper not in names:
        raise ValueError(f"garments[0].gripper: '{first.gripper}' is not a gripper of the "
                         f"station (grippers: {', '.join(names) or 'none'})")
    k = names.index(first.gripper)
    X_WG = _gripper_pose_at_default(plant, grippers[k])
    scene = hang_by_corner(specs[0], X_WG, colliders, X_WS, seed=seed,
                           gripper=grippers[k].geometry)
    return Scene(scene.model, scene.state, scene.params, scene.ground_truth,
                 tuple(_with_frame(p, k) for p in scene.pinches))


def washer_opening(plant: MultibodyPlant, context) -> WasherOpening:
    """The ``washer`` model's opening and drum from its ``drum_opening_center`` and
    ``drum_center`` frames."""
    return WasherOpening(
        X_WO=_frame_pose(plant, context, "washer", "drum_opening_center").GetAsMatrix4(),
        p_WD=_frame_pose(plant, context, "washer", "drum_center").translation())


def _washer_scene(placement: str, spec: GarmentSpec, plant: MultibodyPlant, context,
                  colliders: Colliders, X_WS: np.ndarray, seed: int) -> Scene:
    washer = washer_opening(plant, context)
    if placement == "drum":
        return drop_into_drum(spec, colliders, X_WS, washer, seed=seed)
    if placement == "door_rim":
        return hang_over_door_rim(spec, colliders, X_WS, washer, seed=seed)
    floor_z = _frame_pose(plant, context, "floor", "floor").translation()[2]
    rng = np.random.default_rng([seed, 7])  # its own stream: the scene's draws stay as they are
    ahead = rng.uniform(*FLOOR_DISTANCE_M)
    sideways = rng.uniform(-FLOOR_SIDEWAYS_M, FLOOR_SIDEWAYS_M)
    centre = washer.to_W(np.array([[ahead, sideways, 0.0]]))[0]
    return drop_on_floor(spec, colliders, X_WS, floor_z, centre[:2], seed=seed, spread_m=0.0)


def _with_frame(pinch, frame: int):
    return replace(pinch, frame=frame)


def _gripper_pose_at_default(plant: MultibodyPlant, gripper: ClothGripper) -> np.ndarray:
    context = plant.CreateDefaultContext()
    body = plant.GetBodyFromFrameId(gripper.body_frame)
    return plant.EvalBodyPoseInWorld(context, body).GetAsMatrix4() @ gripper.X_BG


def add_cloth(builder: DiagramBuilder, scenario: Scenario, plant: MultibodyPlant,
              scene_graph: SceneGraph, gripper_names: list[str], meshcat: Meshcat | None
              ) -> ClothWiring | None:
    """Adds the scenario's garments to a station being built (None when it has none).

    Exports the simulation-only ports ``cloth.positions`` (3N), ``cloth.attached`` (pinched
    particle indices per gripper) and ``cloth.ground_truth`` (`ClothGroundTruth`).
    """
    if not scenario.garments:
        return None
    scene_colliders = colliders_from_scene_graph(scene_graph.model_inspector())
    X_WS = default_collider_poses(plant, scene_graph, scene_colliders.geometry_ids)
    grippers = cloth_grippers(plant, scene_graph, gripper_names, scenario.cloth_pinch)
    scene = generate_scene(scenario, plant, scene_colliders.colliders, X_WS, grippers)
    cloth = builder.AddNamedSystem("cloth", ClothSystem(
        scene.model, scene.state, scene.params, scene_graph, grippers=grippers,
        iron=cloth_iron(plant, scene_graph), time_step=scenario.cloth_time_step,
        initial_pinches=scene.pinches, scene_truth=scene.ground_truth))
    builder.Connect(scene_graph.get_query_output_port(), cloth.GetInputPort("query_object"))
    builder.Connect(plant.get_contact_results_output_port(),
                    cloth.GetInputPort("contact_results"))
    builder.Connect(cloth.GetOutputPort("configuration"),
                    scene_graph.get_source_configuration_port(cloth.source_id))
    for g in grippers:
        builder.ConnectInput(f"{g.name}.force_limit", cloth.GetInputPort(f"{g.name}.grip_force"))
    for port in ("positions", "attached", "ground_truth"):
        builder.ExportOutput(cloth.GetOutputPort(port), f"cloth.{port}")
    if meshcat is not None:
        drawer = builder.AddNamedSystem("cloth_meshcat", ClothMeshcatVisualizer(
            meshcat, scene.model, cloth.shells, record=True))
        builder.Connect(cloth.GetOutputPort("positions"), drawer.get_input_port())
    return ClothWiring(cloth, scene)

"""Meshcat in hardware mode: the kinematic plant drawn at the measured robot state."""

from __future__ import annotations

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.rendering import MultibodyPositionToGeometryPose


def add_measured_robot_drawing(builder: DiagramBuilder, plant: MultibodyPlant,
                               scene_graph: SceneGraph, positions: OutputPort,
                               meshcat: Meshcat) -> None:
    """Poses ``plant``'s geometry in ``scene_graph`` from ``positions`` and draws it."""
    to_pose = builder.AddNamedSystem("measured_geometry_pose",
                                     MultibodyPositionToGeometryPose(plant))
    builder.Connect(positions, to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(),
                    scene_graph.get_source_pose_port(plant.get_source_id()))
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                   MeshcatVisualizerParams(prefix="measured"))

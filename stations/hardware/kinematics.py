"""The hardware station's model of the robot: kinematics only, driven by measured states.

A hardware station simulates nothing, but a camera on a robot link still needs its pose
``X_WB``, and Meshcat still draws the robot: both come from a plant of the scenario's
directives (no drivers, cameras, cloth or LCM) posed by the measured arm and gripper states.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import LeafSystem

from stations.drivers import joint_indices
from stations.hardware.gripper import finger_positions
from stations.packages import make_parser
from stations.scenario import Scenario


def make_kinematic_plant(scenario: Scenario, scene_graph: SceneGraph | None = None
                         ) -> MultibodyPlant:
    """The scenario's directives in a finalized continuous plant (registered with
    ``scene_graph`` when one is given, for drawing)."""
    plant = MultibodyPlant(time_step=0.0)
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                           make_parser(plant))
    plant.Finalize()
    return plant


def instances_moving(plant: MultibodyPlant, frame: Frame) -> set[ModelInstanceIndex]:
    """The model instances whose joints move ``frame`` relative to the world."""
    body = frame.body().index()
    moving = set()
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        if joint.num_velocities() > 0 and body in plant.GetBodiesKinematicallyAffectedBy([j]):
            moving.add(joint.model_instance())
    return moving


class MeasuredPositions(LeafSystem):
    """The kinematic plant's generalized positions from the measured states: each arm's
    ``{arm}.state_estimated`` (its q), each gripper's ``{g}.state_measured`` (its width, as
    finger positions); every other joint stays at its default.

    .. pydrake_system::

        name: MeasuredPositions
        input_ports:
        - <arm>.state_estimated (one per arm)
        - <gripper>.state_measured (one per gripper)
        output_ports:
        - positions
    """

    def __init__(self, plant: MultibodyPlant, arms: list[str], grippers: list[str]):
        super().__init__()
        self._plant = plant
        self._q0 = plant.GetPositions(plant.CreateDefaultContext())
        self._arms = []
        for name in arms:
            instance = plant.GetModelInstanceByName(name)
            n = plant.num_positions(instance)
            self._arms.append((instance, n, self.DeclareVectorInputPort(
                f"{name}.state_estimated", 2 * n)))
        self._grippers = []
        for name in grippers:
            instance = plant.GetModelInstanceByName(name)
            fingers = len(joint_indices(plant, instance))
            self._grippers.append((instance, fingers, self.DeclareVectorInputPort(
                f"{name}.state_measured", 2)))
        self.DeclareVectorOutputPort("positions", len(self._q0), self._calc)

    def _calc(self, context, output) -> None:
        q = self._q0.copy()
        for instance, n, port in self._arms:
            self._plant.SetPositionsInArray(instance, port.Eval(context)[:n], q)
        for instance, fingers, port in self._grippers:
            width = port.Eval(context)[0]
            self._plant.SetPositionsInArray(instance, finger_positions(width, fingers), q)
        output.SetFromVector(q)


class FramePose(LeafSystem):
    """``X_WB = X_WP · X_PB``: the pose of a frame B fixed at ``X_PB`` in plant frame P,
    with the plant at the ``positions`` input.

    .. pydrake_system::

        name: FramePose
        input_ports:
        - positions
        output_ports:
        - pose
    """

    def __init__(self, plant: MultibodyPlant, parent: Frame, X_PB: RigidTransform):
        super().__init__()
        self._plant = plant
        self._parent = parent
        self._X_PB = X_PB
        self._plant_context = plant.CreateDefaultContext()  # scratch
        self._positions = self.DeclareVectorInputPort("positions", plant.num_positions())
        self.DeclareAbstractOutputPort("pose", lambda: AbstractValue.Make(RigidTransform()),
                                       self._calc)

    def _calc(self, context, output) -> None:
        self._plant.SetPositions(self._plant_context, self._positions.Eval(context))
        X_WP = self._parent.CalcPoseInWorld(self._plant_context)
        output.set_value(X_WP @ self._X_PB)


def default_pose(plant: MultibodyPlant, parent: Frame, X_PB: RigidTransform) -> RigidTransform:
    """``X_WB`` with the plant at its default positions."""
    return parent.CalcPoseInWorld(plant.CreateDefaultContext()) @ X_PB


def default_positions(plant: MultibodyPlant, name: str) -> np.ndarray:
    """Model instance ``name``'s default joint positions."""
    return plant.GetPositions(plant.CreateDefaultContext(), plant.GetModelInstanceByName(name))

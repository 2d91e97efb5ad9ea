"""Simulated drivers: what stands between a station's command ports and the plant's actuators.

Two driver kinds, chosen per model instance in a scenario's ``model_drivers`` map:

* :class:`JointPositionDriver` — joint-space inverse dynamics (``InverseDynamicsController``)
  tracking commanded joint positions, for the arms and the hanging hand's fingertip rotator.
  The controller's model is the instance's own model file re-parsed into a separate plant,
  welded where it is welded in the station, with everything the instance carries (gripper,
  iron, ...) lumped into one rigid payload at its last link: the controller plant is kept
  alive inside the diagram, as in the Drake course's ``MakeHardwareStation``.
* :class:`GripperDriver` — Drake's ``SchunkWsgPositionController`` on a gripper with one or
  two prismatic finger joints (Schunk WSG sign convention: width = q_right − q_left).

Ports (``{name}`` is the model instance): joint drivers export input ``{name}.position`` and
outputs ``{name}.state_estimated``, ``{name}.position_commanded``, ``{name}.torque_commanded``,
``{name}.torque_external``; gripper drivers export inputs ``{name}.position`` (finger width, m),
``{name}.force_limit`` (N) and outputs ``{name}.state_measured`` ([width, width rate]),
``{name}.force_measured`` (N).
"""


import dataclasses as dc

import numpy as np
from pydrake.manipulation import (
    MakeMultibodyForceToWsgForceSystem,
    MakeMultibodyStateToWsgStateSystem,
    SchunkWsgPositionController,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex, ModelInstanceIndex
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, StateInterpolatorWithDiscreteDerivative


@dc.dataclass
class JointPositionDriver:
    """Inverse-dynamics joint position tracking.

    Empty gain lists mean the defaults: ``kp = 100``, ``kd = 2 sqrt(kp)`` (critically damped
    per joint in acceleration units, since the controller multiplies by the mass matrix),
    ``ki = 0``. ``lcm_bus`` names the bus used in hardware mode.
    """

    kp: list[float] = dc.field(default_factory=list)
    ki: list[float] = dc.field(default_factory=list)
    kd: list[float] = dc.field(default_factory=list)
    lcm_bus: str = "default"


@dc.dataclass
class GripperDriver:
    """Position control of a parallel gripper's finger width with a force limit."""

    kp_command: float = 200.0
    kd_command: float = 5.0
    default_force_limit: float = 40.0  # N
    lcm_bus: str = "default"


def joint_indices(plant: MultibodyPlant, instance: ModelInstanceIndex) -> list[JointIndex]:
    """The instance's joints that have degrees of freedom, in index order."""
    return [j for j in plant.GetJointIndices(instance) if plant.get_joint(j).num_velocities() > 0]


def _gain(values: list[float], n: int, default: np.ndarray, name: str, field: str) -> np.ndarray:
    if not values:
        return default
    if len(values) != n:
        raise ValueError(f"model_drivers.{name}.{field}: {len(values)} values for {n} joints")
    return np.asarray(values, dtype=float)


def make_controller_plant(
    plant: MultibodyPlant, instance: ModelInstanceIndex, model_path: str
) -> MultibodyPlant:
    """A continuous plant with only ``instance``'s model and its lumped payload.

    The model file is parsed again and its root welded to the world at the pose it has in
    ``plant``'s default context; the bodies outboard of the instance's joints that belong to
    other instances (the tool) become one body of the same spatial inertia (computed by
    ``MultibodyPlant.CalcSpatialInertia`` at the default configuration) welded to the last
    link.
    """
    from stations.packages import make_parser

    context = plant.CreateDefaultContext()
    joints = joint_indices(plant, instance)
    controller = MultibodyPlant(time_step=0.0)
    (c_instance,) = make_parser(controller).AddModels(model_path)
    own_bodies = set(plant.GetBodyIndices(instance))
    root = next(
        plant.get_body(b) for b in own_bodies
        if plant.get_body(b).index() not in plant.GetBodiesKinematicallyAffectedBy(joints)
    )
    X_WR = plant.EvalBodyPoseInWorld(context, root)
    controller.WeldFrames(
        controller.world_frame(), controller.GetBodyByName(root.name(), c_instance).body_frame(),
        X_WR,
    )
    tip = plant.get_joint(max(joints)).child_body()
    payload = [b for b in plant.GetBodiesKinematicallyAffectedBy(joints) if b not in own_bodies]
    if payload:
        M_TTo_T = plant.CalcSpatialInertia(context, tip.body_frame(), payload)
        body = controller.AddRigidBody("lumped_payload", c_instance, M_TTo_T)
        controller.WeldFrames(
            controller.GetBodyByName(tip.name(), c_instance).body_frame(), body.body_frame(),
            RigidTransform(),
        )
    controller.Finalize()
    return controller


def apply_joint_position_driver(
    name: str,
    driver: JointPositionDriver,
    plant: MultibodyPlant,
    model_path: str,
    builder: DiagramBuilder,
) -> None:
    """Adds the inverse-dynamics driver of model instance ``name`` and exports its ports."""
    instance = plant.GetModelInstanceByName(name)
    controller_plant = make_controller_plant(plant, instance, model_path)
    n = controller_plant.num_positions()
    if n != plant.num_positions(instance) or n != plant.num_actuated_dofs(instance):
        raise ValueError(
            f"model_drivers.{name}: JointPositionDriver needs every joint actuated "
            f"({plant.num_positions(instance)} positions, {plant.num_actuated_dofs(instance)}"
            " actuators)"
        )
    kp = _gain(driver.kp, n, np.full(n, 100.0), name, "kp")
    ki = _gain(driver.ki, n, np.zeros(n), name, "ki")
    kd = _gain(driver.kd, n, 2.0 * np.sqrt(kp), name, "kd")
    controller = builder.AddNamedSystem(
        f"{name}.inverse_dynamics",
        InverseDynamicsController(controller_plant, kp, ki, kd, has_reference_acceleration=False),
    )
    interpolator = builder.AddNamedSystem(
        f"{name}.desired_state",
        StateInterpolatorWithDiscreteDerivative(n, plant.time_step() or 0.001, True),
    )
    builder.Connect(interpolator.get_output_port(), controller.get_input_port_desired_state())
    builder.Connect(plant.get_state_output_port(instance),
                    controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_control(), plant.get_actuation_input_port(instance))
    builder.ExportInput(interpolator.get_input_port(), f"{name}.position")
    builder.ExportOutput(plant.get_state_output_port(instance), f"{name}.state_estimated")
    builder.ExportOutput(controller.get_output_port_control(), f"{name}.torque_commanded")
    builder.ExportOutput(
        plant.get_generalized_contact_forces_output_port(instance), f"{name}.torque_external"
    )
    commanded = builder.AddNamedSystem(
        f"{name}.position_commanded", MatrixGain(np.eye(2 * n)[:n])
    )
    builder.Connect(interpolator.get_output_port(), commanded.get_input_port())
    builder.ExportOutput(commanded.get_output_port(), f"{name}.position_commanded")


def _finger_maps(n_fingers: int, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Matrices from the gripper instance's state to the WSG's 4-state, and WSG forces back.

    A one-finger gripper (a fixed and a moving finger, as the Osawa tracing hand) is presented
    to the WSG controller as two half-strokes: q_left = −q/2, q_right = q/2; by virtual work
    the joint force is τ = (f_right − f_left)/2.
    """
    if n_fingers == 2:
        return np.eye(4), np.eye(2)
    if n_fingers == 1:
        to_wsg = np.array([[-0.5, 0], [0.5, 0], [0, -0.5], [0, 0.5]])
        return to_wsg, np.array([[-0.5, 0.5]])
    raise ValueError(f"model_drivers.{name}: GripperDriver needs 1 or 2 finger joints, "
                     f"the model has {n_fingers}")


def apply_gripper_driver(
    name: str, driver: GripperDriver, plant: MultibodyPlant, builder: DiagramBuilder
) -> None:
    """Adds Drake's WSG position controller for gripper ``name`` and exports its ports."""
    instance = plant.GetModelInstanceByName(name)
    to_wsg, from_wsg = _finger_maps(plant.num_positions(instance), name)
    n1 = from_wsg.shape[0] == 1  # one moving finger: its contact force acts on both sides
    controller = builder.AddNamedSystem(
        f"{name}.controller",
        SchunkWsgPositionController(
            kp_command=driver.kp_command, kd_command=driver.kd_command,
            default_force_limit=driver.default_force_limit,
        ),
    )
    state_to_wsg = builder.AddNamedSystem(f"{name}.state_to_wsg", MatrixGain(to_wsg))
    force_from_wsg = builder.AddNamedSystem(f"{name}.force_from_wsg", MatrixGain(from_wsg))
    builder.Connect(plant.get_state_output_port(instance), state_to_wsg.get_input_port())
    builder.Connect(state_to_wsg.get_output_port(), controller.get_state_input_port())
    builder.Connect(controller.get_generalized_force_output_port(),
                    force_from_wsg.get_input_port())
    builder.Connect(force_from_wsg.get_output_port(), plant.get_actuation_input_port(instance))
    builder.ExportInput(controller.get_desired_position_input_port(), f"{name}.position")
    builder.ExportInput(controller.get_force_limit_input_port(), f"{name}.force_limit")
    measured = builder.AddNamedSystem(f"{name}.wsg_state", MakeMultibodyStateToWsgStateSystem())
    builder.Connect(state_to_wsg.get_output_port(), measured.get_input_port())
    builder.ExportOutput(measured.get_output_port(), f"{name}.state_measured")
    contact_to_wsg = builder.AddNamedSystem(
        f"{name}.contact_to_wsg", MatrixGain(np.array([[-1.0], [1.0]]) if n1 else np.eye(2))
    )
    builder.Connect(plant.get_generalized_contact_forces_output_port(instance),
                    contact_to_wsg.get_input_port())
    force = builder.AddNamedSystem(f"{name}.wsg_force", MakeMultibodyForceToWsgForceSystem())
    builder.Connect(contact_to_wsg.get_output_port(), force.get_input_port())
    builder.ExportOutput(force.get_output_port(), f"{name}.force_measured")

"""Wiring a task's arm commander (a sequencer) to the station's arm and gripper."""

from __future__ import annotations

from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource


def connect_arm_commander(builder: DiagramBuilder, station: Diagram, commander: LeafSystem,
                          grip_force_limit_n: float) -> None:
    """``station.arm.state_estimated`` → ``commander.arm_state``; ``commander.arm_position``
    / ``gripper_position`` → ``station.arm.position`` / ``gripper.position``; a constant
    ``gripper.force_limit``."""
    builder.Connect(station.GetOutputPort("arm.state_estimated"),
                    commander.GetInputPort("arm_state"))
    builder.Connect(commander.GetOutputPort("arm_position"), station.GetInputPort("arm.position"))
    builder.Connect(commander.GetOutputPort("gripper_position"),
                    station.GetInputPort("gripper.position"))
    force = builder.AddNamedSystem("grip_force", ConstantVectorSource([grip_force_limit_n]))
    builder.Connect(force.get_output_port(), station.GetInputPort("gripper.force_limit"))

"""A wrist force/torque sensor from Drake's joint reaction forces."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex
from pydrake.systems.framework import BasicVector, LeafSystem


class WeldReactionWrench(LeafSystem):
    """The wrench a tool exerts on its 6-axis F/T sensor, in the sensor frame.

    Drake's ``reaction_forces`` output holds, per joint, ``F_CJc_Jc``: the spatial force on
    the joint's child body C at the child joint frame Jc, expressed in Jc. For the weld
    between the arm flange (parent) and the tool's sensor frame (child, Jc = sensor frame S)
    the sensor reads the tool's load on it, ``-F_CJc_Jc``. The output is Drake's
    ``SpatialForce`` coefficient order ``[τx, τy, τz, fx, fy, fz]`` (N·m, N). A tool of mass
    m at rest reads a force of magnitude m·g along gravity.

    .. pydrake_system::

        name: WeldReactionWrench
        input_ports:
        - reaction_forces
        output_ports:
        - wrench
    """

    def __init__(self, plant: MultibodyPlant, joint_index: JointIndex):
        super().__init__()
        self._joint = int(joint_index)
        self._reactions = self.DeclareAbstractInputPort(
            "reaction_forces", plant.get_reaction_forces_output_port().Allocate()
        )
        self.DeclareVectorOutputPort("wrench", 6, self._calc_wrench)

    def _calc_wrench(self, context, output: BasicVector) -> None:
        F_CJc_Jc = self._reactions.Eval(context)[self._joint]
        output.SetFromVector(-np.asarray(F_CJc_Jc.get_coeffs()))


def find_weld_to(plant: MultibodyPlant, child_frame_name: str) -> JointIndex:
    """The weld joint whose child frame is ``child_frame_name`` ("model::frame")."""
    model, _, frame = child_frame_name.rpartition("::")
    child = plant.GetFrameByName(frame, plant.GetModelInstanceByName(model))
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        if joint.num_velocities() == 0 and joint.frame_on_child().body().index() == \
                child.body().index():
            return j
    raise ValueError(f"no weld joint has '{child_frame_name}' on its child side")

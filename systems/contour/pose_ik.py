"""Full-pose inverse kinematics of one arm's frame (position and orientation), with Drake's
``InverseKinematics``: the contour tracer needs the finger camera's whole pose (the hand's
posture about the optical axis, §3.2) to tight tolerances. The solve itself is
``systems.planning.tool_ik.solve_arm_ik``.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import Context

from systems.planning.tool_ik import ToolIkResult, solve_arm_ik

PoseIkResult = ToolIkResult  # the arm's joint positions for a frame pose, or why none


def solve_pose_ik(plant: MultibodyPlant, context: Context, arm: ModelInstanceIndex,
                  frame: Frame, X_WF: RigidTransform, q_seed: np.ndarray, *,
                  position_tolerance_m: float = 2e-4,
                  angle_tolerance_rad: float = float(np.radians(0.2)),
                  restarts: int = 0) -> PoseIkResult:
    """Joint positions of ``arm`` (near ``q_seed``) that put ``frame`` at ``X_WF``.

    Only ``arm``'s joints move; every other position stays as in ``context`` (the plant's
    own context, which this function does not change). ``restarts`` further seeds drawn
    uniformly within the joint limits (clipped to ±π, a fixed random sequence) are tried
    when the seed fails (a local solver alone often fails on a far target); the solution
    nearest ``q_seed`` is returned.
    """
    if not isinstance(X_WF, RigidTransform):
        raise ValueError(f"solve_pose_ik: X_WF must be a RigidTransform, got "
                         f"{type(X_WF).__name__}")
    q_seed = np.asarray(q_seed, dtype=float).reshape(-1)
    if q_seed.shape != (plant.num_positions(arm),) or not np.all(np.isfinite(q_seed)):
        raise ValueError(f"solve_pose_ik: q_seed must hold {plant.num_positions(arm)} finite "
                         f"joint positions, got {q_seed}")
    p = X_WF.translation()
    tol = np.full(3, position_tolerance_m)

    def constrain(ik: InverseKinematics) -> None:
        ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(), p - tol, p + tol)
        ik.AddOrientationConstraint(frame, RigidTransform().rotation(), plant.world_frame(),
                                    X_WF.rotation(), angle_tolerance_rad)

    return solve_arm_ik(plant, context, arm, constrain, q_seed=q_seed, restarts=restarts,
                        stop_at_seed_solution=True)

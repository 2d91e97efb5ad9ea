"""Full-pose inverse kinematics of one arm's frame (position and orientation), with Drake's
``InverseKinematics``: the contour tracer needs the finger camera's whole pose (the hand's
posture about the optical axis, §3.2), which ``systems.planning.tool_ik`` (approach axis
only) leaves free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.solvers import Solve
from pydrake.systems.framework import Context


@dataclass(frozen=True)
class PoseIkResult:
    """The arm's joint positions for a frame pose, or why there are none."""

    q: np.ndarray | None
    success: bool
    reason: str = ""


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
    ik = InverseKinematics(plant, context, with_joint_limits=True)
    q_all = ik.q()
    q0 = plant.GetPositions(context).copy()
    plant.SetPositionsInArray(arm, q_seed, q0)
    prog = ik.get_mutable_prog()
    mask = np.zeros(plant.num_positions())
    plant.SetPositionsInArray(arm, np.ones(plant.num_positions(arm)), mask)
    mine = mask > 0.5
    for i in np.flatnonzero(~mine):
        prog.AddBoundingBoxConstraint(q0[i], q0[i], q_all[i])
    p = X_WF.translation()
    tol = np.full(3, position_tolerance_m)
    ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(), p - tol, p + tol)
    ik.AddOrientationConstraint(frame, RigidTransform().rotation(), plant.world_frame(),
                                X_WF.rotation(), angle_tolerance_rad)
    idx = np.flatnonzero(mine)
    prog.AddQuadraticErrorCost(np.eye(len(idx)), q0[idx], q_all[idx])
    rng = np.random.default_rng(0)
    lower = np.clip(plant.GetPositionLowerLimits(), -np.pi, np.pi)
    upper = np.clip(plant.GetPositionUpperLimits(), -np.pi, np.pi)
    best, reason = None, ""
    for attempt in range(restarts + 1):
        seed = q0.copy()
        if attempt > 0:
            seed[idx] = rng.uniform(lower[idx], upper[idx])
        result = Solve(prog, seed)
        if not result.is_success():
            reason = f"{result.get_solver_id().name()}: {result.get_solution_result()}"
            continue
        q = result.GetSolution(q_all)
        if best is None or np.linalg.norm(q[idx] - q0[idx]) < np.linalg.norm(best[idx] - q0[idx]):
            best = q
        if attempt == 0:
            break
    if best is None:
        return PoseIkResult(None, False, f"no IK solution from {restarts + 1} seeds "
                            f"({reason})")
    return PoseIkResult(plant.GetPositionsFromArray(arm, best), True)

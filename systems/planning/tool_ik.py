"""Inverse kinematics for a tool frame: reach a point with the tool's approach axis set.

Built on Drake's ``InverseKinematics``: position constraint on the tool point, the angle
between the tool's +z (approach) axis and a desired world direction below a tolerance, and a
quadratic cost ‖q − q_seed‖² that keeps the solution near the seed (the current or home
configuration), solved with Drake's default NLP solver (SNOPT or IPOPT).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.solvers import Solve
from pydrake.systems.framework import Context

INFLUENCE_MARGIN_M = 0.05  # pairs farther than the bound plus this do not enter the constraint


@dataclass(frozen=True)
class ToolIkResult:
    """The arm's joint positions for a tool target, or why there are none."""

    q: np.ndarray | None
    success: bool
    reason: str = ""


def solve_tool_ik(
    plant: MultibodyPlant,
    context: Context,
    arm: ModelInstanceIndex,
    tool_frame: Frame,
    p_WT: np.ndarray,
    approach_W: np.ndarray,
    *,
    position_tolerance_m: float = 1e-3,
    angle_tolerance_rad: float = np.radians(2.0),
    restarts: int = 12,
    closing_axis_W: np.ndarray | None = None,
    min_distance_m: float | None = None,
) -> ToolIkResult:
    """Joint positions of ``arm`` that put ``tool_frame``'s origin at ``p_WT`` with its +z
    axis within ``angle_tolerance_rad`` of ``approach_W``.

    With ``closing_axis_W`` the whole orientation is set: the tool's +x (a parallel gripper's
    closing axis) along ``closing_axis_W`` made orthogonal to ``approach_W``, up to its sign
    (the gripper is symmetric under a half turn about +z, so the sign nearer the seed's +x is
    used), within the same angle tolerance.

    With ``min_distance_m`` every unfiltered pair of collision geometries keeps at least that
    signed distance (Drake's ``MinimumDistanceLowerBoundConstraint``); ``context`` must then
    be the plant's context inside a diagram with its scene graph.

    Only ``arm``'s joints move; every other position stays as in ``context``. The seed is
    ``arm``'s positions in ``context`` (the plant's own context); ``restarts`` further seeds drawn
    uniformly within the joint limits (clipped to ±π, a fixed random sequence) are tried too,
    and the solution nearest the seed is returned: a local solver alone often lands on a far
    branch.
    """
    p_WT = np.asarray(p_WT, dtype=float).reshape(3)
    approach_W = np.asarray(approach_W, dtype=float).reshape(3)
    if not np.all(np.isfinite(p_WT)) or np.linalg.norm(approach_W) < 1e-9:
        raise ValueError(f"solve_tool_ik: bad target p_WT={p_WT}, approach_W={approach_W}")
    tol = np.full(3, position_tolerance_m)

    def constrain(ik: InverseKinematics) -> None:
        ik.AddPositionConstraint(tool_frame, np.zeros(3), plant.world_frame(), p_WT - tol,
                                 p_WT + tol)
        if closing_axis_W is None:
            ik.AddAngleBetweenVectorsConstraint(
                tool_frame, np.array([0.0, 0.0, 1.0]), plant.world_frame(), approach_W, 0.0,
                angle_tolerance_rad,
            )
        else:
            R_WT = _tool_rotation(approach_W,
                                  np.asarray(closing_axis_W, dtype=float).reshape(3),
                                  tool_frame.CalcRotationMatrixInWorld(context).matrix()[:, 0])
            ik.AddOrientationConstraint(tool_frame, RotationMatrix(), plant.world_frame(), R_WT,
                                        angle_tolerance_rad)
        if min_distance_m is not None:
            ik.AddMinimumDistanceLowerBoundConstraint(min_distance_m,
                                                      min_distance_m + INFLUENCE_MARGIN_M)

    return solve_arm_ik(plant, context, arm, constrain, restarts=restarts)


def solve_arm_ik(
    plant: MultibodyPlant,
    context: Context,
    arm: ModelInstanceIndex,
    constrain: Callable[[InverseKinematics], None],
    *,
    q_seed: np.ndarray | None = None,
    restarts: int = 12,
    stop_at_seed_solution: bool = False,
) -> ToolIkResult:
    """Drake ``InverseKinematics`` for ``arm`` alone: ``constrain(ik)`` adds the task's
    constraints; every other joint stays as in ``context`` (which is not changed); a cost
    ‖q − q_seed‖² keeps the solution near the seed (``q_seed``, default ``arm``'s positions in
    ``context``). ``restarts`` further seeds drawn uniformly within the joint limits (clipped
    to ±π, a fixed random sequence) are tried, and the solution nearest the seed is returned:
    a local solver alone often lands on a far branch or fails on a far target. With
    ``stop_at_seed_solution`` the restarts are only tried when the seed itself fails.
    """
    ik = InverseKinematics(plant, context, with_joint_limits=True)
    q_all = ik.q()
    q0 = plant.GetPositions(context).copy()
    if q_seed is not None:
        plant.SetPositionsInArray(arm, np.asarray(q_seed, dtype=float), q0)
    prog = ik.get_mutable_prog()
    mask = np.zeros(plant.num_positions())
    plant.SetPositionsInArray(arm, np.ones(plant.num_positions(arm)), mask)
    mine = mask > 0.5
    for i in np.flatnonzero(~mine):
        prog.AddBoundingBoxConstraint(q0[i], q0[i], q_all[i])
    constrain(ik)
    idx = np.flatnonzero(mine)
    prog.AddQuadraticErrorCost(np.eye(len(idx)), q0[idx], q_all[idx])
    rng = np.random.default_rng(0)
    lower = np.clip(plant.GetPositionLowerLimits(), -np.pi, np.pi)
    upper = np.clip(plant.GetPositionUpperLimits(), -np.pi, np.pi)
    best, reason = None, "no seed tried"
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
        if attempt == 0 and stop_at_seed_solution:
            break
    if best is None:
        return ToolIkResult(None, False, f"IK failed from {restarts + 1} seeds ({reason})")
    return ToolIkResult(plant.GetPositionsFromArray(arm, best), True)


def tool_rotation(approach_W: np.ndarray, closing_W: np.ndarray) -> RotationMatrix:
    """R_WT with z = ``approach_W`` (a unit vector), x = ``closing_W`` made ⟂ to it, y = z × x.

    Raises:
        ValueError: ``closing_W`` is (nearly) parallel to ``approach_W``.
    """
    x = closing_W - (closing_W @ approach_W) * approach_W
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("tool_rotation: the closing axis is parallel to the approach")
    x = x / np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(approach_W, x), approach_W]))


def _tool_rotation(approach_W: np.ndarray, closing_W: np.ndarray, seed_x_W: np.ndarray
                   ) -> RotationMatrix:
    """`tool_rotation` of the normalised approach, x's sign nearest ``seed_x_W``."""
    R = tool_rotation(approach_W / np.linalg.norm(approach_W), closing_W).matrix()
    if R[:, 0] @ seed_x_W < 0:
        R = np.column_stack([-R[:, 0], -R[:, 1], R[:, 2]])
    return RotationMatrix(R)

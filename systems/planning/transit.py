"""Collision-free joint-space moves between two arm configurations.

A move is first tried as the straight line in joint space, checked densely with Drake's
``SceneGraphCollisionChecker`` (``edge_step_size`` apart, with a clearance); when the line
collides, Drake's ``KinematicTrajectoryOptimization`` finds a B-spline path (minimum duration
and path length, within joint position and velocity limits, zero end velocities) with
Drake's ``MinimumDistanceLowerBoundConstraint`` at ``num_collision_samples`` points along it,
seeded with the straight line; the result is checked densely again.

Configurations here are the planning plant's full position vectors (the arm and its tool);
only the arm's coordinates move, the others stay as in ``q_start``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.inverse_kinematics import MinimumDistanceLowerBoundConstraint
from pydrake.planning import KinematicTrajectoryOptimization, SceneGraphCollisionChecker
from pydrake.solvers import Solve
from pydrake.trajectories import BsplineTrajectory

INFLUENCE_MARGIN_M = 0.05


@dataclass(frozen=True)
class TransitParams:
    """Clearance and resolution of a transit."""

    clearance_m: float = 0.02  # the line check and the optimisation keep this distance
    num_control_points: int = 10
    num_collision_samples: int = 40
    num_knots: int = 16  # the optimised path is returned as this many knots
    max_duration_s: float = 10.0


@dataclass(frozen=True)
class TransitResult:
    """Knots (K, nq) of the planning plant's full positions from start to goal (inclusive),
    or None with the reason; ``optimized`` says whether the straight line was not free."""

    q_path: np.ndarray | None
    optimized: bool = False
    reason: str = ""

    @property
    def success(self) -> bool:
        return self.q_path is not None


def path_is_collision_free(checker: SceneGraphCollisionChecker, q_path: np.ndarray) -> bool:
    """Whether every edge between consecutive configurations is collision-free (the
    checker's padding, ``edge_step_size`` apart)."""
    return all(checker.CheckEdgeCollisionFree(a, b) for a, b in itertools.pairwise(q_path))


def plan_transit(checker: SceneGraphCollisionChecker, q_start: np.ndarray, q_goal: np.ndarray,
                 moving: np.ndarray, velocity_limits: np.ndarray,
                 params: TransitParams | None = None) -> TransitResult:
    """A collision-free path from ``q_start`` to ``q_goal`` (full plant positions);
    ``moving`` (nq,) bool marks the arm's coordinates, ``velocity_limits`` (nq,) their
    speeds. The checker's robot–environment padding should be ``params.clearance_m``."""
    params = params if params is not None else TransitParams()
    q_start, q_goal = np.asarray(q_start, float), np.asarray(q_goal, float)
    if not np.allclose(q_start[~moving], q_goal[~moving]):
        return TransitResult(None, reason="start and goal differ in coordinates that do not "
                                          "move")
    for name, q in (("start", q_start), ("goal", q_goal)):
        if not checker.CheckConfigCollisionFree(q):
            return TransitResult(None, reason=f"the {name} configuration is in collision")
    line = np.array([q_start, q_goal])
    if path_is_collision_free(checker, line):
        return TransitResult(line)
    path = _optimize(checker, q_start, q_goal, moving, velocity_limits, params)
    if path is None:
        return TransitResult(None, True, "KinematicTrajectoryOptimization found no "
                                         "collision-free path")
    # the clearance holds at the samples; between them, no penetration
    padding = checker.GetPaddingMatrix()
    checker.SetPaddingAllRobotEnvironmentPairs(0.0)
    free = path_is_collision_free(checker, path)
    checker.SetPaddingMatrix(padding)
    if not free:
        return TransitResult(None, True, "the optimised path collides between its samples")
    return TransitResult(path, True)


def _optimize(checker: SceneGraphCollisionChecker, q_start: np.ndarray, q_goal: np.ndarray,
              moving: np.ndarray, velocity_limits: np.ndarray, params: TransitParams
              ) -> np.ndarray | None:
    plant = checker.plant()
    model_context = checker.MakeStandaloneModelContext()
    plant_context = model_context.plant_context()
    nq = plant.num_positions()
    trajopt = KinematicTrajectoryOptimization(nq, params.num_control_points)
    prog = trajopt.get_mutable_prog()
    trajopt.AddDurationCost(1.0)
    trajopt.AddPathLengthCost(1.0)
    lower = np.where(moving, plant.GetPositionLowerLimits(), q_start)
    upper = np.where(moving, plant.GetPositionUpperLimits(), q_start)
    trajopt.AddPositionBounds(lower, upper)
    v = np.where(moving, velocity_limits, 1e-6)
    trajopt.AddVelocityBounds(-v, v)
    trajopt.AddDurationConstraint(0.2, params.max_duration_s)
    trajopt.AddPathPositionConstraint(q_start, q_start, 0.0)
    trajopt.AddPathPositionConstraint(q_goal, q_goal, 1.0)
    zero = np.zeros(nq)
    trajopt.AddPathVelocityConstraint(zero, zero, 0.0)
    trajopt.AddPathVelocityConstraint(zero, zero, 1.0)
    duration = float(np.max(np.abs(q_goal - q_start)[moving] / velocity_limits[moving])) + 0.5
    guess = np.linspace(q_start, q_goal, params.num_control_points).T
    trajopt.SetInitialGuess(BsplineTrajectory(trajopt.basis(), guess))
    prog.SetInitialGuess(trajopt.duration(), duration)
    collision = MinimumDistanceLowerBoundConstraint(plant, params.clearance_m, plant_context,
                                                    None, INFLUENCE_MARGIN_M)
    for s in np.linspace(0.0, 1.0, params.num_collision_samples):
        trajopt.AddPathPositionConstraint(collision, s)
    result = Solve(prog)
    if not result.is_success():
        return None
    trajectory = trajopt.ReconstructTrajectory(result)
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), params.num_knots)
    path = np.array([trajectory.value(t).ravel() for t in times])
    path[0], path[-1] = q_start, q_goal
    return path

"""A top-down pick as one joint-space trajectory: over the grasp, straight down, close, lift.

From a grasp pose (a `systems.grasp.GraspCandidate`: position p_WG on the cloth surface, x
along the wrinkle, z the downward approach) the tool (a parallel gripper's TCP frame T: +z the
approach, +x the closing axis) is placed with its +z along the candidate's z and its closing
axis across the wrinkle (the candidate's y), and moved through these tool points, all on the
vertical line through the grasp point:

1. *clear*: ``clearance_z_m`` (above the bin rim) — reached from wherever the arm is;
2. *pre-grasp*: ``approach_height_m`` above the grasp point (the paper's 10 cm);
3. *grasp*: the fingertips ``grasp_depth_m`` below the surface point, so that the wrinkle
   rises into the finger gap — never lower than ``min_tcp_z_m`` (the bin floor plus the
   finger clearance); the gripper closes here;
4. *lift*: ``lift_height_m`` straight up, then held for ``hold_s``.

Each tool point is solved with Drake's `InverseKinematics` (`systems.planning.tool_ik`),
seeded by the previous solution; the vertical segments are sampled every
``cartesian_step_m`` so that the joint interpolation between knots stays on the line. Segment
durations follow the larger joint move (``joint_speed_rad_s``) and tool move
(``tool_speed_m_s``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import Context
from pydrake.trajectories import PiecewisePolynomial

from systems.planning.tool_ik import solve_tool_ik

# Phase names, in order.
PHASES = ("move_over", "approach", "descend", "close", "lift", "hold")


@dataclass(frozen=True)
class PickParams:
    """Motion parameters of a top-down pick (issue #4: 10 cm approach, 30 cm lift, 2 s)."""

    approach_height_m: float = 0.10
    clearance_z_m: float | None = None  # world z of the move-over point (None: pre-grasp)
    grasp_depth_m: float = 0.03  # fingertips below the grasp surface point
    tcp_above_fingertips_m: float = 0.02  # the TCP frame sits this far above the fingertips
    min_tcp_z_m: float = -np.inf
    lift_height_m: float = 0.30
    hold_s: float = 2.0
    close_s: float = 0.8
    open_width_m: float = 0.10
    closed_width_m: float = 0.0
    joint_speed_rad_s: float = 1.5
    tool_speed_m_s: float = 0.2
    min_segment_s: float = 0.4
    cartesian_step_m: float = 0.03

    def __post_init__(self) -> None:
        for name in ("approach_height_m", "lift_height_m", "close_s", "joint_speed_rad_s",
                     "tool_speed_m_s", "min_segment_s", "cartesian_step_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"PickParams.{name} must be > 0, got {getattr(self, name)}")
        if self.hold_s < 0 or self.grasp_depth_m < 0:
            raise ValueError("PickParams: hold_s and grasp_depth_m must be >= 0")


@dataclass(frozen=True)
class PickPlan:
    """The pick as knots of the arm's joint positions and the gripper width.

    ``times_s`` (K,) from the plan's start, ``q_knots`` (K, n); ``width_knots_m`` (K,) the
    finger width commanded during the motion into each knot; ``phase_of_knot`` the phase
    the motion *into* each knot belongs to; ``tool_points_W`` (K, 3) the TCP targets.
    """

    times_s: np.ndarray
    q_knots: np.ndarray
    width_knots_m: np.ndarray
    phase_of_knot: tuple[str, ...]
    tool_points_W: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1])

    @cached_property
    def arm_trajectory(self) -> PiecewisePolynomial:
        """Joint positions: cubic, shape-preserving (no overshoot), zero end velocities."""
        return PiecewisePolynomial.CubicShapePreserving(self.times_s, self.q_knots.T, True)

    def width_at(self, t: float) -> float:
        """The gripper width command at ``t`` s from the start: the width of the segment
        being executed (the knot it moves into)."""
        k = int(np.searchsorted(self.times_s, t, side="right"))
        return float(self.width_knots_m[min(k, len(self.times_s) - 1)])

    def phase_at(self, t: float) -> str:
        if t >= self.duration_s:
            return "done"
        k = int(np.searchsorted(self.times_s, t, side="right"))
        return self.phase_of_knot[min(k, len(self.phase_of_knot) - 1)]


@dataclass(frozen=True)
class PickPlanResult:
    plan: PickPlan | None
    reason: str = ""

    @property
    def success(self) -> bool:
        return self.plan is not None


def _line(p0: np.ndarray, p1: np.ndarray, step: float) -> list[np.ndarray]:
    n = max(1, int(np.ceil(np.linalg.norm(p1 - p0) / step)))
    return [p0 + (p1 - p0) * (k / n) for k in range(1, n + 1)]


def plan_pick(
    plant: MultibodyPlant,
    context: Context,
    arm: ModelInstanceIndex,
    tcp: Frame,
    p_WG: np.ndarray,
    R_WG: np.ndarray,
    params: PickParams | None = None,
) -> PickPlanResult:
    """The pick of a grasp at ``p_WG`` with grasp frame ``R_WG`` (columns x along the
    wrinkle, y across it, z down), starting from ``arm``'s positions in ``context``.

    Returns the plan, or no plan with the reason (which tool point had no IK solution).
    """
    params = params if params is not None else PickParams()
    p_WG = np.asarray(p_WG, dtype=float).reshape(3)
    R_WG = np.asarray(R_WG, dtype=float).reshape(3, 3)
    approach = R_WG[:, 2]
    if approach[2] > -0.5:
        return PickPlanResult(None, f"grasp approach {np.round(approach, 3)} is not downward")
    closing = R_WG[:, 1]
    up = -approach
    tcp_offset = params.tcp_above_fingertips_m - params.grasp_depth_m
    p_grasp = p_WG + tcp_offset * up
    if p_grasp[2] < params.min_tcp_z_m:
        p_grasp = p_grasp + (params.min_tcp_z_m - p_grasp[2]) / up[2] * up
    p_pre = p_WG + params.approach_height_m * up
    p_lift = p_grasp + params.lift_height_m * up
    points: list[tuple[str, np.ndarray, float]] = []  # (phase, tool point, width)
    w_open, w_closed = params.open_width_m, params.closed_width_m
    if params.clearance_z_m is not None and params.clearance_z_m > p_pre[2]:
        p_clear = p_pre + (params.clearance_z_m - p_pre[2]) / up[2] * up
        points.append(("move_over", p_clear, w_open))
        points += [("approach", p, w_open) for p in _line(p_clear, p_pre, params.cartesian_step_m)]
    else:
        points.append(("move_over", p_pre, w_open))
    points += [("descend", p, w_open) for p in _line(p_pre, p_grasp, params.cartesian_step_m)]
    points.append(("close", p_grasp, w_closed))
    points += [("lift", p, w_closed) for p in _line(p_grasp, p_lift, params.cartesian_step_m)]
    points.append(("hold", p_lift, w_closed))

    plant_context = context
    q_start = plant.GetPositions(plant_context, arm)
    q_all_saved = plant.GetPositions(plant_context).copy()
    knots, widths, phases, times = [q_start], [w_open], ["start"], [0.0]
    tool_points = [tcp.CalcPoseInWorld(plant_context).translation()]
    try:
        for k, (phase, p, width) in enumerate(points):
            if phase in ("close", "hold"):
                q = knots[-1]
            else:
                plant.SetPositions(plant_context, arm, knots[-1])
                ik = solve_tool_ik(plant, plant_context, arm, tcp, p, approach,
                                   closing_axis_W=closing, restarts=12 if k == 0 else 0)
                if not ik.success:
                    return PickPlanResult(None, f"{phase}: no IK solution for the tool at "
                                                f"{np.round(p, 3)} m ({ik.reason})")
                q = ik.q
            dq = float(np.max(np.abs(q - knots[-1])))
            dp = float(np.linalg.norm(p - tool_points[-1]))
            if phase == "close":
                dt = params.close_s
            elif phase == "hold":
                dt = max(params.hold_s, 1e-3)
            else:
                # the first (joint-space) move takes at least min_segment_s; the short
                # Cartesian steps after it a quarter of that
                dt = max(params.min_segment_s if k == 0 else 0.25 * params.min_segment_s,
                         dq / params.joint_speed_rad_s, dp / params.tool_speed_m_s)
            if phase != "move_over" and dq > 0.5:
                return PickPlanResult(None, f"{phase}: the arm would jump {dq:.2f} rad between "
                                            "neighbouring tool points (IK branch change)")
            knots.append(q)
            widths.append(width)
            phases.append(phase)
            times.append(times[-1] + dt)
            tool_points.append(p)
    finally:
        plant.SetPositions(plant_context, q_all_saved)
    return PickPlanResult(PickPlan(np.array(times), np.array(knots), np.array(widths),
                                   tuple(phases), np.array(tool_points)))

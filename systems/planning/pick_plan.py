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
   finger clearance); the arm waits ``settle_s`` with the fingers open (the joint driver
   dips below the end of a descent before it settles), then the gripper closes here;
4. *lift*: ``lift_height_m`` straight up, then held for ``hold_s``.

The tool points become joint knots by `systems.planning.tool_path.follow_tool_targets` (Drake
IK seeded by the previous solution); the vertical segments are sampled every
``cartesian_step_m`` so that the joint interpolation between knots stays on the line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import Context

from systems.planning.tool_path import (
    ArmPlanResult,
    MotionSpeeds,
    ToolTarget,
    follow_tool_targets,
    line_points,
)

# Phase names, in order.
PHASES = ("move_over", "approach", "descend", "settle", "close", "lift", "hold")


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
    # With the default inverse-dynamics driver (kp 100) the fingertips end a 0.2 m/s
    # descent 7 mm low and are back within 1 mm after about 0.4 s (unfolding, towel seed
    # 3001): a grasp whose depth matters to the millimetre waits before it closes.
    settle_s: float = 0.0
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
        if self.hold_s < 0 or self.grasp_depth_m < 0 or self.settle_s < 0:
            raise ValueError("PickParams: hold_s, settle_s and grasp_depth_m must be >= 0")

    @property
    def speeds(self) -> MotionSpeeds:
        return MotionSpeeds(self.joint_speed_rad_s, self.tool_speed_m_s, self.min_segment_s)


def pick_targets(p_WG: np.ndarray, R_WG: np.ndarray, params: PickParams
                 ) -> list[ToolTarget] | str:
    """The tool path of a pick of the grasp at ``p_WG`` with grasp frame ``R_WG`` (columns x
    along the wrinkle, y across it, z down): clear → pre-grasp → grasp (close) → lift
    (hold); or the reason there is none (an approach that is not downward)."""
    p_WG = np.asarray(p_WG, dtype=float).reshape(3)
    R_WG = np.asarray(R_WG, dtype=float).reshape(3, 3)
    approach = R_WG[:, 2]
    if approach[2] > -0.5:
        return f"grasp approach {np.round(approach, 3)} is not downward"
    closing = R_WG[:, 1]
    up = -approach
    p_grasp = p_WG + (params.tcp_above_fingertips_m - params.grasp_depth_m) * up
    if p_grasp[2] < params.min_tcp_z_m:
        p_grasp = p_grasp + (params.min_tcp_z_m - p_grasp[2]) / up[2] * up
    p_pre = p_WG + params.approach_height_m * up
    p_lift = p_grasp + params.lift_height_m * up
    w_open, w_closed = params.open_width_m, params.closed_width_m
    step = params.cartesian_step_m

    def moving(phase: str, points: list[np.ndarray], width: float) -> list[ToolTarget]:
        return [ToolTarget(phase, p, approach, closing, width) for p in points]

    targets = []
    if params.clearance_z_m is not None and params.clearance_z_m > p_pre[2]:
        p_clear = p_pre + (params.clearance_z_m - p_pre[2]) / up[2] * up
        targets.append(ToolTarget("move_over", p_clear, approach, closing, w_open, free=True))
        targets += moving("approach", line_points(p_clear, p_pre, step), w_open)
    else:
        targets.append(ToolTarget("move_over", p_pre, approach, closing, w_open, free=True))
    targets += moving("descend", line_points(p_pre, p_grasp, step), w_open)
    if params.settle_s > 0:
        targets.append(ToolTarget("settle", None, width_m=w_open, dwell_s=params.settle_s))
    targets.append(ToolTarget("close", None, width_m=w_closed, dwell_s=params.close_s))
    targets += moving("lift", line_points(p_grasp, p_lift, step), w_closed)
    if params.hold_s > 0:
        targets.append(ToolTarget("hold", None, width_m=w_closed, dwell_s=params.hold_s))
    return targets


def plan_pick(
    plant: MultibodyPlant,
    context: Context,
    arm: ModelInstanceIndex,
    tcp: Frame,
    p_WG: np.ndarray,
    R_WG: np.ndarray,
    params: PickParams | None = None,
) -> ArmPlanResult:
    """The pick of a grasp at ``p_WG`` with grasp frame ``R_WG`` (columns x along the
    wrinkle, y across it, z down), starting from ``arm``'s positions in ``context``.

    Returns the plan, or no plan with the reason (which tool point had no IK solution).
    """
    params = params if params is not None else PickParams()
    targets = pick_targets(p_WG, R_WG, params)
    if isinstance(targets, str):
        return ArmPlanResult(None, targets)
    return follow_tool_targets(plant, context, arm, tcp, targets, params.speeds,
                               initial_width_m=params.open_width_m)

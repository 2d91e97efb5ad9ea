"""A pick and place on a table as one joint-space trajectory (the unfolding action of Estévez
et al. §3.3: "a conventional pick and place operation").

The pick is `systems.planning.pick_plan`'s top-down pick (over the pick point, straight
down until the fingertips reach the layer under the picked one, or the table; close, lift);
then the tool carries the pinched layer at the lift height to above the place point, lowers
it to ``place_height_m`` above the table, opens, rises clear of the placed layer, and draws
back toward the arm. The closing axis lies along the unfolding direction (pick → place), so
the fingers close across the top layer's free edge. The pick is straight down; while
carrying and placing, the tool may tilt up to ``max_place_tilt_deg`` from vertical, which
takes the place point out to about 0.85 m from the arm's base axis instead of 0.70 m (the
place points of a mirrored fold lie beyond the garment's current outline). Every tool point
is a Drake IK solution seeded by the one before
(`systems.planning.tool_path.follow_tool_targets`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import Context

from systems.planning.pick_plan import PickParams, pick_targets
from systems.planning.tool_path import (
    ArmPlanResult,
    ToolTarget,
    follow_tool_targets,
    line_points,
)

PHASES = ("move_over", "descend", "close", "lift", "carry", "lower", "release", "retreat")


@dataclass(frozen=True)
class PlaceParams:
    """The pick (``pick``; its lift is the carrying height) and the placing motion."""

    pick: PickParams = field(default_factory=lambda: PickParams(
        grasp_depth_m=0.01, lift_height_m=0.12, hold_s=0.0, open_width_m=0.08))
    place_height_m: float = 0.02  # fingertips above the table when the gripper opens
    release_s: float = 0.6
    clear_m: float = 0.04  # straight up after opening, before drawing back
    retreat_m: float = 0.15
    max_place_tilt_deg: float = 30.0

    def __post_init__(self) -> None:
        for name in ("place_height_m", "release_s", "clear_m", "retreat_m",
                     "max_place_tilt_deg"):
            if not getattr(self, name) > 0:
                raise ValueError(f"PlaceParams.{name} must be > 0, got {getattr(self, name)}")


def grasp_frame(pick_W: np.ndarray, place_W: np.ndarray) -> np.ndarray:
    """R_WG for the pick: z down, the closing axis y along pick → place (horizontal),
    x = y × z completing a right-handed frame."""
    d = np.asarray(place_W, float)[:2] - np.asarray(pick_W, float)[:2]
    if not np.linalg.norm(d) > 1e-6:
        raise ValueError(f"pick {pick_W} and place {place_W} are the same point")
    y = np.append(d / np.linalg.norm(d), 0.0)
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([np.cross(y, z), y, z])


def pick_place_targets(pick_W: np.ndarray, place_W: np.ndarray, table_z_m: float,
                       params: PlaceParams, grasp_z_m: float | None = None
                       ) -> list[ToolTarget] | str:
    """The tool path of the pick at ``pick_W`` and the place at ``place_W`` on a table whose
    top is at ``table_z_m``; or the reason there is none.

    ``grasp_z_m`` (world z), when given, is where the fingertips close: the top of the layer
    under the picked one, so that the closing fingers sweep the top layer together into the
    gap and pass over the layer beneath (closing at the table would gather both and drag
    the whole garment); never below the table plus 1 mm. Without it the fingertips go
    ``pick.grasp_depth_m`` below ``pick_W``."""
    pick_W = np.asarray(pick_W, float).reshape(3)
    place_W = np.asarray(place_W, float).reshape(3)
    if not (np.all(np.isfinite(pick_W)) and np.all(np.isfinite(place_W))):
        return f"pick {pick_W} or place {place_W} is not a finite point"
    R = grasp_frame(pick_W, place_W)
    tcp_off = params.pick.tcp_above_fingertips_m
    pick = replace(params.pick, min_tcp_z_m=table_z_m + 0.001 + tcp_off)
    if grasp_z_m is not None and np.isfinite(grasp_z_m):
        pick = replace(pick, grasp_depth_m=0.0,
                       approach_height_m=pick.approach_height_m + pick_W[2] - grasp_z_m)
        pick_W = np.array([pick_W[0], pick_W[1], grasp_z_m])
    targets = pick_targets(pick_W, R, pick)
    if isinstance(targets, str):
        return targets
    approach, closing = R[:, 2], R[:, 1]
    p_lift = next(t.p_WT for t in reversed(targets) if t.p_WT is not None)
    p_over = np.array([place_W[0], place_W[1], p_lift[2]])
    p_put = np.array([place_W[0], place_W[1], table_z_m + params.place_height_m + tcp_off])
    # Straight up until the open fingers clear the placed layer (drawing back at once would
    # sweep it back with the far finger), then up and back toward the arm at 45° (a far
    # place is near the edge of the reach).
    p_clear = p_put + np.array([0.0, 0.0, params.clear_m])
    back = -R[:, 1] * params.retreat_m / np.sqrt(2.0)
    p_up = p_clear + back + np.array([0.0, 0.0, params.retreat_m / np.sqrt(2.0)])
    step = pick.cartesian_step_m
    closed, open_ = pick.closed_width_m, pick.open_width_m

    tilt = float(np.radians(params.max_place_tilt_deg))

    def moving(phase: str, a: np.ndarray, b: np.ndarray, width: float) -> list[ToolTarget]:
        return [ToolTarget(phase, p, approach, closing, width, tilt_tolerance_rad=tilt)
                for p in line_points(a, b, step)]

    return (targets + moving("carry", p_lift, p_over, closed)
            + moving("lower", p_over, p_put, closed)
            + [ToolTarget("release", None, width_m=open_, dwell_s=params.release_s,
                          tilt_tolerance_rad=tilt)]
            + moving("retreat", p_put, p_clear, open_)
            + moving("retreat", p_clear, p_up, open_))


def plan_pick_place(plant: MultibodyPlant, context: Context, arm: ModelInstanceIndex,
                    tcp: Frame, pick_W: np.ndarray, place_W: np.ndarray, table_z_m: float,
                    params: PlaceParams | None = None, grasp_z_m: float | None = None
                    ) -> ArmPlanResult:
    """The pick and place from ``arm``'s positions in ``context``: a plan, or no plan with
    the reason (which tool point had no IK solution). ``grasp_z_m``: see
    :func:`pick_place_targets`."""
    params = params if params is not None else PlaceParams()
    targets = pick_place_targets(pick_W, place_W, table_z_m, params, grasp_z_m)
    if isinstance(targets, str):
        return ArmPlanResult(None, targets)
    return follow_tool_targets(plant, context, arm, tcp, targets, params.pick.speeds,
                               initial_width_m=params.pick.open_width_m)

"""A pick and place on a table as one joint-space trajectory (the unfolding action of Estévez
et al. §3.3: "a conventional pick and place operation").

The pick is `systems.planning.pick_plan`'s top-down pick: over the pick point, straight
down until the fingertips reach the top of the picked layer, close. The closing axis lies
along the unfolding direction (pick → place), so the fingers close across the top layer's
free edge and gather it into the gap. The pinched edge is then turned over the fold as a
page is turned, along the half-ellipse in the vertical plane through pick and place
(:func:`fold_over_points`): its horizontal half-axis is half the pick–place distance, its
height the lift height but never more than that half-axis. The place mirrors the pick over
the fold line, so no point of the arc is farther from the fold line than the pick was and
the turned layer never pulls on the fold (a straight lift and carry at 12 cm stretches a
20 cm flap by 3 cm and drags the layer beneath along). At the place, ``place_height_m``
above the table, the gripper opens, rises clear of the placed layer, and draws back toward
the arm. The pick is straight down; along the arc and at the place the tool may tilt up to
``max_place_tilt_deg`` from vertical, which takes the place point of the A0509 out to about
0.85 m from the arm's base axis instead of 0.70 m (the place points of a mirrored fold lie
beyond the garment's current outline). Every tool point is a Drake IK solution seeded by the one
before (`systems.planning.tool_path.follow_tool_targets`).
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

PHASES = ("move_over", "descend", "settle", "close", "lift", "lower", "release", "retreat")


@dataclass(frozen=True)
class PlaceParams:
    """The pick (``pick``: the fingertips close at the pick point, the top of the picked
    layer, grasp depth 0; its lift height is the fold-over arc's greatest) and the placing
    motion."""

    pick: PickParams = field(default_factory=lambda: PickParams(
        grasp_depth_m=0.0, lift_height_m=0.12, hold_s=0.0, settle_s=0.5, open_width_m=0.08))
    # The fingertips close no lower than this above the table: over a single thin layer
    # lying there (a shirt's two plies 1.2 mm, denim 1.6 mm), whose particles then stay out
    # of the gap (`systems.cloth.grasp`: a particle reaches t/2 into it).
    min_fingertip_height_m: float = 0.002
    place_height_m: float = 0.02  # fingertips above the table when the gripper opens
    # The place stays this far inside the table's visible edge (`UnfoldSequencer`): a flap
    # laid past the edge drags the garment over it.
    place_margin_m: float = 0.02
    release_s: float = 0.6
    # The gripper opens only this far to let go (wider than the cloth's release width,
    # ``ClothGripper.open_above_m`` 18 mm): opened to the pick's 8 cm, the finger on the
    # fold's side pushed into the turned layer it lay against, and the rising fingers then
    # carried that layer up by friction and swept it toward the arm (towel seed 3001: the
    # whole towel dragged 28 cm, coverage 0.63 → 0.40).
    release_width_m: float = 0.03
    clear_m: float = 0.04  # straight up after opening, before drawing back
    retreat_m: float = 0.15
    max_place_tilt_deg: float = 30.0

    def __post_init__(self) -> None:
        for name in ("min_fingertip_height_m", "place_height_m", "place_margin_m", "release_s",
                     "release_width_m", "clear_m", "retreat_m", "max_place_tilt_deg"):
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


def fold_over_points(p_start: np.ndarray, p_end: np.ndarray, height_m: float, step_m: float
                     ) -> list[np.ndarray]:
    """Points every ≤ ``step_m`` (at the arc's widest) from ``p_start`` (excluded) to
    ``p_end`` (included) along the half-ellipse turning a page over its hinge:
    p(φ) = c + r cos φ u + (z(φ) + h sin φ) e_z for φ from 0 to π, with c the horizontal
    midpoint, r half the horizontal distance, u the unit vector from c toward ``p_start``,
    z(φ) the heights of the ends blended linearly in φ, and h = min(``height_m``, r).
    With h ≤ r, measured from the blended height, |p(φ) − c|² = r² cos² φ + h² sin² φ
    ≤ r²: no point is farther from the hinge through c than the ends."""
    p_start, p_end = np.asarray(p_start, float), np.asarray(p_end, float)
    d = p_start[:2] - p_end[:2]
    r = 0.5 * float(np.linalg.norm(d))
    if not r > 0:
        return line_points(p_start, p_end, step_m)
    h = min(float(height_m), r)
    n = max(2, int(np.ceil(np.pi * max(r, h) / step_m)))
    c, u = 0.5 * (p_start[:2] + p_end[:2]), d / (2.0 * r)
    out = []
    for phi in np.pi * np.arange(1, n + 1) / n:
        xy = c + r * np.cos(phi) * u
        z = p_start[2] + (p_end[2] - p_start[2]) * phi / np.pi + h * np.sin(phi)
        out.append(np.array([xy[0], xy[1], z]))
    return out


def pick_place_targets(pick_W: np.ndarray, place_W: np.ndarray, table_z_m: float,
                       params: PlaceParams) -> list[ToolTarget] | str:
    """The tool path of the pick at ``pick_W`` and the place at ``place_W`` on a table whose
    top is at ``table_z_m``; or the reason there is none.

    The fingertips close ``pick.grasp_depth_m`` below ``pick_W`` (the top of the picked
    layer), never below the table plus ``min_fingertip_height_m``: the closing fingers
    gather the top layer's edge into the gap and pass over the layer beneath (closing lower
    catches both and drags the whole garment)."""
    pick_W = np.asarray(pick_W, float).reshape(3)
    place_W = np.asarray(place_W, float).reshape(3)
    if not (np.all(np.isfinite(pick_W)) and np.all(np.isfinite(place_W))):
        return f"pick {pick_W} or place {place_W} is not a finite point"
    R = grasp_frame(pick_W, place_W)
    tcp_off = params.pick.tcp_above_fingertips_m
    pick = replace(params.pick, min_tcp_z_m=table_z_m + params.min_fingertip_height_m + tcp_off)
    targets = pick_targets(pick_W, R, pick)
    if isinstance(targets, str):
        return targets
    closed_at = [t.phase for t in targets].index("close")
    targets = targets[:closed_at + 1]  # the pick up to the close; the arc is its lift
    approach, closing = R[:, 2], R[:, 1]
    p_grasp = next(t.p_WT for t in reversed(targets) if t.p_WT is not None)
    p_put = np.array([place_W[0], place_W[1], table_z_m + params.place_height_m + tcp_off])
    # Straight up until the open fingers clear the placed layer (drawing back at once would
    # sweep it back with the far finger), then up and back toward the arm at 45° (a far
    # place is near the edge of the reach).
    p_clear = p_put + np.array([0.0, 0.0, params.clear_m])
    back = -R[:, 1] * params.retreat_m / np.sqrt(2.0)
    p_up = p_clear + back + np.array([0.0, 0.0, params.retreat_m / np.sqrt(2.0)])
    step = pick.cartesian_step_m
    closed, open_ = pick.closed_width_m, params.release_width_m

    tilt = float(np.radians(params.max_place_tilt_deg))

    def along(phase: str, points: list[np.ndarray], width: float) -> list[ToolTarget]:
        return [ToolTarget(phase, p, approach, closing, width, tilt_tolerance_rad=tilt)
                for p in points]

    def moving(phase: str, a: np.ndarray, b: np.ndarray, width: float) -> list[ToolTarget]:
        return along(phase, line_points(a, b, step), width)

    arc = fold_over_points(p_grasp, p_put, pick.lift_height_m, step)
    top = int(np.argmax([p[2] for p in arc]))
    return (targets + along("lift", arc[:top + 1], closed)
            + along("lower", arc[top + 1:], closed)
            + [ToolTarget("release", None, width_m=open_, dwell_s=params.release_s,
                          tilt_tolerance_rad=tilt)]
            + moving("retreat", p_put, p_clear, open_)
            + moving("retreat", p_clear, p_up, open_))


def plan_pick_place(plant: MultibodyPlant, context: Context, arm: ModelInstanceIndex,
                    tcp: Frame, pick_W: np.ndarray, place_W: np.ndarray, table_z_m: float,
                    params: PlaceParams | None = None) -> ArmPlanResult:
    """The pick and place from ``arm``'s positions in ``context`` (:func:`pick_place_targets`):
    a plan, or no plan with the reason (which tool point had no IK solution)."""
    params = params if params is not None else PlaceParams()
    targets = pick_place_targets(pick_W, place_W, table_z_m, params)
    if isinstance(targets, str):
        return ArmPlanResult(None, targets)
    return follow_tool_targets(plant, context, arm, tcp, targets, params.pick.speeds,
                               initial_width_m=params.pick.open_width_m)

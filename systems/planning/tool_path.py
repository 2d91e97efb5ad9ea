"""A tool path as joint knots: each tool target solved by IK, seeded by the one before.

A path is a list of `ToolTarget` s — a TCP point with the tool's approach (+z) and closing
(+x) axes, or a dwell that holds the arm still (closing or opening the gripper). Each point is
solved with Drake's ``InverseKinematics`` (`systems.planning.tool_ik.solve_tool_ik`), seeded
by the previous solution, optionally with a minimum-distance (collision) constraint. Segment
durations follow the larger of the joint move (``joint_speed_rad_s``) and the tool move
(``tool_speed_m_s``); a jump of more than ``max_step_rad`` between neighbouring Cartesian
targets (an IK branch change) rejects the path.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import Context

from systems.planning.arm_plan import ArmPlan
from systems.planning.tool_ik import solve_tool_ik

RETRY_RESTARTS = 6  # random restarts when the seeded IK solve of a path knot fails or jumps


@dataclass(frozen=True)
class ToolTarget:
    """One knot of a tool path.

    ``p_WT`` the TCP point (None: a dwell at the previous knot for ``dwell_s``);
    ``approach_W`` the tool's +z, ``closing_W`` its closing axis (+x, up to sign);
    ``width_m`` the finger width commanded while moving into the knot; ``free`` marks a
    joint-space move from wherever the arm is (it may change IK branch and is solved with
    random restarts); ``tilt_tolerance_rad`` how far the tool may turn from those axes (None:
    `solve_tool_ik`'s default, 2°).
    """

    phase: str
    p_WT: np.ndarray | None
    approach_W: np.ndarray | None = None
    closing_W: np.ndarray | None = None
    width_m: float = 0.0
    dwell_s: float = 0.0
    free: bool = False
    tilt_tolerance_rad: float | None = None


@dataclass(frozen=True)
class MotionSpeeds:
    """How fast a path is executed (and what counts as a branch change)."""

    joint_speed_rad_s: float = 1.5
    tool_speed_m_s: float = 0.2
    min_segment_s: float = 0.4
    max_step_rad: float = 0.5

    def __post_init__(self) -> None:
        for name in ("joint_speed_rad_s", "tool_speed_m_s", "min_segment_s", "max_step_rad"):
            if not getattr(self, name) > 0:
                raise ValueError(f"MotionSpeeds.{name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class ArmPlanResult:
    plan: ArmPlan | None
    reason: str = ""

    @property
    def success(self) -> bool:
        return self.plan is not None


def _jump(q: np.ndarray, q_previous: np.ndarray) -> float:
    return float(np.max(np.abs(q - q_previous)))


def line_points(p0: np.ndarray, p1: np.ndarray, step_m: float) -> list[np.ndarray]:
    """Points every ≤ ``step_m`` from ``p0`` (excluded) to ``p1`` (included)."""
    n = max(1, int(np.ceil(np.linalg.norm(p1 - p0) / step_m)))
    return [p0 + (p1 - p0) * (k / n) for k in range(1, n + 1)]


def follow_tool_targets(
    plant: MultibodyPlant,
    context: Context,
    arm: ModelInstanceIndex,
    tcp: Frame,
    targets: list[ToolTarget],
    speeds: MotionSpeeds,
    *,
    initial_width_m: float,
    min_distance_m: float | None = None,
) -> ArmPlanResult:
    """The plan through ``targets`` from ``arm``'s positions in ``context`` (restored on
    return). ``min_distance_m`` adds Drake's minimum-distance constraint to every IK solve
    (``context`` must then belong to a diagram with the scene graph). Returns the plan, or no
    plan and which target failed."""
    q_all_saved = plant.GetPositions(context).copy()
    q_start = plant.GetPositions(context, arm)
    knots, widths, phases, times = [q_start], [initial_width_m], ["start"], [0.0]
    tool_points = [tcp.CalcPoseInWorld(context).translation()]
    try:
        for target in targets:
            if target.p_WT is None:
                q, p, dt = knots[-1], tool_points[-1], max(target.dwell_s, 1e-3)
            else:
                p = np.asarray(target.p_WT, dtype=float)
                plant.SetPositions(context, arm, knots[-1])
                tilt = {} if target.tilt_tolerance_rad is None else {
                    "angle_tolerance_rad": target.tilt_tolerance_rad}
                ik = solve_tool_ik(plant, context, arm, tcp, p, target.approach_W,
                                   closing_axis_W=target.closing_W,
                                   restarts=12 if target.free else 0,
                                   min_distance_m=min_distance_m, **tilt)
                if not target.free and (not ik.success or _jump(ik.q, knots[-1])
                                        > speeds.max_step_rad):
                    # the local solve from the seed can stall near a joint limit or slide
                    # onto another branch: random restarts, the solution nearest the seed
                    ik = solve_tool_ik(plant, context, arm, tcp, p, target.approach_W,
                                       closing_axis_W=target.closing_W,
                                       restarts=RETRY_RESTARTS, min_distance_m=min_distance_m,
                                       **tilt)
                if not ik.success:
                    return ArmPlanResult(None, f"{target.phase}: no IK solution for the tool "
                                               f"at {np.round(p, 3)} m ({ik.reason})")
                q = ik.q
                dq = _jump(q, knots[-1])
                if not target.free and dq > speeds.max_step_rad:
                    return ArmPlanResult(None, f"{target.phase}: the arm would jump {dq:.2f} "
                                               "rad between neighbouring tool points (IK "
                                               "branch change)")
                dp = float(np.linalg.norm(p - tool_points[-1]))
                # a free (joint-space) move takes at least min_segment_s; the short
                # Cartesian steps a quarter of that
                dt = max(speeds.min_segment_s if target.free else 0.25 * speeds.min_segment_s,
                         dq / speeds.joint_speed_rad_s, dp / speeds.tool_speed_m_s)
            knots.append(q)
            widths.append(target.width_m)
            phases.append(target.phase)
            times.append(times[-1] + dt)
            tool_points.append(p)
    finally:
        plant.SetPositions(context, q_all_saved)
    return ArmPlanResult(ArmPlan(np.array(times), np.array(knots), np.array(widths),
                                 tuple(phases), np.array(tool_points)))


def joint_path_plan(q_knots: np.ndarray, tool_points_W: np.ndarray, speeds: MotionSpeeds,
                    width_m: float, phase: str) -> ArmPlan:
    """A joint-space path (K, n) as a timed plan of one ``phase`` at finger width
    ``width_m``: each segment takes the joint move at ``joint_speed_rad_s`` but at least a
    quarter of ``min_segment_s``, a single segment at least ``min_segment_s``.
    ``tool_points_W`` (K, 3) are the TCP positions at the knots."""
    q_knots = np.asarray(q_knots, dtype=float)
    dt = [max(0.25 * speeds.min_segment_s,
              float(np.max(np.abs(b - a))) / speeds.joint_speed_rad_s)
          for a, b in itertools.pairwise(q_knots)]
    if len(dt) == 1:
        dt[0] = max(dt[0], speeds.min_segment_s)
    return ArmPlan(np.concatenate([[0.0], np.cumsum(dt)]), q_knots,
                   np.full(len(q_knots), width_m), ("start",) + (phase,) * len(dt),
                   np.asarray(tool_points_W, dtype=float))


def minimal_rotation(a: np.ndarray, b: np.ndarray) -> RotationMatrix:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b`` (Rodrigues)."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(a @ b)
    if s < 1e-9:
        if c > 0:
            return RotationMatrix()
        perpendicular = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        return RotationMatrix(AngleAxis(np.pi, perpendicular / np.linalg.norm(perpendicular)))
    return RotationMatrix(AngleAxis(float(np.arctan2(s, c)), axis / s))


def pose_path_targets(phase: str, via_points: list[np.ndarray], R_start: RotationMatrix,
                      R_end: RotationMatrix, width_m: float, *, step_m: float,
                      step_rad: float = np.radians(6.0)) -> list[ToolTarget]:
    """Targets along the polyline ``via_points`` (its first point excluded), the tool's
    orientation turning from ``R_start`` to ``R_end`` by spherical interpolation in
    proportion to the distance travelled; no step longer than ``step_m`` or turning more
    than ``step_rad``."""
    points = [np.asarray(p, dtype=float) for p in via_points]
    lengths = np.array([np.linalg.norm(b - a) for a, b in itertools.pairwise(points)])
    total = float(lengths.sum())
    q0, q1 = R_start.ToQuaternion(), R_end.ToQuaternion()
    angle = (R_start.inverse() @ R_end).ToAngleAxis().angle()
    n = max(1, int(np.ceil(total / step_m)), int(np.ceil(angle / step_rad)))
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    targets = []
    for k in range(1, n + 1):
        s = k / n
        d = s * total
        i = min(int(np.searchsorted(cumulative, d, side="right")) - 1, len(lengths) - 1)
        u = 0.0 if lengths[i] == 0 else (d - cumulative[i]) / lengths[i]
        p = points[i] + u * (points[i + 1] - points[i])
        R = RotationMatrix(q0.slerp(s, q1)).matrix()
        targets.append(ToolTarget(phase, p, R[:, 2], R[:, 0], width_m))
    return targets

"""The washer-loading motion (``washing_machine_loading_mgac.md`` §2.4) as one `ArmPlan`.

From the inspection pose: a collision-free transit to above the grasp; the top-down pick
(`systems.planning.pick_plan`: 10 cm above the grasp point, vertical descent, close, lift —
the lift ends above the basket, so a slipping item falls back in); a collision-free transit to
the **pre-entry point** on the drum axis (from the tag and the washer model: `DrumAxis`); the
**entry** along the axis into the drum and the **push** deeper and down (the approach tilting
down), which presses the load already inside down; **release**; the **retreat** back out
along the same path and up in front of the door to the carry's height; and a transit from
there back to the inspection pose (the retreat reverses the whole carry only where that
transit does not plan).

The carry, entry and push are tool paths (knots 3 cm apart, the carry on an arc about the
arm's base axis), each knot an IK solution with Drake's minimum-distance constraint; the moves
to the grasp and back to the inspection pose are `systems.planning.transit.plan_transit`
(straight line in joint space if free, else Drake's ``KinematicTrajectoryOptimization`` with
minimum-distance constraints). Every edge of the finished
plan is checked with the collision checker (no penetration anywhere, the transits with their
clearance), so a plan that is returned is collision-free against the washer, the basket, its
table and the floor.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.planning import RobotDiagram, SceneGraphCollisionChecker

from systems.grasp.types import grasp_rotation
from systems.planning.arm_plan import ArmPlan
from systems.planning.pick_plan import PickParams, pick_targets
from systems.planning.tool_ik import solve_tool_ik, tool_rotation
from systems.planning.tool_path import (
    ArmPlanResult,
    MotionSpeeds,
    ToolTarget,
    follow_tool_targets,
    joint_path_plan,
    line_points,
    minimal_rotation,
    pose_path_targets,
)
from systems.planning.transit import TransitParams, path_is_collision_free, plan_transit


@dataclass(frozen=True)
class DrumAxis:
    """The drum opening's centre ``p_WO`` and the unit axis ``axis_out_W`` pointing out of the
    washer (the tag's estimate, `systems.inspection.DrumReport`, or the model's)."""

    p_WO: np.ndarray
    axis_out_W: np.ndarray

    def __post_init__(self) -> None:
        p, a = np.asarray(self.p_WO, float), np.asarray(self.axis_out_W, float)
        if p.shape != (3,) or a.shape != (3,) or not np.all(np.isfinite([*p, *a])):
            raise ValueError(f"DrumAxis: p_WO and axis_out_W must be finite 3-vectors, got "
                             f"{self.p_WO!r}, {self.axis_out_W!r}")
        if abs(np.linalg.norm(a) - 1) > 1e-6 or abs(a[2]) > 0.5:
            raise ValueError(f"DrumAxis: axis_out_W {a} must be a unit, roughly horizontal "
                             "vector")
        object.__setattr__(self, "p_WO", p)
        object.__setattr__(self, "axis_out_W", a)

    def point(self, out_m: float, down_m: float = 0.0) -> np.ndarray:
        """The point ``out_m`` along the axis from the opening (negative: inside) and
        ``down_m`` below it."""
        return self.p_WO + out_m * self.axis_out_W - np.array([0.0, 0.0, down_m])


@dataclass(frozen=True)
class LoadParams:
    """The drum part of the loading motion (distances along the drum axis from the opening;
    negative = inside the drum)."""

    pre_entry_m: float = 0.05  # the pre-entry point, in front of the opening (the washer
    # stands 0.55 m from the arm's base: farther out the wrist would hit the pedestal)
    entry_m: float = -0.12  # the tool centre on the axis past the door plane
    push_m: float = -0.20  # the push's end: deeper (the arm reaches to about -0.22) ...
    push_up_m: float = 0.08  # ... and this far above the axis: the garment's tail is drawn
    # in over the lip before the release
    push_tilt_deg: float = 15.0  # with the approach tilted up by this much
    release_clear_m: float = 0.12  # after the release the open fingers draw back this far
    # along their approach, out of the released cloth, before the sweep; they stay open
    # until the next pick: closed for the sweep where they let go, they pinched the cloth
    # again (seed 2001: 19 particles) and the retreat dragged the garment out to hang on
    # the fingers; closed 12 cm back, they still pinched 1-8 particles of a large garment
    # draped over them (seed 2001's T-shirt fell to the floor so)
    sweep_back_m: float = 0.04  # the sweep goes back this far from the entry ...
    sweep_down_m: float = 0.10  # ... and in again this far below the axis, ...
    sweep_tilt_deg: float = 25.0  # ... the approach tilted down by this much
    release_s: float = 1.0
    close_s: float = 0.8
    # the tuck-in correction approaches tilted down by a (deg) until the fingertips are g (m)
    # off the face: each (a, g) is tried in turn until one plans (near the door seal a
    # steep approach brings the pads' lower edges too close)
    tuck_approaches: tuple[tuple[float, float], ...] = ((45.0, 0.016), (30.0, 0.016),
                                                       (45.0, 0.024))
    tuck_standoff_m: float = 0.10  # from this far out along the approach
    tuck_back_off_m: float = 0.05  # after the release the open fingers back off this far
    tcp_above_fingertips_m: float = PickParams.tcp_above_fingertips_m  # the gripper's
    open_width_m: float = 0.10
    closed_width_m: float = 0.0
    carry_height_m: float = 0.05  # the carry runs this far above the pick's clearance ...
    carry_above_drum_m: float = 0.55  # ... and at least this far above the drum's axis
    # (1.0 m up): a garment pinched at one point then hangs free of the basket, with what
    # came along with it; carried 20 cm lower, a polo's tail stayed under the pile and
    # the neighbours dragged along fell on the floor (replays of first loads: README,
    # "The carry's height")
    tuck_carry_above_drum_m: float = 0.35  # the tuck-in's hand carries nothing to the
    # drum, and has nothing to free: carried at 1.0 m too, the door-rim towel of
    # test_washer_loading_run's drum correction stayed partly out after two tuck-ins
    cartesian_step_m: float = 0.03
    insertion_clearance_m: float = 0.005  # IK keeps the arm this far from everything
    speeds: MotionSpeeds = field(default_factory=MotionSpeeds)
    # the carry runs in free space (checked for collisions edge by edge): a faster wrist
    # turn between its knots is no IK branch change (the lift from a floor pick at the
    # washer's foot, (0.5, 0.2) m, passes the wrist's singularity with a 1.13 rad step)
    carry_speeds: MotionSpeeds = field(default_factory=lambda: MotionSpeeds(max_step_rad=1.5))
    transit: TransitParams = field(default_factory=lambda: TransitParams(clearance_m=0.01))


# Phase names of a load, in order (the pick's phases come first), and of a drum correction.
LOAD_PHASES = ("to_grasp", "approach", "descend", "close", "lift", "to_drum", "entry",
               "push", "release", "sweep", "rise", "retreat", "to_home")
TUCK_PHASES = ("to_drum", "approach", "close", "tuck", "release", "retreat", "to_home")


class LoadPlanner:
    """Plans loads on a station's planning model (which the checker takes over).

    Args:
        model: the scenario's planning model (`stations.planning_model`).
        arm_name, tcp_frame_name, tcp_model_name: the arm and its tool frame.
        edge_step_m: the collision checker's interpolation step.
    """

    def __init__(self, model: RobotDiagram, arm_name: str = "arm",
                 tcp_frame_name: str = "grasp_center", tcp_model_name: str = "gripper",
                 *, edge_step_m: float = 0.01) -> None:
        plant = model.plant()
        self._arm: ModelInstanceIndex = plant.GetModelInstanceByName(arm_name)
        tool = plant.GetModelInstanceByName(tcp_model_name)
        self.checker = SceneGraphCollisionChecker(
            model=model, robot_model_instances=[self._arm, tool], edge_step_size=edge_step_m,
            env_collision_padding=0.0, self_collision_padding=0.0)
        self.plant = self.checker.plant()
        self._model_context = self.checker.MakeStandaloneModelContext()
        self.context = self._model_context.plant_context()
        self.tcp = self.plant.GetFrameByName(tcp_frame_name, tool)
        mask = np.zeros(self.plant.num_positions())
        self.plant.SetPositionsInArray(self._arm, np.ones(self.plant.num_positions(self._arm)),
                                       mask)
        self._moving = mask > 0.5
        mask[:] = 0.0
        self.plant.SetPositionsInArray(tool, np.ones(self.plant.num_positions(tool)), mask)
        self._fingers = mask > 0.5
        self._q_default = self.plant.GetPositions(self.context).copy()
        base = self.plant.GetBodyByName("base_link", self._arm)
        self._base_W = self.plant.EvalBodyPoseInWorld(self.context, base).translation()

    @property
    def arm(self) -> ModelInstanceIndex:
        return self._arm

    def full(self, q_arm: np.ndarray, width_m: float | None = None) -> np.ndarray:
        """The planning plant's positions with the arm at ``q_arm``, the fingers ``width_m``
        apart (default: as the model holds them), the rest at default."""
        q = self._q_default.copy()
        q[self._moving] = q_arm
        if width_m is not None:
            q[self._fingers] = finger_positions(width_m, int(np.count_nonzero(self._fingers)))
        return q

    def is_collision_free(self, q_arm: np.ndarray, padding_m: float = 0.0) -> bool:
        self.checker.SetPaddingAllRobotEnvironmentPairs(padding_m)
        return bool(self.checker.CheckConfigCollisionFree(self.full(q_arm)))

    def plan_is_collision_free(self, plan: ArmPlan, padding_m: float = 0.0) -> bool:
        """Every edge between the plan's knots, checked every ``edge_step_m``."""
        return self.first_collision(plan, padding_m) is None

    def first_collision(self, plan: ArmPlan, padding_m: float = 0.0) -> str | None:
        """The phase and knot of the plan's first colliding edge, or None; the fingers as
        wide as the plan commands them there."""
        self.checker.SetPaddingAllRobotEnvironmentPairs(padding_m)
        q = [self.full(q_arm, w) for q_arm, w in zip(plan.q_knots, plan.width_knots_m, strict=True)]
        for k in range(1, len(plan.times_s)):
            if not self.checker.CheckEdgeCollisionFree(q[k - 1], q[k]):
                return f"{plan.phase_of_knot[k]} (knot {k} at {plan.times_s[k]:.2f} s)"
        return None

    # -- the load ----------------------------------------------------------------------------

    def plan_load(self, q_start: np.ndarray, p_WG: np.ndarray, R_WG: np.ndarray,
                  pick: PickParams, drum: DrumAxis, params: LoadParams | None = None,
                  q_end: np.ndarray | None = None) -> ArmPlanResult:
        """The whole load from ``q_start`` (the arm's joints) of the grasp (``p_WG``,
        ``R_WG``: x along the wrinkle, y across it, z down) into the drum, ending at
        ``q_end`` (default ``q_start``); or no plan and the reason.

        When the fingers cannot close across the wrinkle without the gripper hitting
        something (the 0.15 m wide gripper next to the basket's wall), the grasp turned a
        quarter turn about its approach is tried: the fingers then close along it."""
        params = params if params is not None else LoadParams()
        q_end = q_start if q_end is None else q_end
        R_WG = np.asarray(R_WG, dtype=float)
        first = self._plan_load(q_start, p_WG, R_WG, pick, drum, params, q_end)
        if first.success:
            return first
        quarter = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        turned = self._plan_load(q_start, p_WG, R_WG @ quarter, pick, drum, params, q_end)
        if turned.success:
            return turned
        return ArmPlanResult(None, f"{first.reason}; turned a quarter: {turned.reason}")

    def plan_floor_load(self, q_start: np.ndarray, p_item_W: np.ndarray, pick: PickParams,
                        drum: DrumAxis, leans_deg: tuple[float, ...],
                        params: LoadParams | None = None, q_end: np.ndarray | None = None
                        ) -> ArmPlanResult:
        """The floor correction (§2.3): the load (`plan_load`) of an item fallen on the floor
        at ``p_item_W``, its approach leaning ``leans_deg[i]`` from vertical away from the
        arm's base, each lean tried in turn until one plans (a vertical forearm at the
        floor is the wrist's singularity, but near the base only a vertical one reaches).
        The fingers close across the lean, so both fingertips stay at the same height."""
        p = np.asarray(p_item_W, dtype=float)
        out = np.array([p[0], p[1], 0.0]) - np.array([self._base_W[0], self._base_W[1], 0.0])
        out /= max(np.linalg.norm(out), 1e-9)
        reasons = []
        for lean_deg in leans_deg:
            lean = np.radians(lean_deg)
            up = np.cos(lean) * np.array([0.0, 0.0, 1.0]) - np.sin(lean) * out
            result = self.plan_load(q_start, p, grasp_rotation(out, up), pick, drum, params,
                                    q_end)
            if result.success:
                return result
            reasons.append(f"leaning {lean_deg:g}°: {result.reason}")
        return ArmPlanResult(None, "; ".join(reasons) or "no lean to try")

    def _plan_load(self, q_start: np.ndarray, p_WG: np.ndarray, R_WG: np.ndarray,
                   pick: PickParams, drum: DrumAxis, params: LoadParams, q_end: np.ndarray
                   ) -> ArmPlanResult:
        targets = pick_targets(p_WG, R_WG, replace(pick, hold_s=0.0))  # no hold: move on
        if isinstance(targets, str):
            return ArmPlanResult(None, targets)
        over, rest = targets[0], targets[1:]
        q_over = self._solve(over, q_start, restarts=12,
                             min_distance_m=params.transit.clearance_m)
        if isinstance(q_over, str):
            return ArmPlanResult(None, f"to_grasp: {q_over}")
        plan = self._transit("to_grasp", q_start, q_over, params, pick.open_width_m)
        if isinstance(plan, str):
            return ArmPlanResult(None, plan)
        step = self._follow(plan, rest, pick.speeds, plan.width_knots_m[-1])
        if isinstance(step, str):
            return ArmPlanResult(None, step)
        plan = step
        z_over = max((pick.clearance_z_m or -np.inf) + params.carry_height_m,
                     drum.p_WO[2] + params.carry_above_drum_m)
        carry = self._carry_targets(plan.q_knots[-1], z_over, drum, params,
                                    params.closed_width_m)
        entry = self._entry_targets(drum, params, carry[-1].closing_W)
        for targets, speeds in ((carry, params.carry_speeds), (entry, params.speeds)):
            step = self._follow(plan, targets, speeds, params.closed_width_m,
                                params.insertion_clearance_m)
            if isinstance(step, str):
                return ArmPlanResult(None, step)
            plan = step
        # the rise out of the load where it plans: for some grasps the wrist, its roll free,
        # cannot turn back to the axis there, and the retreat goes back along the sweep
        risen = self._follow(plan, self._rise_targets(drum, params, carry[-1].closing_W),
                             params.speeds, params.open_width_m, params.insertion_clearance_m)
        if not isinstance(risen, str):
            result = self._retreat_home_and_check(risen, params, q_end)
            if result.success:
                return result
        return self._retreat_home_and_check(plan, params, q_end)

    def plan_tuck_in(self, q_start: np.ndarray, p_item_W: np.ndarray, drum: DrumAxis,
                     params: LoadParams | None = None, q_end: np.ndarray | None = None
                     ) -> ArmPlanResult:
        """The drum correction (§2.2: "move the robot to a grasping point and put the
        partially-out item back into the drum") for an item seen outside the door at
        ``p_item_W`` (the drum inspector's grasp point on the washer's front face): from
        ``q_start``, carry to the pre-entry point; to ``tuck_standoff_m`` before the item
        and on towards the face, tilted down, until the fingertips are just off it
        (``tuck_approaches``), the fingers closing horizontally across the folds of the
        cloth that hangs there; close; up in front of the face to the pre-entry point and in
        along the axis to the push point, drawing the hanging part up over the lip; release;
        back out along the axis with the fingers open, and to ``q_end``."""
        params = params if params is not None else LoadParams()
        q_end = q_start if q_end is None else q_end
        reasons = []
        for tilt_deg, gap_m in params.tuck_approaches:
            result = self._plan_tuck_in(q_start, np.asarray(p_item_W, float), drum, params,
                                        q_end, np.radians(tilt_deg), gap_m)
            if result.success:
                return result
            reasons.append(f"tilted {tilt_deg:g}°, {gap_m * 1000:g} mm off: {result.reason}")
        return ArmPlanResult(None, "; ".join(reasons))

    def _plan_tuck_in(self, q_start: np.ndarray, p_item: np.ndarray, drum: DrumAxis,
                      params: LoadParams, q_end: np.ndarray, tilt: float, gap_m: float
                      ) -> ArmPlanResult:
        into = -drum.axis_out_W
        out = drum.axis_out_W
        up = np.array([0.0, 0.0, 1.0])
        approach = np.cos(tilt) * into - np.sin(tilt) * up
        closing = np.cross(up, into)  # horizontal, along the face: across the vertical
        closing /= np.linalg.norm(closing)  # folds of cloth hanging down it
        p_tips = p_item - ((p_item - drum.p_WO) @ out - gap_m) * out
        p_touch = p_tips - params.tcp_above_fingertips_m * approach
        p_stand = p_touch - params.tuck_standoff_m * approach
        w_open, w_closed = params.open_width_m, params.closed_width_m
        carry = self._carry_targets(q_start, drum.p_WO[2] + params.tuck_carry_above_drum_m,
                                    drum, params, w_open)
        # the closing axis's sign that needs the least roll (the gripper is symmetric under a
        # half turn about its approach)
        closing = closing if closing @ carry[-1].closing_W >= 0 else -closing
        R_carry = RotationMatrix(np.column_stack(
            [carry[-1].closing_W, np.cross(into, carry[-1].closing_W), into]))
        R_tuck = RotationMatrix(np.column_stack([closing, np.cross(approach, closing),
                                                 approach]))
        R_in = RotationMatrix(np.column_stack([closing, np.cross(into, closing), into]))
        step = params.cartesian_step_m
        p_pre = carry[-1].p_WT
        targets = pose_path_targets("approach", [p_pre, p_stand], R_carry, R_tuck, w_open,
                                    step_m=step)
        targets += [ToolTarget("approach", p, approach, closing, w_open)
                    for p in line_points(p_stand, p_touch, step)]
        targets.append(ToolTarget("close", None, width_m=w_closed, dwell_s=params.close_s))
        p_push = drum.point(params.push_m, -params.push_up_m)
        targets += pose_path_targets("tuck", [p_touch, p_pre, p_push], R_tuck, R_in,
                                     w_closed, step_m=step)
        targets.append(ToolTarget("release", None, width_m=w_open, dwell_s=params.release_s))
        # back off the released cloth and straight back out along the axis, the fingers open:
        # retracing the tuck would drag the cloth out again, and fingers closed here pinch
        # the cloth that still lies between them
        p_off = p_push + params.tuck_back_off_m * out
        targets += [ToolTarget("retreat", p, into, closing, w_open)
                    for p in line_points(p_push, p_off, step)
                    + line_points(p_off, drum.point(params.pre_entry_m), step)]
        self.plant.SetPositions(self.context, self.full(q_start))
        reached = follow_tool_targets(self.plant, self.context, self._arm, self.tcp, carry,
                                      params.carry_speeds, initial_width_m=w_open,
                                      min_distance_m=params.insertion_clearance_m)
        if not reached.success:
            return reached
        plan = self._follow(reached.plan, targets, params.speeds, w_open,
                            params.insertion_clearance_m)
        if isinstance(plan, str):
            return ArmPlanResult(None, plan)
        return self._home_and_check(plan, params, q_end)

    # -- pieces ------------------------------------------------------------------------------

    def _retreat_home_and_check(self, plan: ArmPlan, params: LoadParams, q_end: np.ndarray
                                ) -> ArmPlanResult:
        """The retreat out of the drum and up in front of the door to the carry's height,
        the transit from there to ``q_end``, and the edge-by-edge check of the whole; where
        that transit does not plan, the retreat back along the whole carry to where it
        began.

        Back over the basket, the return transit swept low over its rim: in seed 2001 a
        hand towel dragged along in the carry lay over the rim's corner, 0.6 of it inside,
        until the transit home knocked it off the outside (an ad-hoc trace, README "The
        retreat ends above the door")."""
        result = self._home_and_check(self._retreat(plan, params, "door"), params, q_end)
        if result.success:
            return result
        return self._home_and_check(self._retreat(plan, params, "carry"), params, q_end)

    def _home_and_check(self, plan: ArmPlan, params: LoadParams, q_end: np.ndarray
                        ) -> ArmPlanResult:
        """The transit to ``q_end`` and the edge-by-edge check of the whole."""
        home = self._transit("to_home", plan.q_knots[-1], q_end, params, params.open_width_m)
        if isinstance(home, str):
            return ArmPlanResult(None, home)
        plan = plan.then(home)
        collision = self.first_collision(plan)
        if collision is not None:
            return ArmPlanResult(None, f"the finished plan collides between knots: {collision}")
        return ArmPlanResult(plan)

    def _solve(self, target: ToolTarget, q_seed: np.ndarray, *, restarts: int = 0,
               min_distance_m: float | None = None) -> np.ndarray | str:
        self.plant.SetPositions(self.context, self.full(q_seed))
        ik = solve_tool_ik(self.plant, self.context, self._arm, self.tcp, target.p_WT,
                           target.approach_W, closing_axis_W=target.closing_W,
                           restarts=restarts, min_distance_m=min_distance_m)
        if not ik.success:
            return f"no IK solution at {np.round(target.p_WT, 3)} m ({ik.reason})"
        return ik.q

    def _transit(self, phase: str, q0: np.ndarray, q1: np.ndarray, params: LoadParams,
                 width_m: float) -> ArmPlan | str:
        self.checker.SetPaddingAllRobotEnvironmentPairs(params.transit.clearance_m)
        velocity = np.full(self.plant.num_positions(), params.speeds.joint_speed_rad_s)
        result = plan_transit(self.checker, self.full(q0), self.full(q1), self._moving,
                              velocity, params.transit)
        self.checker.SetPaddingAllRobotEnvironmentPairs(0.0)
        if not result.success:
            # leaving or reaching a pose near the cloth's surfaces within the clearance:
            # fall back to the line without clearance
            line = np.array([self.full(q0), self.full(q1)])
            if not path_is_collision_free(self.checker, line):
                return f"{phase}: {result.reason}"
            q_path = line
        else:
            q_path = result.q_path
        q_arm = q_path[:, self._moving]
        tool = []
        for q in q_arm:
            self.plant.SetPositions(self.context, self.full(q))
            tool.append(self.tcp.CalcPoseInWorld(self.context).translation())
        return joint_path_plan(q_arm, np.array(tool), params.speeds, width_m, phase)

    def _follow(self, plan: ArmPlan, targets: list[ToolTarget], speeds: MotionSpeeds,
                width_m: float, min_distance_m: float | None = None) -> ArmPlan | str:
        self.plant.SetPositions(self.context, self.full(plan.q_knots[-1]))
        result = follow_tool_targets(self.plant, self.context, self._arm, self.tcp, targets,
                                     speeds, initial_width_m=width_m,
                                     min_distance_m=min_distance_m)
        if not result.success:
            return result.reason
        return plan.then(result.plan)

    def _carry_targets(self, q_from: np.ndarray, z_over: float, drum: DrumAxis,
                       params: LoadParams, width_m: float) -> list[ToolTarget]:
        """From the tool pose at ``q_from``: straight up to ``z_over`` (after a pick: over
        the basket, so a slipping item falls back in); then at that height on an arc about
        the arm's base axis (radius and azimuth interpolated: the tool never swings in close
        to the arm) to above the pre-entry point while it turns to point into the drum (the
        smallest rotation between the two approach directions); then straight down in
        front of the door to the pre-entry point."""
        self.plant.SetPositions(self.context, self.full(q_from))
        X_from = self.tcp.CalcPoseInWorld(self.context)
        p_from, R_from = X_from.translation(), X_from.rotation()
        z_over = max(z_over, p_from[2])
        p_over = np.array([p_from[0], p_from[1], z_over])
        R_pre = minimal_rotation(R_from.col(2), -drum.axis_out_W) @ R_from
        step = params.cartesian_step_m
        targets = pose_path_targets("to_drum", [p_from, p_over], R_from, R_from, width_m,
                                    step_m=step) if z_over > p_from[2] + 1e-3 else []
        p_pre = drum.point(params.pre_entry_m)
        p_above_pre = np.array([p_pre[0], p_pre[1], max(z_over, p_pre[2])])
        arc = cylindrical_arc(p_over, p_above_pre, self._base_W,
                              max(2, int(np.ceil(np.linalg.norm(p_over[:2]) * np.pi / step))))
        targets += pose_path_targets("to_drum", arc, R_from, R_pre, width_m, step_m=step)
        targets += pose_path_targets("to_drum", [p_above_pre, p_pre], R_pre, R_pre, width_m,
                                     step_m=step)
        return targets

    @staticmethod
    def _entry_targets(drum: DrumAxis, params: LoadParams, closing: np.ndarray
                       ) -> list[ToolTarget]:
        """From the pre-entry point: the entry along the axis; the push deeper and up (tilting
        up), which draws the garment's tail in over the lip; the release, and the open fingers
        drawn back along their approach out of the released cloth (``release_clear_m``);
        the sweep, the fingers still open and their roll free, down and in again low over
        the drum floor, pushing the load down and in (`_rise_targets` take them up out of
        it). The fingers do not close again before the next pick: wherever they close near
        the released cloth, they can pinch it (see ``release_clear_m``)."""
        into = -drum.axis_out_W
        p_pre, p_in = drum.point(params.pre_entry_m), drum.point(params.entry_m)
        p_push = drum.point(params.push_m, -params.push_up_m)
        tilt = np.radians(params.push_tilt_deg)
        w = params.closed_width_m
        targets = [ToolTarget("entry", p, into, closing, w)
                    for p in line_points(p_pre, p_in, params.cartesian_step_m)]
        push = line_points(p_in, p_push, params.cartesian_step_m)
        for k, p in enumerate(push, start=1):
            a = tilt * k / len(push)
            approach = np.cos(a) * into + np.sin(a) * np.array([0.0, 0.0, 1.0])
            targets.append(ToolTarget("push", p, approach, closing, w))
        targets.append(ToolTarget("release", None, width_m=params.open_width_m,
                                  dwell_s=params.release_s))
        released = targets[-2].approach_W
        p_clear = p_push - params.release_clear_m * released
        targets += [ToolTarget("release", p, released, closing, params.open_width_m)
                    for p in line_points(p_push, p_clear, params.cartesian_step_m)]

        sweeping = _sweeping_approach(drum, params)
        p_back = drum.point(params.entry_m + params.sweep_back_m, params.sweep_down_m)
        p_deep = drum.point(params.push_m, params.sweep_down_m)
        w_open = params.open_width_m
        R_released = tool_rotation(released, closing)
        R_sweeping = tool_rotation(sweeping, closing)
        targets += pose_path_targets("sweep", [p_clear, p_back], R_released, R_sweeping, w_open,
                                     step_m=params.cartesian_step_m)
        targets += pose_path_targets("sweep", [p_back, p_deep], R_sweeping, R_sweeping, w_open,
                                     step_m=params.cartesian_step_m)
        # the fingers sweep with their roll free: a roll fixed by the grasp's yaw runs the
        # wrist into a joint limit at the low point for some yaws
        return [replace(t, closing_W=None) if t.phase == "sweep" and t.p_WT is not None
                else t for t in targets]

    @staticmethod
    def _rise_targets(drum: DrumAxis, params: LoadParams, closing: np.ndarray
                      ) -> list[ToolTarget]:
        """From the sweep's deep low end up to the axis at the push's depth, out of the load
        it pushed in, turning back to the drum's axis; the fingers open, their roll free (the
        retreat leaves from there)."""
        sweeping = _sweeping_approach(drum, params)
        targets = pose_path_targets(
            "rise", [drum.point(params.push_m, params.sweep_down_m), drum.point(params.push_m)],
            tool_rotation(sweeping, closing), tool_rotation(-drum.axis_out_W, closing),
            params.open_width_m, step_m=params.cartesian_step_m)
        return [replace(t, closing_W=None) for t in targets]

    @staticmethod
    def _retreat(plan: ArmPlan, params: LoadParams, back_to: str) -> ArmPlan:
        """Back out along the knots since the carry began, in reverse (the same joint
        positions, so the same collision-free path; dwells skipped), fingers open, out of
        the drum and up in front of the door to the carry's height (``back_to="door"``: the
        knot where the carry's arc ended, above the pre-entry point), or on to where the
        carry started (``"carry"``: above the basket after a pick); but not along the push's
        and the release's, which would take the fingers into the released cloth again, nor,
        after a rise, along the sweep's: from the rise's end, on the axis at the push's
        depth, the fingers go straight to the entry's end. Back along the sweep's low path
        they dragged the load they had just pushed in out over the lip again (seed 2004's
        polo: from 0.94 of it inside to 0.76; leaving from the axis, 0.90). (The finished
        plan is checked edge by edge, these shortcuts too.)"""
        phases = np.array(plan.phase_of_knot)
        carry = np.flatnonzero(phases == "to_drum")
        if back_to == "door":  # the first knot of the carry's way down in front of the door
            xy = plan.tool_points_W[carry, :2]
            away = np.flatnonzero(np.linalg.norm(xy - xy[-1], axis=1) > 1e-3)
            first = int(carry[away[-1] + 1]) if len(away) else int(carry[0]) - 1
        elif back_to == "carry":
            first = int(carry[0]) - 1
        else:
            raise ValueError(f"_retreat: back_to must be 'door' or 'carry', got {back_to!r}")
        last = len(phases) - 1
        skip = ("push", "release", "sweep", "rise") if phases[last] == "rise" \
            else ("push", "release")
        keep = [k for k in range(last, first - 1, -1)
                if (k == first or not np.array_equal(plan.q_knots[k], plan.q_knots[k - 1]))
                and (k == last or phases[k] not in skip)]
        q, p = plan.q_knots[keep], plan.tool_points_W[keep]
        speeds = params.speeds
        dt = [max(0.25 * speeds.min_segment_s,
                  float(np.max(np.abs(q[i + 1] - q[i]))) / speeds.joint_speed_rad_s,
                  float(np.linalg.norm(p[i + 1] - p[i])) / speeds.tool_speed_m_s)
              for i in range(len(keep) - 1)]
        back = ArmPlan(np.concatenate([[0.0], np.cumsum(dt)]), q,
                       np.full(len(keep), params.open_width_m),
                       ("start",) + ("retreat",) * (len(keep) - 1), p)
        return plan.then(back)


def _sweeping_approach(drum: DrumAxis, params: LoadParams) -> np.ndarray:
    """The sweep's approach: into the drum, tilted down by ``sweep_tilt_deg``."""
    a = np.radians(params.sweep_tilt_deg)
    return np.cos(a) * -drum.axis_out_W + np.sin(a) * np.array([0.0, 0.0, -1.0])


def finger_positions(width_m: float, n_fingers: int) -> np.ndarray:
    """A gripper's finger joint positions at the finger width ``width_m``, in the station's
    gripper drivers' (Schunk WSG) convention: two fingers at ∓width/2, or one moving finger
    at the width."""
    if n_fingers == 2:
        return np.array([-0.5 * width_m, 0.5 * width_m])
    if n_fingers == 1:
        return np.array([width_m])
    raise ValueError(f"finger_positions: a gripper with 1 or 2 finger joints, got {n_fingers}")


def cylindrical_arc(p0: np.ndarray, p1: np.ndarray, center_W: np.ndarray, n: int
                    ) -> list[np.ndarray]:
    """``n + 1`` points from ``p0`` to ``p1`` with the radius and azimuth about the vertical
    axis through ``center_W``, and the height, each interpolated linearly."""
    d0, d1 = p0[:2] - center_W[:2], p1[:2] - center_W[:2]
    r0, r1 = np.linalg.norm(d0), np.linalg.norm(d1)
    a0 = np.arctan2(d0[1], d0[0])
    da = (np.arctan2(d1[1], d1[0]) - a0 + np.pi) % (2 * np.pi) - np.pi
    points = []
    for s in np.linspace(0.0, 1.0, n + 1):
        r, a = (1 - s) * r0 + s * r1, a0 + s * da
        points.append(np.array([center_W[0] + r * np.cos(a), center_W[1] + r * np.sin(a),
                                (1 - s) * p0[2] + s * p1[2]]))
    return points

"""``UnfoldSequencer``: the unfolding task's state machine (Estévez et al. §3: perceive →
pick and place → repeat until the garment is flat).

Modes (abstract state, advanced by a periodic unrestricted update):

* ``wait`` — hold the arm until the next perception time (the cloth has settled and the
  camera has rendered it);
* ``perceive`` is instantaneous: the unfold planner's plan is read once (timed). ``ok`` →
  the pick and place is planned (`systems.planning.place_plan`: the fingertips close on the
  picked layer and turn it over the fold; a place beyond the table's visible edge less
  ``PlaceParams.place_margin_m`` (the plan's ``support_xy_W``) or out of reach is moved back
  toward the pick, ``PLACE_FRACTIONS``) and executed; ``already
  unfolded`` or ``no garment`` → ``done``; a failed stage or an unreachable pick or place →
  ``done`` with the reason;
* ``execute`` — follow the motion plan, which ends back where the arm perceived from (out
  of the camera's view); then ``wait`` ``settle_s`` and perceive again, until
  ``max_actions`` actions have been made (the last one is still perceived, so the status
  says whether the garment ended flat).

Each perception is recorded as an :class:`UnfoldStep` (the plan and what followed).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from systems.planning.arm_plan import ArmPlan
from systems.planning.place_plan import PlaceParams, plan_pick_place
from systems.planning.tool_path import joint_path_plan
from systems.unfolding.planner import ALREADY_UNFOLDED, NO_GARMENT, OK, UnfoldPlan
from systems.unfolding.support import place_fraction_within

# Ours: when the mirrored place point is out of the arm's reach, the place is moved back
# toward the pick, to these fractions of the pick → place distance: a fold laid back most
# of the way covers more than one left folded. Each is capped at the share of the way that
# stays on the table (`systems.unfolding.support.place_fraction_within`).
PLACE_FRACTIONS = (1.0, 0.85, 0.7, 0.55)


def shortened_place(pick_W: np.ndarray, place_W: np.ndarray, fraction: float) -> np.ndarray:
    """The place point pick + f (place − pick) for the fraction f, at the place point's
    height."""
    pick_W, place_W = np.asarray(pick_W, float), np.asarray(place_W, float)
    p = pick_W + fraction * (place_W - pick_W)
    p[2] = place_W[2]
    return p


@dataclass(frozen=True, eq=False)
class UnfoldStep:
    """One perception and the action that followed it.

    ``time_s`` when the plan was read; ``plan`` the unfold plan; ``planning_time_s`` its
    wall time; ``executed`` whether a pick and place was planned and started;
    ``motion_time_s`` the wall time of the motion planning; ``reason`` why no action followed
    (flat, no garment, a failed stage, unreachable, no place on the table, the action
    limit); ``place_W`` the place executed and ``place_fraction`` its share of the plan's
    pick → place distance (shortened to stay on the table or within reach; NaN when no
    action followed).
    """

    time_s: float
    plan: UnfoldPlan
    planning_time_s: float
    executed: bool
    motion_time_s: float
    reason: str
    place_W: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    place_fraction: float = float("nan")


@dataclass(frozen=True, eq=False)
class UnfoldStatus:
    """``mode`` (wait, execute, done), ``phase`` of the motion being executed, ``steps``
    (one per perception), ``actions`` executed so far, ``reason`` why the task ended."""

    mode: str = "wait"
    phase: str = ""
    steps: tuple[UnfoldStep, ...] = ()
    actions: int = 0
    reason: str = ""


@dataclass(frozen=True, eq=False)
class _TaskState:
    status: UnfoldStatus
    plan: ArmPlan | None
    start_s: float
    next_perception_s: float
    q_hold: np.ndarray
    q_view: np.ndarray  # where the arm perceives from (its measured start: out of view)


class UnfoldSequencer(LeafSystem):
    """Perceive, pick and place, settle, repeat.

    .. pydrake_system::

        name: UnfoldSequencer
        input_ports:
        - unfold_plan
        - arm_state
        output_ports:
        - arm_position
        - gripper_position
        - status

    ``unfold_plan`` is the `UnfoldPlanner`'s ``plan``; ``arm_state`` the arm's measured
    [q; v]; ``arm_position`` / ``gripper_position`` the commands for the station's
    ``arm.position`` / ``gripper.position``; ``status`` an :class:`UnfoldStatus`.
    """

    def __init__(self, plant: MultibodyPlant, arm_name: str, tcp_frame_name: str,
                 tcp_model_name: str, table_z_m: float,
                 params: PlaceParams | None = None, *, perceive_at_s: float = 0.5,
                 settle_s: float = 1.5, max_actions: int = 3, period_s: float = 0.05) -> None:
        """
        Args:
            plant: a finalized planning model of the station (not the simulated plant).
            arm_name, tcp_frame_name, tcp_model_name: the arm and its tool frame.
            table_z_m: the table top's height (the fingertips never go below it).
            params: the pick and place motion.
            perceive_at_s: the first perception; ``settle_s`` after each action the next.
            max_actions: N, the most pick-and-place actions.
        """
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("UnfoldSequencer: the planning plant must be finalized")
        if int(max_actions) < 1:
            raise ValueError(f"UnfoldSequencer: max_actions must be >= 1, got {max_actions}")
        for name, value in (("perceive_at_s", perceive_at_s), ("settle_s", settle_s)):
            if not value >= 0:
                raise ValueError(f"UnfoldSequencer: {name} must be >= 0, got {value}")
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._arm = plant.GetModelInstanceByName(arm_name)
        self._tcp = plant.GetFrameByName(tcp_frame_name,
                                         plant.GetModelInstanceByName(tcp_model_name))
        self._n = plant.num_positions(self._arm)
        # Commanded until the simulator's initialization holds the measured configuration.
        q_initial = plant.GetPositions(self._plant_context, self._arm)
        self._table_z = float(table_z_m)
        self._params = params if params is not None else PlaceParams()
        self._settle_s = float(settle_s)
        self._max_actions = int(max_actions)
        self._plan_in = self.DeclareAbstractInputPort(
            "unfold_plan", AbstractValue.Make(UnfoldPlan.no_garment("not connected")))
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * self._n)
        self._state = self.DeclareAbstractState(AbstractValue.Make(
            _TaskState(UnfoldStatus(), None, 0.0, float(perceive_at_s), q_initial.copy(),
                       q_initial.copy())))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._hold_measured)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        timed = {self.all_state_ticket(), self.time_ticket()}
        self.DeclareVectorOutputPort("arm_position", self._n, self._calc_arm,
                                     prerequisites_of_calc=timed)
        self.DeclareVectorOutputPort("gripper_position", 1, self._calc_gripper,
                                     prerequisites_of_calc=timed)
        self.DeclareAbstractOutputPort("status", lambda: AbstractValue.Make(UnfoldStatus()),
                                       self._calc_status, prerequisites_of_calc=timed)

    @property
    def params(self) -> PlaceParams:
        return self._params

    def _task(self, context: Context) -> _TaskState:
        return context.get_abstract_state(int(self._state)).get_value()

    def _set(self, state: State, task: _TaskState) -> None:
        state.get_mutable_abstract_state(int(self._state)).set_value(task)

    def _hold_measured(self, context: Context, state: State) -> None:
        """Seeds the command from the measured arm (ARCHITECTURE §8): until its first
        plan, the arm holds where it is, and it perceives from there after every action."""
        q = self._arm_state.Eval(context)[: self._n].copy()
        self._set(state, replace(self._task(context), q_hold=q, q_view=q.copy()))

    def _back_to_view(self, plan: ArmPlan, q_view: np.ndarray) -> ArmPlan:
        """``plan`` followed by a joint-space move back to ``q_view`` (phase ``clear_view``),
        so that the next perception does not see the arm over the garment."""
        self._plant.SetPositions(self._plant_context, self._arm, q_view)
        p_view = self._tcp.CalcPoseInWorld(self._plant_context).translation()
        return plan.then(joint_path_plan(
            np.vstack([plan.q_knots[-1], q_view]), np.vstack([plan.tool_points_W[-1], p_view]),
            self._params.pick.speeds, plan.width_knots_m[-1], "clear_view"))

    def _update(self, context: Context, state: State) -> None:
        task = self._task(context)
        t = context.get_time()
        status = task.status
        if status.mode == "done":
            return
        if status.mode == "execute":
            if t - task.start_s >= task.plan.duration_s:
                self._set(state, replace(task, status=replace(status, mode="wait", phase=""),
                                         next_perception_s=t + self._settle_s,
                                         q_hold=task.plan.q_knots[-1]))
            return
        if t < task.next_perception_s:
            return
        start = time.perf_counter()
        plan: UnfoldPlan = self._plan_in.Eval(context)
        planning_s = time.perf_counter() - start
        q = self._arm_state.Eval(context)[: self._n]
        step = UnfoldStep(t, plan, planning_s, False, float("nan"), "")

        def finish(reason: str) -> None:
            done = replace(status, mode="done", phase="done",
                           steps=(*status.steps, replace(step, reason=reason)), reason=reason)
            self._set(state, replace(task, status=done, plan=None, q_hold=q))

        if plan.status == ALREADY_UNFOLDED:
            return finish(f"{ALREADY_UNFOLDED}: {plan.reason}")
        if plan.status == NO_GARMENT:
            return finish(f"{NO_GARMENT}: {plan.reason}")
        if plan.status != OK:
            return finish(f"{plan.status}: {plan.reason}")
        if status.actions >= self._max_actions:
            return finish(f"{self._max_actions} actions made (the limit)")
        start = time.perf_counter()
        # The fingertips close into the picked flap: the plan's depth below its surface.
        params = replace(self._params, pick=replace(self._params.pick,
                                                    grasp_depth_m=plan.pick_depth_m))
        on_table = place_fraction_within(plan.pick_W, plan.place_W, plan.support_xy_W,
                                         self._params.place_margin_m)
        if not on_table > 0:
            return finish("no place on the table: the pick lies at the table's visible edge "
                          f"and the place {np.round(plan.place_W, 3).tolist()} beyond it")
        for fraction in dict.fromkeys(min(f, on_table) for f in PLACE_FRACTIONS):
            place_W = shortened_place(plan.pick_W, plan.place_W, fraction)
            self._plant.SetPositions(self._plant_context, self._arm, q)
            motion = plan_pick_place(self._plant, self._plant_context, self._arm, self._tcp,
                                     plan.pick_W, place_W, self._table_z, params)
            if motion.success:
                break
        motion_s = time.perf_counter() - start
        if not motion.success:
            step = replace(step, motion_time_s=motion_s)
            return finish(f"no motion for the pick and place: {motion.reason}")
        step = replace(step, executed=True, motion_time_s=motion_s, place_W=place_W,
                       place_fraction=fraction)
        running = replace(status, mode="execute", phase=motion.plan.phase_at(0.0),
                          steps=(*status.steps, step), actions=status.actions + 1)
        self._set(state, replace(task, status=running, start_s=t,
                                 plan=self._back_to_view(motion.plan, task.q_view)))

    def _calc_arm(self, context: Context, output: BasicVector) -> None:
        task = self._task(context)
        if task.status.mode == "execute":
            t = min(context.get_time() - task.start_s, task.plan.duration_s)
            output.SetFromVector(task.plan.arm_trajectory.value(t).ravel())
        else:
            output.SetFromVector(task.q_hold)

    def _calc_gripper(self, context: Context, output: BasicVector) -> None:
        task = self._task(context)
        if task.status.mode == "execute":
            output.SetFromVector([task.plan.width_at(context.get_time() - task.start_s)])
        else:
            output.SetFromVector([self._params.pick.open_width_m])

    def _calc_status(self, context: Context, output: AbstractValue) -> None:
        task = self._task(context)
        status = task.status
        if status.mode == "execute":
            status = replace(status, phase=task.plan.phase_at(context.get_time() - task.start_s))
        output.set_value(status)

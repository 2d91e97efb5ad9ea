"""``PickSequencer``: the task state machine of one top-down pick (bin picking).

Modes (abstract state, advanced by a periodic unrestricted update as in the Drake course's
clutter-clearing planner):

* ``wait`` — hold the arm still until ``perceive_at_s`` (the cameras have rendered, the cloth
  has settled); then read the grasp selector's ranked candidates once (timed), and plan the
  pick of the best candidate that has a motion plan (`systems.planning.pick_plan`), trying up
  to ``max_candidates`` in rank order;
* ``execute`` — follow the plan's joint trajectory and gripper widths;
* ``done`` — hold the last command; the status says whether the plan ran to its end or why
  nothing was attempted (an empty bin, no reachable candidate).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from systems.grasp.types import GraspCandidate, GraspResult
from systems.planning.arm_plan import ArmPlan
from systems.planning.pick_plan import PickParams, plan_pick


@dataclass(frozen=True)
class PickStatus:
    """What the sequencer is doing and what it chose.

    ``mode`` is ``wait``, ``execute`` or ``done``; ``phase`` the pick phase being executed
    (`systems.planning.pick_plan.PHASES`, ``done`` at the end); ``attempted`` whether a pick
    was planned and started; ``candidate`` and ``candidate_rank`` (0 = the selector's best)
    the grasp being picked; ``num_candidates`` how many the selector returned;
    ``selection_time_s`` the wall time of the grasp selection; ``plan_time_s`` of the motion
    planning; ``reason`` why nothing was attempted, or the selector's empty-result reason.
    """

    mode: str = "wait"
    phase: str = ""
    attempted: bool = False
    candidate: GraspCandidate | None = None
    candidate_rank: int = -1
    num_candidates: int = 0
    selection_time_s: float = float("nan")
    plan_time_s: float = float("nan")
    start_time_s: float = float("nan")
    reason: str = ""


@dataclass(frozen=True)
class _TaskState:
    status: PickStatus
    plan: ArmPlan | None
    q_hold: np.ndarray


class PickSequencer(LeafSystem):
    """Perceive once, plan, pick, lift and hold.

    .. pydrake_system::

        name: PickSequencer
        input_ports:
        - grasp_candidates
        - arm_state
        output_ports:
        - arm_position
        - gripper_position
        - status

    ``grasp_candidates`` is a `systems.grasp.GraspResult` (ranked, world frame);
    ``arm_state`` the arm's measured [q; v]. ``arm_position`` (n) and ``gripper_position``
    (1, finger width in m) are the commands for the station's ``arm.position`` and
    ``gripper.position``; ``status`` a :class:`PickStatus`.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        arm_name: str,
        tcp_frame_name: str,
        tcp_model_name: str,
        params: PickParams | None = None,
        *,
        perceive_at_s: float = 0.3,
        period_s: float = 0.05,
        max_candidates: int = 5,
    ) -> None:
        """
        Args:
            plant: a finalized planning model of the station (its own plant, not the
                simulated one: the same system runs against hardware).
            arm_name, tcp_frame_name, tcp_model_name: the arm's model instance and the tool
                frame (a parallel gripper's TCP: +z approach, +x closing axis).
            params: the pick motion (default `PickParams()`).
            perceive_at_s: when to read the grasp candidates.
            period_s: the update period of the state machine.
            max_candidates: how many candidates to try to plan, in rank order.
        """
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("PickSequencer: the planning plant must be finalized")
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._arm = plant.GetModelInstanceByName(arm_name)
        self._tcp = plant.GetFrameByName(tcp_frame_name, plant.GetModelInstanceByName(
            tcp_model_name))
        n = plant.num_positions(self._arm)
        # Commanded until the simulator's initialization holds the measured configuration.
        q_initial = plant.GetPositions(self._plant_context, self._arm)
        self._n = n
        self._params = params if params is not None else PickParams()
        self._perceive_at_s = float(perceive_at_s)
        self._max_candidates = int(max_candidates)
        self._grasps = self.DeclareAbstractInputPort(
            "grasp_candidates", AbstractValue.Make(GraspResult.empty("entropy", "empty_input",
                                                                     "not connected")))
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * n)
        self._state = self.DeclareAbstractState(AbstractValue.Make(
            _TaskState(PickStatus(), None, q_initial.copy())))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._hold_measured)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.DeclareVectorOutputPort("arm_position", n, self._calc_arm,
                                     prerequisites_of_calc={self.all_state_ticket(),
                                                            self.time_ticket()})
        self.DeclareVectorOutputPort("gripper_position", 1, self._calc_gripper,
                                     prerequisites_of_calc={self.all_state_ticket(),
                                                            self.time_ticket()})
        self.DeclareAbstractOutputPort(
            "status", lambda: AbstractValue.Make(PickStatus()), self._calc_status,
            prerequisites_of_calc={self.all_state_ticket(), self.time_ticket()})

    @property
    def params(self) -> PickParams:
        return self._params

    # -- the state machine -------------------------------------------------------------------

    def _task(self, context: Context) -> _TaskState:
        return context.get_abstract_state(int(self._state)).get_value()

    def _hold_measured(self, context: Context, state: State) -> None:
        """Seeds the command from the measured arm (ARCHITECTURE §8): until its plan, the
        arm holds where it is."""
        state.get_mutable_abstract_state(int(self._state)).set_value(replace(
            self._task(context), q_hold=self._arm_state.Eval(context)[: self._n].copy()))

    def _update(self, context: Context, state: State) -> None:
        task = self._task(context)
        t = context.get_time()
        if task.status.mode == "execute" and t - task.status.start_time_s >= task.plan.duration_s:
            status = replace(task.status, mode="done", phase="done")
            state.get_mutable_abstract_state(int(self._state)).set_value(
                _TaskState(status, task.plan, task.plan.q_knots[-1]))
            return
        if task.status.mode != "wait" or t < self._perceive_at_s:
            return
        start = time.perf_counter()
        result: GraspResult = self._grasps.Eval(context)
        selection_s = time.perf_counter() - start
        q = self._arm_state.Eval(context)[: self._n]
        status = PickStatus(mode="done", phase="done", num_candidates=len(result.candidates),
                            selection_time_s=selection_s)
        if result.is_empty:
            status = replace(status, reason=f"no grasp: {result.status}: {result.reason}")
            state.get_mutable_abstract_state(int(self._state)).set_value(
                _TaskState(status, None, q))
            return
        start = time.perf_counter()
        self._plant.SetPositions(self._plant_context, self._arm, q)
        reasons = []
        for rank, candidate in enumerate(result.candidates[: self._max_candidates]):
            planned = plan_pick(self._plant, self._plant_context, self._arm, self._tcp,
                                candidate.position_m, candidate.rotation_matrix, self._params)
            if planned.success:
                status = replace(status, mode="execute", phase=planned.plan.phase_at(0.0),
                                 attempted=True, candidate=candidate, candidate_rank=rank,
                                 plan_time_s=time.perf_counter() - start, start_time_s=t)
                state.get_mutable_abstract_state(int(self._state)).set_value(
                    _TaskState(status, planned.plan, q))
                return
            reasons.append(f"#{rank}: {planned.reason}")
        status = replace(status, plan_time_s=time.perf_counter() - start,
                         reason="no reachable candidate: " + "; ".join(reasons))
        state.get_mutable_abstract_state(int(self._state)).set_value(_TaskState(status, None, q))

    # -- outputs -----------------------------------------------------------------------------

    def _plan_time(self, context: Context, task: _TaskState) -> float:
        return context.get_time() - task.status.start_time_s

    def _calc_arm(self, context: Context, output: BasicVector) -> None:
        task = self._task(context)
        if task.status.mode == "execute":
            t = min(self._plan_time(context, task), task.plan.duration_s)
            output.SetFromVector(task.plan.arm_trajectory.value(t).ravel())
        else:
            output.SetFromVector(task.q_hold)

    def _calc_gripper(self, context: Context, output: BasicVector) -> None:
        task = self._task(context)
        if task.plan is None:
            output.SetFromVector([self._params.open_width_m])
        else:
            output.SetFromVector([task.plan.width_at(self._plan_time(context, task))])

    def _calc_status(self, context: Context, output: AbstractValue) -> None:
        task = self._task(context)
        status = task.status
        if status.mode == "execute":
            status = replace(status, phase=task.plan.phase_at(self._plan_time(context, task)))
        output.set_value(status)

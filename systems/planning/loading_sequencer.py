"""``LoadingSequencer``: the washer-loading task state machine (``washing_machine_loading_mgac.md``
§2.2–§2.4, Fig. 9).

Modes (abstract state, advanced by a periodic unrestricted update as in the Drake course's
clutter-clearing planner); the arm waits in the *inspection pose* (its initial pose, in which
the inspectors took their empty references) whenever it looks:

* ``locate_drum`` — at ``start_s``, read the drum inspector once: the tag gives the drum
  axis (`systems.planning.load_plan.DrumAxis`); no tag → ``done`` with the reason;
* ``pick`` — read the grasp selector's ranked candidates; none → ``done``, with the reason
  ``basket empty`` only when the selector saw no cloth (``flat``: nothing rises above the
  basket floor; ``no_cluster``: no garment-coloured region) and ``no grasp found`` when it
  saw cloth but no grasp on it (``no_wrinkle``, ``no_collar``, no depth); else
  plan the load of the best candidate that has a collision-free plan (up to
  ``max_candidates``) and ``execute`` it; each load starts an **attempt**;
* ``execute`` — follow the plan (pick, carry over the basket, pre-entry, entry, push,
  release, retreat, back to the inspection pose);
* ``wait`` — hold still until the queued mode is due: ``start_s`` at the start, ``settle_s``
  after every plan (the cloth settles before the cameras look);
* ``inspect_drum`` — an item partly outside: the attempt is ``partial`` (if nothing was
  recorded yet) and, while the attempt has corrections left, a **drum correction** is planned
  (`LoadPlanner.plan_tuck_in`: grasp the cloth hanging down the washer's face at the
  reported point, lift it to the opening and tuck it deep into the drum) and executed, then
  the drum is inspected again; otherwise ``inspect_floor``;
* ``inspect_floor`` — an item on the floor: the attempt is ``fell`` (if nothing was recorded
  yet) and, with corrections left, a **floor correction** (grasp it from the floor and load
  it) is executed, then the drum is inspected again; a clean floor closes the attempt
  (``complete`` if nothing else was recorded) and the next attempt starts with ``pick``,
  until ``max_attempts``;
* ``done`` — hold the inspection pose; the status says why.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from systems.grasp.types import GraspResult
from systems.inspection.types import STATUS_OK, DrumReport, FloorReport
from systems.planning.arm_plan import ArmPlan
from systems.planning.load_plan import DrumAxis, LoadParams, LoadPlanner
from systems.planning.pick_plan import PickParams

OUTCOMES = ("complete", "partial", "fell")


@dataclass(frozen=True)
class Correction:
    """One recovery: ``kind`` ``drum`` or ``floor``, whether a plan was found and run."""

    kind: str
    executed: bool
    start_time_s: float
    reason: str = ""


@dataclass(frozen=True)
class Attempt:
    """One loading attempt: the first inspection's ``outcome`` (``complete``, ``partial`` or
    ``fell``; empty while unknown) and the corrections that followed it."""

    index: int
    start_time_s: float
    candidate_rank: int
    grasp_W: tuple[float, float, float]
    outcome: str = ""
    corrections: tuple[Correction, ...] = ()
    end_time_s: float = float("nan")


@dataclass(frozen=True)
class LoadingStatus:
    """What the task is doing (``mode``, the plan ``phase``), its attempts, why it ended."""

    mode: str = "wait"
    phase: str = ""
    attempts: tuple[Attempt, ...] = ()
    drum: DrumAxis | None = None
    selection_time_s: tuple[float, ...] = ()
    plan_time_s: tuple[float, ...] = ()
    reason: str = ""

    @property
    def current(self) -> Attempt | None:
        return self.attempts[-1] if self.attempts else None


@dataclass(frozen=True)
class _Task:
    status: LoadingStatus
    plan: ArmPlan | None = None
    plan_start_s: float = float("nan")
    wait_until_s: float = 0.0
    next_mode: str = ""
    reports: tuple = field(default_factory=tuple)  # (time, kind, report) of each inspection
    q_hold: np.ndarray | None = None  # held instead of q_inspect (the arm started elsewhere)


@dataclass(frozen=True)
class LoadingParams:
    """The task's limits and its motions (picks from the basket and from the floor; the
    drum correction's reach-in is part of ``load``)."""

    basket_pick: PickParams
    floor_pick: PickParams
    load: LoadParams = field(default_factory=LoadParams)
    start_s: float = 0.3
    settle_s: float = 1.5
    max_attempts: int = 8
    # per attempt; the paper corrects until the garment is in (§4: "the recovery modules
    # ensured the completion of the loading"); in a full drum two tuck-ins left 1 % of a
    # garment out in two of the benchmark's five episodes, and a third did not bring it in
    # either (README, "Rerun with up to three corrections per attempt")
    max_corrections: int = 3
    max_candidates: int = 5
    # a floor pick's approach leans this far from vertical, away from the arm's base; each
    # lean is tried in turn until one plans (near the base only a vertical one reaches)
    floor_leans_deg: tuple[float, ...] = (20.0, 0.0)
    start_pose_tolerance_rad: float = 0.02  # measured start vs q_inspect, per joint

    def __post_init__(self) -> None:
        if self.max_attempts < 1 or self.max_corrections < 0 or self.max_candidates < 1:
            raise ValueError("LoadingParams: max_attempts and max_candidates must be >= 1, "
                             "max_corrections >= 0")


class LoadingSequencer(LeafSystem):
    """Load the washer from the basket, inspect, correct.

    .. pydrake_system::

        name: LoadingSequencer
        input_ports:
        - grasp_candidates
        - drum_report
        - floor_report
        - arm_state
        output_ports:
        - arm_position
        - gripper_position
        - status

    ``grasp_candidates`` a `systems.grasp.GraspResult` (ranked, world frame); ``drum_report``
    and ``floor_report`` the inspectors' reports; ``arm_state`` the arm's measured [q; v].
    ``arm_position`` (n) and ``gripper_position`` (1, m) command the station's ``arm.position``
    and ``gripper.position``; ``status`` a :class:`LoadingStatus`.
    """

    def __init__(self, planner: LoadPlanner, q_inspect: np.ndarray, params: LoadingParams,
                 *, period_s: float = 0.05) -> None:
        """
        Args:
            planner: the load planner on the station's planning model (never the simulated
                plant: the same system runs against hardware).
            q_inspect: the arm's inspection pose (where the inspectors' references were
                taken); commanded until the first plan, and the end of every plan.
            params: limits and motions.
            period_s: the state machine's update period.
        """
        super().__init__()
        self._planner = planner
        n = planner.plant.num_positions(planner.arm)
        q_inspect = np.asarray(q_inspect, dtype=float).reshape(-1)
        if q_inspect.shape != (n,):
            raise ValueError(f"LoadingSequencer: q_inspect has {q_inspect.size} values, the "
                             f"arm has {n} joints")
        if not planner.is_collision_free(q_inspect):
            raise ValueError("LoadingSequencer: the inspection pose is in collision")
        self._n, self._q_inspect, self._params = n, q_inspect, params
        self._grasps = self.DeclareAbstractInputPort(
            "grasp_candidates", AbstractValue.Make(GraspResult.empty("mgac", "empty_input",
                                                                     "not connected")))
        self._drum = self.DeclareAbstractInputPort(
            "drum_report", AbstractValue.Make(DrumReport.empty("no_reference", "not connected")))
        self._floor = self.DeclareAbstractInputPort(
            "floor_report", AbstractValue.Make(FloorReport(status="no_reference",
                                                           reason="not connected")))
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * n)
        self._state = self.DeclareAbstractState(AbstractValue.Make(
            _Task(LoadingStatus(), wait_until_s=params.start_s, next_mode="locate_drum")))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._check_start_pose)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        tickets = {self.all_state_ticket(), self.time_ticket()}
        self.DeclareVectorOutputPort("arm_position", n, self._calc_arm,
                                     prerequisites_of_calc=tickets)
        self.DeclareVectorOutputPort("gripper_position", 1, self._calc_gripper,
                                     prerequisites_of_calc=tickets)
        self.DeclareAbstractOutputPort("status", lambda: AbstractValue.Make(LoadingStatus()),
                                       self._calc_status, prerequisites_of_calc=tickets)

    @property
    def params(self) -> LoadingParams:
        return self._params

    def reports(self, context: Context) -> tuple:
        """Every inspection so far: (time s, ``drum``/``floor``, report)."""
        return self._task(context).reports

    def inspect_now(self, context: Context) -> None:
        """Starts an attempt at the drum inspection in ``context``, as if a load had just
        ended, e.g. to check and correct a load made by hand or before a restart; the task
        then goes on as after any load (``candidate_rank`` −1, ``grasp_W`` NaN: no grasp).

        Raises:
            ValueError: the drum is not located yet, or the task is executing, waiting or
                done (call it when ``status.mode`` is ``pick``).
        """
        task = self._task(context)
        if task.status.mode != "pick" or task.status.drum is None:
            raise ValueError(f"inspect_now: the task is in mode '{task.status.mode}'; it "
                             "needs the drum located and the task about to pick")
        attempt = Attempt(len(task.status.attempts), context.get_time(), -1, (np.nan,) * 3)
        status = replace(task.status, mode="inspect_drum",
                         attempts=(*task.status.attempts, attempt))
        context.get_mutable_abstract_state(int(self._state)).set_value(
            replace(task, status=status))

    # -- the state machine -------------------------------------------------------------------

    def _task(self, context: Context) -> _Task:
        return context.get_abstract_state(int(self._state)).get_value()

    def _check_start_pose(self, context: Context, state: State) -> None:
        """The task starts at the inspection pose, where the drum and floor references are
        taken: an arm measured elsewhere (a hardware run, ARCHITECTURE §8) is held where it
        is and the task ends with the reason, instead of jumping to ``q_inspect``."""
        q = np.asarray(self._arm_state.Eval(context)[: self._n], dtype=float)
        error = np.abs(q - self._q_inspect)
        if error.max() <= self._params.start_pose_tolerance_rad:
            return
        joint = int(np.argmax(error))
        task = self._done(self._task(context), (
            f"the arm is not at the inspection pose (joint {joint} off by {error[joint]:.3f} "
            f"rad > {self._params.start_pose_tolerance_rad} rad): move it there first"))
        self._set(state, replace(task, q_hold=q.copy()))

    def _update(self, context: Context, state: State) -> None:
        task = self._task(context)
        t = context.get_time()
        if task.status.mode == "execute":
            if t - task.plan_start_s < task.plan.duration_s:
                return
            task = replace(task, status=replace(task.status, mode="wait", phase=""),
                           wait_until_s=t + self._params.settle_s)
        if task.status.mode == "wait":
            if t < task.wait_until_s:
                self._set(state, task)
                return
            task = replace(task, status=replace(task.status, mode=task.next_mode))
        handler = {"locate_drum": self._locate_drum, "pick": self._pick,
                   "inspect_drum": self._inspect_drum, "inspect_floor": self._inspect_floor}
        if task.status.mode in handler:
            self._set(state, handler[task.status.mode](context, task, t))

    def _set(self, state: State, task: _Task) -> None:
        state.get_mutable_abstract_state(int(self._state)).set_value(task)

    @staticmethod
    def _done(task: _Task, reason: str) -> _Task:
        return replace(task, status=replace(task.status, mode="done", phase="done",
                                            reason=reason), plan=None)

    def _locate_drum(self, context: Context, task: _Task, t: float) -> _Task:
        report: DrumReport = self._drum.Eval(context)
        if report.status != STATUS_OK or report.p_WO is None:
            return self._done(task, f"cannot locate the drum: {report.status}: {report.reason}")
        drum = DrumAxis(np.asarray(report.p_WO), np.asarray(report.drum_axis_W))
        return replace(task, status=replace(task.status, drum=drum, mode="pick"))

    def _q(self, context: Context) -> np.ndarray:
        return self._arm_state.Eval(context)[: self._n]

    def _start(self, task: _Task, plan: ArmPlan, t: float, next_mode: str) -> _Task:
        return replace(task, plan=plan, plan_start_s=t, next_mode=next_mode,
                       status=replace(task.status, mode="execute", phase=plan.phase_at(0.0)))

    def _pick(self, context: Context, task: _Task, t: float) -> _Task:
        status = task.status
        if len(status.attempts) >= self._params.max_attempts:
            return self._done(task, f"attempt limit ({self._params.max_attempts}) reached")
        start = time.perf_counter()
        result: GraspResult = self._grasps.Eval(context)
        selection_s = time.perf_counter() - start
        status = replace(status, selection_time_s=(*status.selection_time_s, selection_s))
        task = replace(task, status=status)
        if result.is_empty:
            what = "basket empty" if result.saw_no_cloth else "no grasp found"
            return self._done(task, f"{what}: {result.status}: {result.reason}")
        start = time.perf_counter()
        q = self._q(context)
        reasons = []
        for rank, c in enumerate(result.candidates[: self._params.max_candidates]):
            planned = self._planner.plan_load(q, c.position_m, c.rotation_matrix,
                                              self._params.basket_pick, status.drum,
                                              self._params.load, self._q_inspect)
            if planned.success:
                attempt = Attempt(len(status.attempts), t, rank,
                                  tuple(float(v) for v in c.position_m))
                status = replace(status, attempts=(*status.attempts, attempt),
                                 plan_time_s=(*status.plan_time_s, time.perf_counter() - start))
                return self._start(replace(task, status=status), planned.plan, t,
                                   "inspect_drum")
            reasons.append(f"#{rank}: {planned.reason}")
        return self._done(task, "no candidate with a collision-free load: " + "; ".join(reasons))

    def _record(self, task: _Task, t: float, kind: str, report) -> _Task:
        return replace(task, reports=(*task.reports, (t, kind, report)))

    def _set_outcome(self, status: LoadingStatus, outcome: str, t: float | None = None
                     ) -> LoadingStatus:
        a = status.current
        a = replace(a, outcome=a.outcome or outcome,
                    end_time_s=a.end_time_s if t is None else t)
        return replace(status, attempts=(*status.attempts[:-1], a))

    def _correct(self, context: Context, task: _Task, t: float, kind: str,
                 p_WG: np.ndarray) -> _Task | None:
        """Plans and starts a correction of ``kind`` at ``p_WG`` (the drum is inspected
        again after it); if planning fails, records that and inspects the drum again (the
        item may have moved); None once the attempt has no corrections left."""
        status = task.status
        a = status.current
        if len(a.corrections) >= self._params.max_corrections:
            return None
        p = np.asarray(p_WG, dtype=float)
        if kind == "drum":
            planned = self._planner.plan_tuck_in(self._q(context), p, status.drum,
                                                 self._params.load, self._q_inspect)
        else:
            planned = self._planner.plan_floor_load(self._q(context), p,
                                                    self._params.floor_pick, status.drum,
                                                    self._params.floor_leans_deg,
                                                    self._params.load, self._q_inspect)
        correction = Correction(kind, planned.success, t, planned.reason)
        a = replace(a, corrections=(*a.corrections, correction))
        task = replace(task, status=replace(status, attempts=(*status.attempts[:-1], a)))
        if not planned.success:
            return replace(task, status=replace(task.status, mode="inspect_drum"))
        return self._start(task, planned.plan, t, "inspect_drum")

    def _inspect_drum(self, context: Context, task: _Task, t: float) -> _Task:
        report: DrumReport = self._drum.Eval(context)
        task = self._record(task, t, "drum", report)
        if report.status == STATUS_OK and report.item_outside:
            task = replace(task, status=self._set_outcome(task.status, "partial"))
            corrected = self._correct(context, task, t, "drum", report.grasp_W)
            if corrected is not None:
                return corrected
        return replace(task, status=replace(task.status, mode="inspect_floor"))

    def _inspect_floor(self, context: Context, task: _Task, t: float) -> _Task:
        report: FloorReport = self._floor.Eval(context)
        task = self._record(task, t, "floor", report)
        if report.status == STATUS_OK and report.item_fallen:
            task = replace(task, status=self._set_outcome(task.status, "fell"))
            corrected = self._correct(context, task, t, "floor", report.grasp_W)
            if corrected is not None:
                return corrected
        status = self._set_outcome(task.status, "complete", t)
        return replace(task, status=replace(status, mode="pick"))

    # -- outputs -----------------------------------------------------------------------------

    def _calc_arm(self, context: Context, output: BasicVector) -> None:
        task = self._task(context)
        if task.status.mode == "execute":
            s = min(context.get_time() - task.plan_start_s, task.plan.duration_s)
            output.SetFromVector(task.plan.arm_trajectory.value(s).ravel())
        else:
            output.SetFromVector(self._q_inspect if task.q_hold is None else task.q_hold)

    def _calc_gripper(self, context: Context, output: BasicVector) -> None:
        task = self._task(context)
        if task.status.mode == "execute":
            output.SetFromVector([task.plan.width_at(context.get_time() - task.plan_start_s)])
        else:
            output.SetFromVector([self._params.load.open_width_m])

    def _calc_status(self, context: Context, output: AbstractValue) -> None:
        task = self._task(context)
        status = task.status
        if status.mode == "execute":
            status = replace(status, phase=task.plan.phase_at(context.get_time()
                                                              - task.plan_start_s))
        output.set_value(status)

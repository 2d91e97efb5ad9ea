"""The washer-loading state machine on its own: fixed inputs (grasps, inspector reports,
arm state) drive it through locate → pick → execute → inspect → correct → next, and its
refusals say why."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.washer_loading import loading_params
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.grasp.types import GraspCandidate, GraspResult, grasp_rotation
from systems.inspection.types import STATUS_OK, STATUS_TAG_NOT_FOUND, DrumReport, FloorReport
from systems.planning.load_plan import LoadPlanner
from systems.planning.loading_sequencer import LoadingSequencer

DOWN = grasp_rotation(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


@pytest.fixture(scope="module")
def world():
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    planner = LoadPlanner(make_planning_model(scenario))
    plant, context = planner.plant, planner.context
    X_WO = plant.GetFrameByName("drum_opening_center", plant.GetModelInstanceByName("washer")
                                ).CalcPoseInWorld(context)
    floor = plant.GetFrameByName("inner_floor_center", plant.GetModelInstanceByName("basket")
                                 ).CalcPoseInWorld(context).translation()
    q_home = plant.GetPositions(context, planner.arm)
    params = replace(loading_params(scenario), max_attempts=2, start_s=0.1, settle_s=0.2)
    return {"planner": planner, "X_WO": X_WO, "floor": floor, "q_home": q_home,
            "params": params}


def _drum_report(world, outside_at=None):
    X_WO = world["X_WO"]
    geometry = {"p_WO": X_WO.translation(), "drum_axis_W": X_WO.rotation().col(0)}
    if outside_at is None:
        return DrumReport(STATUS_OK, "", **geometry)
    return DrumReport(STATUS_OK, "", item_outside=True, item_W=outside_at, grasp_W=outside_at,
                      **geometry)


def _sequencer(world, grasps, drum, floor, q_measured=None):
    """The sequencer alone with fixed inputs: it, its context, and the simulator."""
    builder = DiagramBuilder()
    seq = builder.AddSystem(LoadingSequencer(world["planner"], world["q_home"],
                                             world["params"]))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    c = seq.GetMyMutableContextFromRoot(context)
    seq.GetInputPort("grasp_candidates").FixValue(c, grasps)
    seq.GetInputPort("drum_report").FixValue(c, drum)
    seq.GetInputPort("floor_report").FixValue(c, floor)
    q = world["q_home"] if q_measured is None else q_measured
    seq.GetInputPort("arm_state").FixValue(c, np.concatenate([q, np.zeros(6)]))
    return seq, c, Simulator(diagram, context)


def _run(world, grasps, drum, floor, until_s, q_measured=None):
    seq, c, simulator = _sequencer(world, grasps, drum, floor, q_measured)
    modes = []
    t = 0.0
    while t < until_s:
        t += 0.05
        simulator.AdvanceTo(t)
        status = seq.GetOutputPort("status").Eval(c)
        if not modes or modes[-1] != status.mode:
            modes.append(status.mode)
        if status.mode == "done":
            break
    return seq, c, status, modes


def _grasps(world):
    p = world["floor"] + np.array([0.05, 0.0, 0.08])
    return GraspResult((GraspCandidate(p, DOWN, 1.0, "entropy"),), "entropy")


def test_a_covered_tag_stops_the_task_before_any_motion(world):
    drum = DrumReport.empty(STATUS_TAG_NOT_FOUND, "no tag36h11 id 0 in the image")
    _seq, _c, status, modes = _run(world, _grasps(world), drum, FloorReport(STATUS_OK, ""), 1.0)
    assert status.mode == "done" and "cannot locate the drum" in status.reason
    assert "execute" not in modes and status.attempts == ()


def test_an_arm_measured_away_from_the_inspection_pose_is_held_there(world):
    """A hardware run starting elsewhere ends at once, holding the measured configuration,
    instead of jumping to the inspection pose."""
    q = world["q_home"] + np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    seq, c, status, modes = _run(world, _grasps(world), _drum_report(world),
                                 FloorReport(STATUS_OK, ""), 1.0, q_measured=q)
    assert status.mode == "done" and "not at the inspection pose (joint 2 off by 0.100" \
        in status.reason
    assert "execute" not in modes
    np.testing.assert_allclose(seq.GetOutputPort("arm_position").Eval(c), q)


def test_an_empty_basket_ends_the_task(world):
    empty = GraspResult.empty("entropy", "flat", "0 points rise above the plane")
    _seq, _c, status, _ = _run(world, empty, _drum_report(world), FloorReport(STATUS_OK, ""),
                               1.0)
    assert status.mode == "done" and status.reason.startswith("basket empty")
    assert status.drum is not None  # the drum was located from the (fixed) tag report


def test_cloth_without_a_grasp_ends_the_task_without_calling_the_basket_empty(world):
    no_curve = GraspResult.empty("entropy", "no_wrinkle", "high-entropy areas, but no curve")
    _seq, _c, status, modes = _run(world, no_curve, _drum_report(world),
                                   FloorReport(STATUS_OK, ""), 1.0)
    assert status.mode == "done" and status.reason.startswith("no grasp found: no_wrinkle")
    assert "execute" not in modes and status.attempts == ()


def test_clean_inspections_make_complete_attempts_until_the_limit(world):
    seq, c, status, modes = _run(world, _grasps(world), _drum_report(world),
                                 FloorReport(STATUS_OK, ""), 120.0)
    assert modes[0] == "wait" and modes.count("execute") == 2  # one load per attempt
    assert status.mode == "done" and "attempt limit" in status.reason
    assert [a.outcome for a in status.attempts] == ["complete", "complete"]
    kinds = [kind for _t, kind, _r in seq.reports(c)]
    assert kinds == ["drum", "floor", "drum", "floor"]
    # the commands hold the inspection pose when done, fingers open
    np.testing.assert_allclose(seq.GetOutputPort("arm_position").Eval(c), world["q_home"])
    assert seq.GetOutputPort("gripper_position").Eval(c)[0] == pytest.approx(0.10)


def test_an_item_outside_the_drum_is_partial_and_corrected_up_to_the_limit(world):
    p_rim = world["X_WO"].translation() + np.array([0.0, 0.05, -0.13])  # on the lower ring
    floor_clear = FloorReport(STATUS_OK, "")
    _seq, _c, status, _ = _run(world, _grasps(world), _drum_report(world, p_rim), floor_clear,
                               200.0)
    first = status.attempts[0]
    assert first.outcome == "partial", status
    limit = world["params"].max_corrections
    assert [k.kind for k in first.corrections] == ["drum"] * limit, status  # then no more
    assert all(k.executed for k in first.corrections), [k.reason for k in first.corrections]


def test_an_item_on_the_floor_is_fell_and_picked_from_the_floor(world):
    p_floor = np.array([0.40, -0.10, 0.0])
    fallen = FloorReport(STATUS_OK, "", item_fallen=True, grasp_W=p_floor, item_area_px=900)
    _seq, _c, status, _ = _run(world, _grasps(world), _drum_report(world), fallen, 200.0)
    first = status.attempts[0]
    assert first.outcome == "fell"
    assert first.corrections and first.corrections[0].kind == "floor"
    assert first.corrections[0].executed, first.corrections[0].reason


def test_inspect_now_starts_an_attempt_at_the_drum_inspection(world):
    p_rim = world["X_WO"].translation() + np.array([0.0, 0.05, -0.13])
    seq, c, simulator = _sequencer(
        world, GraspResult.empty("entropy", "flat", "nothing rises"),
        _drum_report(world, p_rim), FloorReport(STATUS_OK, ""))
    with pytest.raises(ValueError, match="mode 'wait'"):
        seq.inspect_now(c)  # the drum is not located yet
    while seq.GetOutputPort("status").Eval(c).mode != "pick":
        simulator.AdvanceTo(c.get_time() + 0.01)
    seq.inspect_now(c)
    simulator.AdvanceTo(c.get_time() + 0.2)
    status = seq.GetOutputPort("status").Eval(c)
    assert len(status.attempts) == 1 and status.attempts[0].outcome == "partial"
    assert status.attempts[0].corrections[0].kind == "drum" and status.mode == "execute"

"""The unfolding state machine on fixed plans: act on "ok", stop on the other statuses."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from diagrams.unfolding import table_top_z
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.planning.unfold_sequencer import UnfoldSequencer
from systems.unfolding.planner import ALREADY_UNFOLDED, NO_GARMENT, OK, UnfoldPlan


@pytest.fixture(scope="module")
def setup():
    scenario = load_scenario(filename=scenario_file("unfolding"), scenario_name="default")
    model = make_planning_model(scenario)
    plant = model.plant()
    q0 = plant.GetPositions(plant.CreateDefaultContext(), plant.GetModelInstanceByName("arm"))
    return model, plant, q0, table_top_z(scenario)


def _run(setup, plan: UnfoldPlan, until_s: float, max_actions: int = 2, q_measured=None):
    _model, plant, q0, table_z = setup
    q0 = q0 if q_measured is None else q_measured
    seq = UnfoldSequencer(plant, "arm", "grasp_center", "gripper", table_z,
                          perceive_at_s=0.1, settle_s=0.2, max_actions=max_actions)
    simulator = Simulator(seq)
    context = simulator.get_mutable_context()
    seq.GetInputPort("unfold_plan").FixValue(context, plan)
    seq.GetInputPort("arm_state").FixValue(context, np.concatenate([q0, np.zeros_like(q0)]))
    simulator.AdvanceTo(until_s)
    return seq, context, seq.GetOutputPort("status").Eval(context)


def test_flat_or_empty_table_ends_without_moving(setup):
    for status in (ALREADY_UNFOLDED, NO_GARMENT):
        seq, context, s = _run(setup, UnfoldPlan(status, "because"), 0.5)
        assert s.mode == "done" and s.actions == 0 and s.reason.startswith(status)
        assert len(s.steps) == 1 and not s.steps[0].executed
        assert np.allclose(seq.GetOutputPort("arm_position").Eval(context), setup[2])


def test_it_holds_the_arm_where_it_is_measured_at_the_start(setup):
    """ARCHITECTURE §8: every command source is seeded from the measured state."""
    q = setup[2] + np.linspace(0.05, 0.3, len(setup[2]))
    seq, context, s = _run(setup, UnfoldPlan(ALREADY_UNFOLDED, "flat"), 0.5, q_measured=q)
    assert s.mode == "done"
    np.testing.assert_allclose(seq.GetOutputPort("arm_position").Eval(context), q)


def test_an_ok_plan_is_picked_and_placed_up_to_the_action_limit(setup):
    table_z = setup[3]
    plan = UnfoldPlan(OK, pick_W=np.array([0.55, 0.05, table_z + 0.01]),
                      place_W=np.array([0.42, -0.10, table_z]), pick_place=True)
    _, _, s = _run(setup, plan, 1.0)
    assert s.mode == "execute" and s.actions == 1 and s.steps[0].executed
    seq, context, s = _run(setup, plan, 60.0, max_actions=2)
    assert s.mode == "done" and s.actions == 2
    assert "2 actions" in s.reason and len(s.steps) == 3  # the last one is still perceived
    # Each action ends back where the arm perceived from, out of the camera's view.
    np.testing.assert_allclose(seq.GetOutputPort("arm_position").Eval(context), setup[2])


def test_the_arm_clears_the_view_high_above_the_table(setup):
    """The move back to the perception pose after the place keeps the fingertips well
    above the placed garment (a joint-space move, sampled densely)."""
    _model, plant, q0, table_z = setup
    plan = UnfoldPlan(OK, pick_W=np.array([0.55, 0.05, table_z + 0.01]),
                      place_W=np.array([0.42, -0.10, table_z]), pick_place=True)
    seq, context, _ = _run(setup, plan, 1.0)
    arm_plan = seq._task(context).plan
    assert arm_plan.phase_of_knot[-1] == "clear_view"
    start, end = arm_plan.phase_times("clear_view")
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    plant_context = plant.CreateDefaultContext()
    tip = seq.params.pick.tcp_above_fingertips_m
    lowest = np.inf
    for t in np.linspace(start, end, 50):
        plant.SetPositions(plant_context, arm, arm_plan.arm_trajectory.value(t).ravel())
        lowest = min(lowest, tcp.CalcPoseInWorld(plant_context).translation()[2] - tip)
    assert lowest > table_z + 0.05
    np.testing.assert_allclose(arm_plan.q_knots[-1], q0)


def test_an_unreachable_plan_ends_with_the_reason(setup):
    table_z = setup[3]
    plan = UnfoldPlan(OK, pick_W=np.array([1.4, 0.0, table_z]),
                      place_W=np.array([1.2, 0.0, table_z]), pick_place=True)
    _, _, s = _run(setup, plan, 0.5)
    assert s.mode == "done" and s.actions == 0 and "no motion" in s.reason


def test_shortened_places_run_back_along_pick_to_place():
    from systems.planning.unfold_sequencer import shortened_place

    pick, place = np.array([0.5, 0.0, 0.76]), np.array([0.5, 0.4, 0.75])
    out = [shortened_place(pick, place, f) for f in (1.0, 0.5)]
    np.testing.assert_allclose(out[0], place)
    np.testing.assert_allclose(out[1], [0.5, 0.2, 0.75])


# The table top as a plan's support outline: its near edge at x = 0.40 m.
TABLE_XY = np.array([[0.40, -0.5], [0.96, -0.5], [0.96, 0.5], [0.40, 0.5]])


def _plan_on_table(table_z: float, pick_x: float, place_x: float) -> UnfoldPlan:
    return UnfoldPlan(OK, pick_W=np.array([pick_x, 0.05, table_z + 0.01]),
                      place_W=np.array([place_x, 0.05, table_z]), pick_place=True,
                      support_xy_W=TABLE_XY)


def test_a_place_past_the_tables_edge_is_brought_back_onto_it(setup):
    """The plan's place lies 0.25 m past the table's seen edge: the place executed stops
    ``place_margin_m`` inside it, on the way from the pick."""
    table_z = setup[3]
    seq, _, s = _run(setup, _plan_on_table(table_z, 0.60, 0.15), 1.0)
    step = s.steps[0]
    assert s.mode == "execute" and step.executed
    margin = seq.params.place_margin_m
    np.testing.assert_allclose(step.place_W, [0.40 + margin, 0.05, table_z], atol=1e-9)
    assert step.place_fraction == pytest.approx((0.60 - 0.40 - margin) / 0.45)


def test_a_pick_at_the_tables_edge_with_the_place_beyond_it_ends(setup):
    _, _, s = _run(setup, _plan_on_table(setup[3], 0.41, 0.20), 0.5)
    assert s.mode == "done" and s.actions == 0 and "no place on the table" in s.reason

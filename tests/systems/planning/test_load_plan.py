"""The washer-loading motion on the washer-loading station's planning model: collision-free
(checked with the plant's own collision queries along the executed trajectory), into the
drum, back to the inspection pose."""

import numpy as np
import pytest

from diagrams.washer_loading import loading_params
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.grasp.types import grasp_rotation
from systems.planning.load_plan import (
    LOAD_PHASES,
    TUCK_PHASES,
    DrumAxis,
    LoadPlanner,
    cylindrical_arc,
)
from systems.planning.tool_path import ArmPlanResult, ToolTarget
from systems.planning.transit import plan_transit

DOWN = grasp_rotation(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


@pytest.fixture(scope="module")
def setup():
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    planner = LoadPlanner(make_planning_model(scenario))
    plant, context = planner.plant, planner.context

    def frame(name, model):
        return plant.GetFrameByName(name, plant.GetModelInstanceByName(model)
                                    ).CalcPoseInWorld(context)

    X_WO = frame("drum_opening_center", "washer")
    drum = DrumAxis(X_WO.translation(), X_WO.rotation().col(0))
    q_home = plant.GetPositions(context, planner.arm)
    floor = frame("inner_floor_center", "basket").translation()
    params = loading_params(scenario)
    plan = planner.plan_load(q_home, floor + np.array([0.08, 0.05, 0.08]), DOWN, params.basket_pick,
                             drum)
    assert plan.success, plan.reason
    return {"scenario": scenario, "planner": planner, "drum": drum, "q_home": q_home,
            "floor": floor, "params": params, "plan": plan.plan, "X_WO": X_WO}


def assert_collision_free_by_the_plants_own_queries(scenario, plan):
    """An independent planning model: its scene graph's penetration query, every 20 ms, with
    the fingers as wide as the plan commands them (the drivers' WSG convention)."""
    model = make_planning_model(scenario)
    plant = model.plant()
    context = model.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    arm = plant.GetModelInstanceByName("arm")
    left = plant.GetJointByName("left_finger_sliding_joint")
    right = plant.GetJointByName("right_finger_sliding_joint")
    trajectory = plan.arm_trajectory
    for t in np.arange(0.0, plan.duration_s, 0.02):
        plant.SetPositions(plant_context, arm, trajectory.value(t).ravel())
        left.set_translation(plant_context, -0.5 * plan.width_at(t))
        right.set_translation(plant_context, 0.5 * plan.width_at(t))
        query = plant.get_geometry_query_input_port().Eval(plant_context)
        pairs = query.ComputePointPairPenetration()
        names = [(query.inspector().GetName(p.id_A), query.inspector().GetName(p.id_B))
                 for p in pairs]
        assert not pairs, f"t = {t:.2f} s ({plan.phase_at(t)}): {names}"


def test_the_load_is_collision_free_by_the_plants_own_queries(setup):
    assert_collision_free_by_the_plants_own_queries(setup["scenario"], setup["plan"])


def test_the_tuck_in_grasps_in_front_of_the_face_and_releases_inside_the_drum(setup):
    planner, X_WO, params = setup["planner"], setup["X_WO"], setup["params"].load
    item_W = X_WO.multiply(np.array([0.0, 0.03, -0.19]))  # on the face, below the opening
    result = planner.plan_tuck_in(setup["q_home"], item_W, setup["drum"], params)
    assert result.success, result.reason
    plan = result.plan
    phases = list(plan.phase_of_knot)
    order = [p for i, p in enumerate(phases) if p != "start" and (i == 0 or phases[i - 1] != p)]
    assert order == list(TUCK_PHASES)
    # the close: the TCP in front of the face beside the item, the fingers closing along it
    close = X_WO.inverse().multiply(plan.tool_points_W[phases.index("close")])
    assert 0.0 < close[0] < 0.06 and np.linalg.norm(close[1:] - [0.03, -0.19]) < 0.03
    t_close = sum(plan.phase_times("close")) / 2
    planner.plant.SetPositions(planner.context, planner.full(
        plan.arm_trajectory.value(t_close).ravel()))
    R_WT = planner.tcp.CalcPoseInWorld(planner.context).rotation().matrix()
    assert abs(R_WT[2, 0]) < 0.02, "the fingers close horizontally, along the face"
    assert R_WT[2, 2] < -0.5, "the approach leans down towards the face"
    release = X_WO.inverse().multiply(plan.tool_points_W[phases.index("release")])
    assert release[0] < -0.15 and np.hypot(release[1], release[2]) < 0.15
    assert plan.width_at(0.5 * sum(plan.phase_times("tuck"))) == 0.0
    # out of the drum with the fingers open: closed, they would pinch the released cloth
    t0, t1 = plan.phase_times("retreat")
    assert all(plan.width_at(t) == params.open_width_m for t in np.linspace(t0, t1, 9))
    out = X_WO.inverse().multiply(plan.tool_points_W[len(phases) - 1 - phases[::-1].index(
        "retreat")])
    assert out[0] > 0.0, "the retreat ends in front of the door plane"
    np.testing.assert_allclose(plan.q_knots[-1], setup["q_home"], atol=1e-9)
    assert_collision_free_by_the_plants_own_queries(setup["scenario"], plan)


def test_the_load_releases_inside_the_drum_and_ends_at_the_inspection_pose(setup):
    plan, X_WO = setup["plan"], setup["X_WO"]
    phases = list(plan.phase_of_knot)
    order = [p for i, p in enumerate(phases) if p != "start" and (i == 0 or phases[i - 1] != p)]
    assert order == list(LOAD_PHASES)
    release = plan.tool_points_W[phases.index("release")]
    p_O = X_WO.inverse().multiply(release)
    assert p_O[0] < -0.15, "the tool centre is well past the door plane"
    assert np.hypot(p_O[1], p_O[2]) < 0.15, "and within the door's radius of the axis"
    np.testing.assert_allclose(plan.q_knots[-1], setup["q_home"], atol=1e-9)
    # fingers: open to the grasp, closed from the close to the release, open from it on
    t_close = plan.phase_times("close")[1]
    t_release = plan.phase_times("release")
    assert plan.width_at(0.1) == pytest.approx(0.10)
    assert plan.width_at(0.5 * (t_close + t_release[0])) == 0.0
    assert plan.width_at(0.5 * sum(t_release)) == pytest.approx(0.10)
    assert plan.width_at(0.5 * sum(plan.phase_times("sweep"))) == pytest.approx(0.10)
    assert plan.width_at(0.5 * sum(plan.phase_times("retreat"))) == pytest.approx(0.10)
    # the lift ends above the basket: the carry starts there, above the rim
    lift_end = plan.tool_points_W[max(i for i, p in enumerate(phases) if p == "lift")]
    assert np.linalg.norm(lift_end[:2] - setup["floor"][:2]) < 0.2


def test_the_push_goes_deeper_and_up_and_the_sweep_low_over_the_drum_floor(setup):
    plan, X_WO = setup["plan"], setup["X_WO"]
    phases = np.array(plan.phase_of_knot)
    entry = X_WO.inverse().multiply(plan.tool_points_W[phases == "entry"][-1])
    push = X_WO.inverse().multiply(plan.tool_points_W[phases == "push"][-1])
    sweep = X_WO.inverse().multiply(plan.tool_points_W[phases == "sweep"][-1])
    rise = X_WO.inverse().multiply(plan.tool_points_W[phases == "rise"][-1])
    assert push[0] < entry[0] - 0.05 and push[2] > entry[2] + 0.05  # deeper, higher
    assert sweep[0] < entry[0] - 0.05 and sweep[2] < entry[2] - 0.08  # deeper, low
    # and the fingers rise there to the axis at the push's depth
    np.testing.assert_allclose(rise, [push[0], 0.0, 0.0], atol=1e-3)


def test_the_retreat_leaves_from_the_axis_not_back_along_the_sweeps_low_path(setup):
    """Back along the sweep's low path, the open fingers dragged the load just pushed in
    back out over the lip (seed 2004's polo)."""
    plan, X_WO = setup["plan"], setup["X_WO"]
    phases = np.array(plan.phase_of_knot)
    retreat = X_WO.inverse().multiply(plan.tool_points_W[phases == "retreat"].T).T
    in_drum = retreat[retreat[:, 0] < 0.0]
    assert len(in_drum) > 0
    assert np.all(np.abs(in_drum[:, 2]) < 0.01), "inside the drum the retreat keeps to the axis"


def tool_path_W(planner, plan, t0, t1, dt=0.05):
    """The tool centre along the executed trajectory from t0 to t1, every ``dt``."""
    out = []
    for t in np.arange(t0, t1, dt):
        planner.plant.SetPositions(planner.context, planner.full(
            plan.arm_trajectory.value(t).ravel()))
        out.append(planner.tcp.CalcPoseInWorld(planner.context).translation())
    return np.array(out)


def test_the_retreat_ends_above_the_door_and_the_way_home_keeps_off_the_basket(setup):
    """Back along the whole carry the retreat ended 8 cm over the basket's rim, and the
    transit home swept over its corner: seed 2001's hand towel, dragged onto that corner in
    the carry, was knocked off the outside. Now it goes back up in front of the door to the
    carry's height, where the carry's arc ended, and home from there."""
    planner, plan, floor = setup["planner"], setup["plan"], setup["floor"]
    phases = np.array(plan.phase_of_knot)
    carry = plan.tool_points_W[phases == "to_drum"]
    retreat_end = plan.tool_points_W[phases == "retreat"][-1]
    np.testing.assert_allclose(retreat_end[:2], carry[-1][:2], atol=1e-3)
    assert retreat_end[2] == pytest.approx(carry[:, 2].max(), abs=1e-3)
    path = tool_path_W(planner, plan, plan.phase_times("release")[0], plan.duration_s)
    # the basket's opening is 0.55 m x 0.40 m about its floor's centre
    off = np.abs(path[:, :2] - floor[:2]) - np.array([0.275, 0.20])
    assert np.all(off.max(axis=1) > 0.05), "the hand never comes back over the basket"
    np.testing.assert_allclose(plan.q_knots[-1], setup["q_home"], atol=1e-9)


def test_where_no_way_home_plans_from_the_door_the_retreat_reverses_the_whole_carry(
        setup, monkeypatch):
    planner, params, floor = setup["planner"], setup["params"], setup["floor"]
    original = LoadPlanner._home_and_check

    def only_from_above_the_basket(self, plan, load_params, q_end):
        if np.linalg.norm(plan.tool_points_W[-1][:2] - floor[:2]) > 0.2:
            return ArmPlanResult(None, "no way home from here (test)")
        return original(self, plan, load_params, q_end)

    monkeypatch.setattr(LoadPlanner, "_home_and_check", only_from_above_the_basket)
    result = planner.plan_load(setup["q_home"], floor + np.array([0.08, 0.05, 0.08]), DOWN,
                               params.basket_pick, setup["drum"])
    assert result.success, result.reason
    phases = np.array(result.plan.phase_of_knot)
    carry_start = result.plan.tool_points_W[list(phases).index("to_drum") - 1]
    np.testing.assert_allclose(result.plan.tool_points_W[phases == "retreat"][-1],
                               carry_start, atol=1e-9)


def test_where_the_rise_does_not_plan_the_retreat_goes_back_along_the_sweep(setup, monkeypatch):
    planner, params, X_WO = setup["planner"], setup["params"], setup["X_WO"]
    unreachable = [ToolTarget("rise", np.array([3.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]),
                              None, params.load.open_width_m)]
    monkeypatch.setattr(LoadPlanner, "_rise_targets", staticmethod(lambda *_: unreachable))
    result = planner.plan_load(setup["q_home"], setup["floor"] + np.array([0.08, 0.05, 0.08]),
                               DOWN, params.basket_pick, setup["drum"])
    assert result.success, result.reason
    phases = np.array(result.plan.phase_of_knot)
    assert "rise" not in phases
    sweep = result.plan.tool_points_W[phases == "sweep"]
    retreat = X_WO.inverse().multiply(result.plan.tool_points_W[phases == "retreat"].T).T
    assert retreat[:, 2].min() < -0.08, "back along the sweep's low path"
    assert np.min(np.linalg.norm(sweep[:-1] - result.plan.tool_points_W[phases == "retreat"][0],
                                 axis=1)) < 1e-6


def test_after_the_release_the_fingers_stay_open_and_draw_back_out_of_the_released_cloth(setup):
    """Closed for the sweep where they let go, or even 12 cm back, the fingers pinched the
    released cloth again, and the retreat dragged the garment out of the drum (onto the
    floor); retracing the push it swept the cloth over the lip."""
    plan, params = setup["plan"], setup["params"].load
    phases = np.array(plan.phase_of_knot)
    first_release = list(phases).index("release")
    p_release = plan.tool_points_W[first_release]
    assert np.all(plan.width_knots_m[first_release:] == params.open_width_m)
    sweep_start = plan.tool_points_W[list(phases).index("sweep") - 1]
    drawn_back = np.linalg.norm(sweep_start - p_release)
    assert drawn_back == pytest.approx(params.release_clear_m, abs=1e-3)
    retreat = plan.tool_points_W[phases == "retreat"]
    assert np.min(np.linalg.norm(retreat - p_release, axis=1)) > 0.08, \
        "the retreat does not go back to where the cloth was let go"


@pytest.mark.parametrize("yaw_deg", [105.0, 120.0])
def test_grasps_whose_roll_reaches_the_wrist_limit_in_the_drum_still_load_as_chosen(setup, yaw_deg):
    """At these wrinkle yaws a sweep with the grasp's roll kept finds no IK solution at its
    low point (the wrist at its limit): the sweep's roll is free, so the grasp is kept as
    chosen rather than turned a quarter."""
    planner, params = setup["planner"], setup["params"]
    a = np.radians(yaw_deg)
    R_WG = grasp_rotation(np.array([np.cos(a), np.sin(a), 0.0]), np.array([0.0, 0.0, 1.0]))
    closing = R_WG[:, 1]  # across the wrinkle
    result = planner.plan_load(setup["q_home"], setup["floor"] + np.array([0.0, 0.0, 0.2]),
                               R_WG, params.basket_pick, setup["drum"])
    assert result.success, result.reason
    plan = result.plan
    planner.plant.SetPositions(planner.context, planner.full(
        plan.arm_trajectory.value(plan.phase_times("close")[1]).ravel()))
    x_W = planner.tcp.CalcPoseInWorld(planner.context).rotation().matrix()[:, 0]
    assert abs(x_W @ closing) > 0.99, "the fingers close along the chosen axis"
    assert_collision_free_by_the_plants_own_queries(setup["scenario"], plan)


def test_a_floor_item_near_the_base_is_picked_vertically_when_no_leaning_approach_reaches(
        setup):
    """At 0.3 m from the base the leaning approach (20°) has no IK solution above the
    item; the vertical one, tried next, plans, and the load is collision-free."""
    planner, params = setup["planner"], setup["params"]
    item = np.array([0.3, 0.0, 0.05])
    result = planner.plan_floor_load(setup["q_home"], item, params.floor_pick, setup["drum"],
                                     (20.0, 0.0), params.load)
    assert result.success, result.reason
    plan = result.plan
    planner.plant.SetPositions(planner.context, planner.full(
        plan.arm_trajectory.value(plan.phase_times("close")[1]).ravel()))
    X_WT = planner.tcp.CalcPoseInWorld(planner.context)
    assert X_WT.rotation().matrix()[2, 2] < -0.99, "the approach is vertical"
    assert np.linalg.norm(X_WT.translation()[:2] - item[:2]) < 0.01
    assert_collision_free_by_the_plants_own_queries(setup["scenario"], plan)
    none = planner.plan_floor_load(setup["q_home"], item, params.floor_pick, setup["drum"], ())
    assert not none.success and "no lean" in none.reason


def test_unreachable_and_upward_grasps_give_no_plan_with_the_reason(setup):
    planner, params = setup["planner"], setup["params"]
    far = planner.plan_load(setup["q_home"], np.array([2.5, 0.0, 0.5]), DOWN,
                            params.basket_pick, setup["drum"])
    assert not far.success and "no IK solution" in far.reason
    up = planner.plan_load(setup["q_home"], setup["floor"] + np.array([0, 0, 0.1]),
                           DOWN @ np.diag([1, -1, -1.0]), params.basket_pick, setup["drum"])
    assert not up.success and "not downward" in up.reason


def test_a_transit_to_a_pose_in_collision_is_refused(setup):
    planner = setup["planner"]
    q_home = planner.full(setup["q_home"])
    inside_table = q_home.copy()
    inside_table[planner.plant.GetJointByName("joint2").position_start()] = 1.9  # arm folded
    assert not planner.checker.CheckConfigCollisionFree(inside_table)
    velocity = np.full(len(q_home), 1.0)
    moving = np.zeros(len(q_home), bool)
    moving[:6] = True
    result = plan_transit(planner.checker, q_home, inside_table, moving, velocity)
    assert not result.success and "goal configuration is in collision" in result.reason


def test_drum_axis_rejects_bad_input():
    with pytest.raises(ValueError, match="unit"):
        DrumAxis(np.zeros(3), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="finite"):
        DrumAxis(np.array([np.nan, 0, 0]), np.array([1.0, 0, 0]))


def test_the_carry_arc_keeps_its_distance_from_the_base_axis():
    points = cylindrical_arc(np.array([0.0, 0.5, 0.8]), np.array([0.5, 0.0, 0.8]),
                             np.zeros(3), 10)
    radii = [np.hypot(p[0], p[1]) for p in points]
    np.testing.assert_allclose(radii, 0.5, atol=1e-12)
    np.testing.assert_allclose(points[-1], [0.5, 0.0, 0.8], atol=1e-12)

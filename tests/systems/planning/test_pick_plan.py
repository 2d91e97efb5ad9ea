"""The top-down pick plan on the bin-picking station's planning model."""

from dataclasses import replace

import numpy as np
import pytest

from diagrams.bin_picking import basket_pick_params
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.grasp.types import grasp_rotation
from systems.planning.pick_plan import plan_pick


@pytest.fixture(scope="module")
def setup():
    scenario = load_scenario(filename=scenario_file("bin_picking"), scenario_name="default")
    model = make_planning_model(scenario)
    plant = model.plant()
    return model, plant, basket_pick_params(scenario)


def _tcp_poses(plant, arm, tcp, q_knots):
    context = plant.CreateDefaultContext()
    poses = []
    for q in q_knots:
        plant.SetPositions(context, arm, q)
        poses.append(tcp.CalcPoseInWorld(context))
    return poses


def test_pick_goes_down_the_vertical_line_with_the_fingers_across_the_wrinkle(setup):
    _model, plant, params = setup
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    p_WG = np.array([0.50, 0.08, 0.50])
    wrinkle = np.array([np.cos(0.6), np.sin(0.6), 0.0])
    R_WG = grasp_rotation(wrinkle, np.array([0.0, 0.0, 1.0]))
    result = plan_pick(plant, context, arm, tcp, p_WG, R_WG, params)
    assert result.success, result.reason
    plan = result.plan
    poses = _tcp_poses(plant, arm, tcp, plan.q_knots)
    phases = np.array(plan.phase_of_knot)
    for pose, phase in zip(poses[1:], phases[1:], strict=True):
        # every knot after the start is on the vertical through the grasp point
        assert np.linalg.norm(pose.translation()[:2] - p_WG[:2]) < 2e-3, phase
        R = pose.rotation().matrix()
        assert R[:, 2] @ [0, 0, -1.0] > np.cos(np.radians(2.5))  # approach straight down
        assert abs(R[:, 0] @ wrinkle) < np.sin(np.radians(2.5))  # closing axis ⟂ wrinkle
    z = np.array([p.translation()[2] for p in poses])
    grasp_z = z[phases == "close"][0]
    expected = p_WG[2] + params.tcp_above_fingertips_m - params.grasp_depth_m
    assert grasp_z == pytest.approx(max(expected, params.min_tcp_z_m), abs=2e-3)
    assert z[phases == "move_over"][0] == pytest.approx(params.clearance_z_m, abs=2e-3)
    assert np.all(np.diff(z[(phases == "approach") | (phases == "descend")]) < 0)
    assert z[-1] - grasp_z == pytest.approx(params.lift_height_m, abs=2e-3)
    # the gripper is open until the close segment and closed from then on
    t_close = plan.times_s[list(phases).index("close")]
    assert plan.width_at(t_close - 0.5 * params.close_s) == params.closed_width_m
    assert plan.width_at(plan.times_s[1] * 0.5) == params.open_width_m
    assert plan.width_at(plan.duration_s + 1.0) == params.closed_width_m
    assert plan.duration_s - plan.times_s[-2] == pytest.approx(params.hold_s)
    assert plan.phase_at(plan.duration_s + 0.1) == "done"


def test_with_a_settle_time_the_arm_waits_open_at_the_grasp_before_closing(setup):
    _model, plant, params = setup
    params = replace(params, settle_s=0.5)
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    R = grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
    result = plan_pick(plant, context, arm, tcp, [0.50, 0.08, 0.50], R, params)
    assert result.success, result.reason
    plan = result.plan
    phases = list(plan.phase_of_knot)
    k = phases.index("settle")
    assert phases[k - 1] == "descend" and phases[k + 1] == "close"
    assert plan.times_s[k] - plan.times_s[k - 1] == pytest.approx(0.5)
    assert np.array_equal(plan.q_knots[k], plan.q_knots[k - 1]), "the arm holds still"
    assert plan.width_at(plan.times_s[k] - 0.01) == params.open_width_m


def test_grasp_below_the_basket_floor_is_clamped_to_the_finger_clearance(setup):
    _model, plant, params = setup
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    R = grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
    result = plan_pick(plant, context, arm, tcp, [0.48, 0.0, params.min_tcp_z_m - 0.05], R,
                       params)
    assert result.success, result.reason
    phases = list(result.plan.phase_of_knot)
    pose = _tcp_poses(plant, arm, tcp, [result.plan.q_knots[phases.index("close")]])[0]
    assert pose.translation()[2] == pytest.approx(params.min_tcp_z_m, abs=2e-3)


def test_unreachable_or_upward_grasps_give_no_plan_with_the_reason(setup):
    _model, plant, params = setup
    context = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    R = grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
    far = plan_pick(plant, context, arm, tcp, [2.5, 0.0, 0.5], R, params)
    assert not far.success and "no IK solution" in far.reason
    up = plan_pick(plant, context, arm, tcp, [0.48, 0.0, 0.5], R @ np.diag([1, -1, -1.0]),
                   params)
    assert not up.success and "not downward" in up.reason
    q0 = plant.GetPositions(plant.CreateDefaultContext())
    assert np.array_equal(plant.GetPositions(context), q0), "the context is left as it was"

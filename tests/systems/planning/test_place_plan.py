"""The unfolding pick and place on the unfolding station's planning model."""

import numpy as np
import pytest

from diagrams.unfolding import table_top_z
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.planning.place_plan import PlaceParams, grasp_frame, plan_pick_place


@pytest.fixture(scope="module")
def setup():
    scenario = load_scenario(filename=scenario_file("unfolding"), scenario_name="default")
    model = make_planning_model(scenario)
    plant = model.plant()
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    return model, plant, arm, tcp, table_top_z(scenario)


def _tcp_points(plant, arm, tcp, q_knots):
    context = plant.CreateDefaultContext()
    out = []
    for q in q_knots:
        plant.SetPositions(context, arm, q)
        out.append(tcp.CalcPoseInWorld(context))
    return out


def test_pick_and_place_goes_down_at_the_pick_and_releases_above_the_place(setup):
    _model, plant, arm, tcp, table_z = setup
    pick, place = np.array([0.55, 0.08, table_z + 0.01]), np.array([0.40, -0.12, table_z])
    result = plan_pick_place(plant, plant.CreateDefaultContext(), arm, tcp, pick, place,
                             table_z)
    assert result.success, result.reason
    plan = result.plan
    poses = _tcp_points(plant, arm, tcp, plan.q_knots)
    params = PlaceParams()
    tip = params.pick.tcp_above_fingertips_m
    z = np.array([X.translation()[2] for X in poses])
    assert z.min() >= table_z + tip - 1e-3, "the fingertips never go into the table"
    close = plan.phase_of_knot.index("close")
    at_pick = poses[close].translation()
    assert np.allclose(at_pick[:2], pick[:2], atol=2e-3)
    assert at_pick[2] == pytest.approx(table_z + 0.001 + tip, abs=2e-3), "tips at the table"
    # The closing axis (TCP +x) lies along pick → place, the approach (+z) points down.
    R = poses[close].rotation().matrix()
    along = (place - pick)[:2] / np.linalg.norm((place - pick)[:2])
    assert abs(R[:2, 0] @ along) > 0.99 and R[2, 2] < -0.99
    release = plan.phase_of_knot.index("release")
    at_place = poses[release].translation()
    assert np.allclose(at_place[:2], place[:2], atol=2e-3)
    assert at_place[2] == pytest.approx(table_z + params.place_height_m + tip, abs=2e-3)
    assert plan.width_knots_m[close] == params.pick.closed_width_m
    assert plan.width_knots_m[release] == params.pick.open_width_m
    assert plan.phase_of_knot[-1] == "retreat"


def test_unreachable_or_degenerate_pick_and_place_gives_a_reason(setup):
    _model, plant, arm, tcp, table_z = setup
    far = plan_pick_place(plant, plant.CreateDefaultContext(), arm, tcp,
                          np.array([1.30, 0.0, table_z]), np.array([1.10, 0.0, table_z]),
                          table_z)
    assert not far.success and "IK" in far.reason
    nan = plan_pick_place(plant, plant.CreateDefaultContext(), arm, tcp,
                          np.full(3, np.nan), np.zeros(3), table_z)
    assert not nan.success and "finite" in nan.reason
    with pytest.raises(ValueError, match="same point"):
        grasp_frame(np.zeros(3), np.zeros(3))


def test_a_place_beyond_the_vertical_reach_is_made_with_a_tilted_tool(setup):
    """Straight down the arm reaches the table top to about 0.70 m from its base axis; a
    place at 0.80 m is made with the tool tilted (≤ max_place_tilt_deg), the pick stays
    vertical."""
    _model, plant, arm, tcp, table_z = setup
    pick, place = np.array([0.55, 0.0, table_z + 0.01]), np.array([0.80, 0.0, table_z])
    upright = PlaceParams(max_place_tilt_deg=2.0)
    assert not plan_pick_place(plant, plant.CreateDefaultContext(), arm, tcp, pick, place,
                               table_z, upright).success
    result = plan_pick_place(plant, plant.CreateDefaultContext(), arm, tcp, pick, place,
                             table_z)
    assert result.success, result.reason
    poses = _tcp_points(plant, arm, tcp, result.plan.q_knots)
    phases = result.plan.phase_of_knot
    z_axis = np.array([X.rotation().matrix()[:, 2] for X in poses])
    tilt = np.degrees(np.arccos(np.clip(-z_axis[:, 2], -1, 1)))
    assert tilt[phases.index("close")] < 2.5
    assert tilt[phases.index("release")] <= PlaceParams().max_place_tilt_deg + 0.5
    assert np.allclose(poses[phases.index("release")].translation()[:2], place[:2], atol=2e-3)


def test_the_fingertips_close_at_the_given_grasp_height():
    """With ``grasp_z_m`` (the layer under the picked one) the fingertips close there, not
    at the table, and never below the table plus 1 mm."""
    from systems.planning.place_plan import pick_place_targets

    params = PlaceParams()
    tip = params.pick.tcp_above_fingertips_m
    table_z = 0.75
    pick, place = np.array([0.55, 0.08, table_z + 0.008]), np.array([0.40, -0.12, table_z])

    def close_z(grasp_z):
        targets = pick_place_targets(pick, place, table_z, params, grasp_z)
        i = [t.phase for t in targets].index("close")
        return targets[i - 1].p_WT[2], targets[0].p_WT[2]

    at, pre = close_z(table_z + 0.004)
    assert at == pytest.approx(table_z + 0.004 + tip)
    assert pre == pytest.approx(close_z(None)[1]), "the approach starts where it did"
    assert close_z(None)[0] == pytest.approx(table_z + 0.001 + tip)
    assert close_z(table_z - 0.01)[0] == pytest.approx(table_z + 0.001 + tip)


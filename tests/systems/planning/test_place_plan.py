"""The unfolding pick and place on the unfolding station's planning model."""

import numpy as np
import pytest

from diagrams.unfolding import table_top_z
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.cloth.cloth_system import ClothGripper
from systems.planning.place_plan import (
    PlaceParams,
    fold_over_points,
    grasp_frame,
    pick_place_targets,
    plan_pick_place,
)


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


def test_pick_and_place_goes_down_at_the_pick_turns_the_layer_over_and_releases(setup):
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
    assert at_pick[2] == pytest.approx(pick[2] + tip, abs=2e-3), "tips at the picked layer"
    # The closing axis (TCP +x) lies along pick → place, the approach (+z) points down.
    R = poses[close].rotation().matrix()
    along = (place - pick)[:2] / np.linalg.norm((place - pick)[:2])
    assert abs(R[:2, 0] @ along) > 0.99 and R[2, 2] < -0.99
    release = plan.phase_of_knot.index("release")
    at_place = poses[release].translation()
    assert np.allclose(at_place[:2], place[:2], atol=2e-3)
    assert at_place[2] == pytest.approx(table_z + params.place_height_m + tip, abs=2e-3)
    assert plan.width_knots_m[close] == params.pick.closed_width_m
    # It opens just wide enough to let go (the cloth's pinch releases above 18 mm), not to
    # the pick's width: a finger opening wide pushes into the layer it turned over.
    release_at = ClothGripper.__dataclass_fields__["open_above_m"].default
    assert release_at < plan.width_knots_m[release] == params.release_width_m
    assert params.release_width_m < 0.5 * params.pick.open_width_m
    assert plan.phase_of_knot[-1] == "retreat"
    # Closed, the hand turns the layer over the fold line (the perpendicular bisector of
    # pick → place): measured from the height of the close, no point of its path is farther
    # from that line than the pick.
    closed = [X.translation() for X, phase in zip(poses, plan.phase_of_knot, strict=True)
              if phase in ("lift", "lower")]
    assert len(closed) > 10
    mid = 0.5 * (pick + place)[:2]
    d = np.hypot([(p[:2] - mid) @ along for p in closed],
                 [p[2] - at_pick[2] for p in closed])
    assert d.max() <= 0.5 * np.linalg.norm((place - pick)[:2]) + 3e-3
    assert max(p[2] for p in closed) > at_pick[2] + 0.08, "it turns the layer over"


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
    """Straight down the unfolding arm (the A0912) reaches the table top to about 1.0 m
    from its base axis; a place at 1.10 m is made with the tool tilted
    (≤ max_place_tilt_deg), the pick stays vertical."""
    _model, plant, arm, tcp, table_z = setup
    pick, place = np.array([0.75, 0.0, table_z + 0.01]), np.array([1.10, 0.0, table_z])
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


def test_the_fingertips_close_at_the_top_of_the_picked_layer_never_in_the_table():
    params = PlaceParams()
    tip = params.pick.tcp_above_fingertips_m
    table_z = 0.75
    place = np.array([0.40, -0.12, table_z])

    def close_z(pick_z):
        targets = pick_place_targets(np.array([0.55, 0.08, pick_z]), place, table_z, params)
        i = [t.phase for t in targets].index("close")
        return next(t.p_WT[2] for t in reversed(targets[:i]) if t.p_WT is not None)

    assert close_z(table_z + 0.008) == pytest.approx(table_z + 0.008 + tip)
    assert close_z(table_z - 0.01) == pytest.approx(table_z + params.min_fingertip_height_m + tip)


def test_the_fold_over_arc_never_pulls_on_the_fold():
    """Every point of the arc is within the pick's distance of the hinge (the midpoint line
    between pick and place), it rises at most the lift height, and it ends at the place."""
    start, end = np.array([0.55, 0.08, 0.77]), np.array([0.40, -0.12, 0.79])
    r = 0.5 * np.linalg.norm((start - end)[:2])
    hinge = 0.5 * (start + end)
    for height in (0.12, 0.05):
        arc = np.array(fold_over_points(start, end, height, 0.01))
        assert np.allclose(arc[-1], end)
        steps = np.linalg.norm(np.diff(np.vstack([start, arc]), axis=0), axis=1)
        assert steps.max() <= 0.0101
        base = start[2] + (end[2] - start[2]) * np.linspace(0, 1, len(arc) + 1)[1:]
        rise = arc[:, 2] - base
        assert rise.max() == pytest.approx(min(height, r), abs=2e-3)
        d = np.hypot(np.linalg.norm(arc[:, :2] - hinge[:2], axis=1), rise)
        assert d.max() <= r + 1e-9

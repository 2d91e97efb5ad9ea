"""Tool IK on the washer-loading arm: the closing axis's sign is the one nearer the seed."""

import numpy as np

from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.planning.tool_ik import solve_tool_ik


def test_a_closing_axis_given_with_either_sign_keeps_the_seeds_wrist():
    """The gripper is symmetric under a half turn about its approach: asked for its own pose
    with the closing axis reversed, the IK keeps the seed (no half turn of the wrist)."""
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    model = make_planning_model(scenario)
    plant = model.plant()
    context = plant.GetMyMutableContextFromRoot(model.CreateDefaultContext())
    arm = plant.GetModelInstanceByName("arm")
    tcp = plant.GetFrameByName("grasp_center", plant.GetModelInstanceByName("gripper"))
    q_seed = plant.GetPositions(context, arm).copy()
    R = tcp.CalcPoseInWorld(context).rotation().matrix()
    p = tcp.CalcPoseInWorld(context).translation()
    for sign in (1.0, -1.0):
        ik = solve_tool_ik(plant, context, arm, tcp, p, R[:, 2], closing_axis_W=sign * R[:, 0],
                           restarts=0)
        assert ik.success, ik.reason
        np.testing.assert_allclose(ik.q, q_seed, atol=1e-3)

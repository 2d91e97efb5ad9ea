"""The GraspSelector on the bin-picking station's own camera render (empty basket).

The basket (``models/scene/laundry_basket.sdf``: outer 0.55 × 0.40 × 0.30 m) stands on the
bin stand (top at z = 0.40 m) at (0.48, 0), turned 90° about z, so its rim's outer corners
are at x = 0.48 ± 0.20, y = ± 0.275, z = 0.70 m.
"""

from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from stations.cameras import camera_info
from stations.scenario import load_scenario
from stations.station import hold_default_commands, make_station
from systems.grasp import GraspSelector, entropy_pipeline
from systems.grasp.cloud import CameraIntrinsics, depth_to_points
from systems.grasp.types import STATUS_FLAT

SCENARIOS = Path(__file__).resolve().parents[3] / "models" / "scenarios"
RIM_CORNERS_W = np.array(
    [[0.68, 0.275, 0.70], [0.28, 0.275, 0.70], [0.28, -0.275, 0.70], [0.68, -0.275, 0.70]]
)


@pytest.mark.parametrize("scenario_name", ["ideal_depth", "default"])
def test_empty_basket_is_found_and_gives_an_empty_result(scenario_name):
    scenario = load_scenario(filename=SCENARIOS / "bin_picking.scenarios.yaml",
                             scenario_name=scenario_name)
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario))
    config = scenario.cameras["bin_camera"]
    selector = builder.AddSystem(GraspSelector(camera_info(config), "entropy"))
    builder.Connect(station.GetOutputPort("bin_camera.depth_image"),
                    selector.GetInputPort("depth_image"))
    builder.Connect(station.GetOutputPort("bin_camera.body_pose_in_world"),
                    selector.GetInputPort("X_WC"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    hold_default_commands(station, station.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(0.15)  # the discrete camera has rendered a frame
    sel_context = selector.GetMyContextFromRoot(context)
    result = selector.GetOutputPort("grasp_candidates").Eval(sel_context)
    assert result.is_empty and result.status == STATUS_FLAT, result.reason
    # The bin itself is found where the models put it.
    st_context = station.GetMyContextFromRoot(context)
    depth = station.GetOutputPort("bin_camera.depth_image").Eval(st_context).data[:, :, 0]
    X_WC = station.GetOutputPort("bin_camera.body_pose_in_world").Eval(st_context)
    pl = entropy_pipeline(depth_to_points(depth, CameraIntrinsics.from_camera_info(
        camera_info(config))), X_WC=X_WC)
    assert pl.segmentation.found, pl.segmentation.reason
    X = X_WC.GetAsMatrix4()
    corners_W = pl.segmentation.corners @ X[:3, :3].T + X[:3, 3]
    err = np.linalg.norm(corners_W[:, None] - RIM_CORNERS_W[None], axis=2).min(axis=1)
    assert err.max() < 0.01

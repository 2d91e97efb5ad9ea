"""The inspectors on the washer-loading station's own renders (drum_camera, floor_camera).

The station (no garments, the two webcams only) is simulated for 0.15 s so that the discrete
cameras have rendered; the inspectors latch their references on their own at t = 0.1 s. The
simulator's poses are read here only as ground truth.
"""

import math

import cv2
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from stations.cameras import camera_info
from stations.scenario import load_scenario, scenario_file
from stations.station import hold_default_commands, make_station, station_plant
from systems.camera import CameraIntrinsics
from systems.inspection import (
    SOURCE_HOUGH,
    STATUS_OK,
    DrumGeometry,
    DrumInspector,
    FloorInspector,
    inspect_drum,
    inspect_floor,
)
from systems.inspection.projection import project


@pytest.fixture(scope="module")
def rendered():
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    scenario.garments = []
    scenario.cameras = {k: v for k, v in scenario.cameras.items()
                        if k in ("drum_camera", "floor_camera")}
    scenario.depth_noise = {}
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario))
    plant = station_plant(station)
    washer = plant.GetModelInstanceByName("washer")
    drum = builder.AddSystem(DrumInspector(camera_info(scenario.cameras["drum_camera"])))
    floor = builder.AddSystem(FloorInspector(camera_info(scenario.cameras["floor_camera"])))
    for system, cam in ((drum, "drum_camera"), (floor, "floor_camera")):
        builder.Connect(station.GetOutputPort(f"{cam}.rgb_image"),
                        system.GetInputPort("rgb_image"))
        builder.Connect(station.GetOutputPort(f"{cam}.body_pose_in_world"),
                        system.GetInputPort("X_WC"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    hold_default_commands(station, station.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(0.15)
    st = station.GetMyContextFromRoot(context)
    out = {"drum": drum, "floor": floor, "context": context, "plant": plant, "washer": washer,
           "geometry": DrumGeometry.from_plant(plant, washer)}
    for cam in ("drum_camera", "floor_camera"):
        out[cam] = (np.asarray(station.GetOutputPort(f"{cam}.rgb_image").Eval(st).data)[..., :3]
                    .copy(),
                    station.GetOutputPort(f"{cam}.body_pose_in_world").Eval(st),
                    CameraIntrinsics.from_camera_info(camera_info(scenario.cameras[cam])))
    pc = plant.GetMyContextFromRoot(context)
    out["truth"] = {name: plant.CalcRelativeTransform(pc, plant.world_frame(),
                                                      plant.GetFrameByName(name, washer))
                    for name in ("apriltag", "drum_opening_center", "drum_center")}
    return out


def _angle_deg(R1, R2):
    c = (np.trace(R1.matrix().T @ R2.matrix()) - 1) / 2
    return math.degrees(math.acos(np.clip(c, -1, 1)))


def test_the_tag_and_drum_agree_with_the_model_within_1cm_and_2deg(rendered):
    image, X_WC, k = rendered["drum_camera"]
    report = inspect_drum(image, image, k, X_WC)
    assert report.status == STATUS_OK, report.reason
    truth = rendered["truth"]
    assert np.linalg.norm(report.X_WT.translation() - truth["apriltag"].translation()) < 0.01
    assert _angle_deg(report.X_WT.rotation(), truth["apriltag"].rotation()) < 2.0
    assert np.linalg.norm(report.p_WO - truth["drum_opening_center"].translation()) < 0.01
    assert np.linalg.norm(report.p_WD - truth["drum_center"].translation()) < 0.01
    axis_true = truth["drum_opening_center"].rotation().matrix()[:, 0]
    assert report.drum_axis_W @ axis_true > math.cos(math.radians(2.0))


def test_the_predicted_drum_centre_is_where_hough_finds_the_circles(rendered):
    image, X_WC, k = rendered["drum_camera"]
    report = inspect_drum(image, image, k, X_WC)
    for circle in (report.inner, report.outer):
        assert circle.source == SOURCE_HOUGH
        d = np.hypot(circle.center_rc[0] - report.predicted_center_rc[0],
                     circle.center_rc[1] - report.predicted_center_rc[1])
        assert d < 4.0, (circle, report.predicted_center_rc)
    assert abs(report.inner.radius_m - 0.15) < 0.01
    assert abs(report.outer.radius_m - 0.185) < 0.01


def test_the_empty_drum_has_nothing_outside_and_the_system_agrees(rendered):
    image, X_WC, k = rendered["drum_camera"]
    assert not inspect_drum(image, image, k, X_WC).item_outside
    drum = rendered["drum"]
    ctx = drum.GetMyContextFromRoot(rendered["context"])
    assert drum.reference(ctx) is not None  # latched on its own at t = 0.1 s
    report = drum.GetOutputPort("drum_report").Eval(ctx)
    assert report.status == STATUS_OK and not report.item_outside, report.reason


def test_a_garment_pasted_across_the_rendered_rim_is_found(rendered):
    image, X_WC, k = rendered["drum_camera"]
    X_WO = rendered["truth"]["drum_opening_center"]
    # A blue cloth over the lower lip: y_O in ±6 cm, z_O from −21 to −12 cm, on the door plane.
    y0, y1, z0, z1 = -0.06, 0.06, -0.21, -0.12
    corners_O = np.array([[0, y0, z0], [0, y1, z0], [0, y1, z1], [0, y0, z1]], float)
    corners_W = corners_O @ X_WO.rotation().matrix().T + X_WO.translation()
    X_CW = X_WC.inverse()
    rc = project(k, corners_W @ X_CW.rotation().matrix().T + X_CW.translation())
    garment = image.copy()
    cv2.fillConvexPoly(garment, np.round(rc[:, ::-1]).astype(np.int32), (40, 60, 190))
    report = inspect_drum(garment, image, k, X_WC)
    assert report.item_outside, report.reason
    g_O = X_WO.inverse() @ report.grasp_W
    assert abs(g_O[0]) < 0.01
    assert y0 - 0.005 <= g_O[1] <= y1 + 0.005 and z0 - 0.005 <= g_O[2] <= z1 + 0.005
    r, c = (round(v) for v in report.grasp_rc)
    assert tuple(garment[r, c]) == (40, 60, 190)  # the grasp pixel is on the cloth


def test_the_empty_floor_has_nothing_fallen_and_the_system_agrees(rendered):
    image, X_WC, k = rendered["floor_camera"]
    report = inspect_floor(image, image, k, X_WC)
    assert report.status == STATUS_OK and not report.item_fallen
    floor = rendered["floor"]
    ctx = floor.GetMyContextFromRoot(rendered["context"])
    report = floor.GetOutputPort("floor_report").Eval(ctx)
    assert report.status == STATUS_OK and not report.item_fallen, report.reason


@pytest.mark.parametrize("rgb", [(200, 40, 40), (90, 90, 90)])
def test_a_blob_pasted_on_the_rendered_floor_is_found_within_2cm(rendered, rgb):
    image, X_WC, k = rendered["floor_camera"]
    center = np.array([0.30, -0.45, 0.0])  # on the floor in front of the camera
    th = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    ring_W = center + 0.09 * np.column_stack([np.cos(th), np.sin(th), 0 * th])
    X_CW = X_WC.inverse()
    rc = project(k, ring_W @ X_CW.rotation().matrix().T + X_CW.translation())
    assert (rc[:, 0] > 0).all() and (rc[:, 0] < k.height).all()
    blob = image.copy()
    cv2.fillPoly(blob, [np.round(rc[:, ::-1]).astype(np.int32)], rgb)
    report = inspect_floor(blob, image, k, X_WC)
    assert report.item_fallen, report.reason
    assert np.linalg.norm(report.grasp_W - center) < 0.02
    assert abs(report.grasp_W[2]) < 1e-9


def test_the_model_geometry_default_matches_the_plant(rendered):
    read, default = rendered["geometry"], DrumGeometry()
    assert np.allclose(read.X_TO.GetAsMatrix4(), default.X_TO.GetAsMatrix4(), atol=1e-9)

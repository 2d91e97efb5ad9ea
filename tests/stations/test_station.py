"""The simulated station: ports, cameras, arm tracking, wrist F/T."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import PortDataType

from stations.drivers import GripperDriver, JointPositionDriver
from stations.scenario import load_scenario, scenario_file
from stations.station import (
    SIM_ONLY_PORTS,
    hold_default_commands,
    make_station,
    station_plant,
)
from tests.conftest import bundled_scenarios

TASKS = ["washer_loading", "ironing", "unfolding", "bin_picking", "contour_tracing"]


def _scenario(task: str, name: str = "default", *, cameras: bool = True):
    scenario = load_scenario(filename=scenario_file(task), scenario_name=name)
    scenario.garments = []  # these tests are about the rigid station
    if not cameras:
        scenario.cameras = {}
        scenario.depth_noise = {}
    return scenario


def _rendered_context(station):
    """A context in which the cameras' first (t = 0) samples have been taken."""
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    simulator.AdvanceTo(1e-3)
    return simulator, context


@pytest.fixture(scope="module", params=[(p, n) for p, n in bundled_scenarios()],
                ids=lambda pn: f"{pn[0].name.split('.')[0]}-{pn[1]}")
def built(request):
    path, name = request.param
    scenario = load_scenario(filename=path, scenario_name=name)
    return scenario, make_station(scenario)


def test_every_scenario_builds_with_its_ports(built):
    scenario, station = built
    assert station.get_name() == "station"
    plant = station_plant(station)
    for name, driver in scenario.model_drivers.items():
        n = plant.num_positions(plant.GetModelInstanceByName(name))
        if isinstance(driver, JointPositionDriver):
            assert station.GetInputPort(f"{name}.position").size() == n
            assert station.GetOutputPort(f"{name}.state_estimated").size() == 2 * n
            assert station.GetOutputPort(f"{name}.torque_external").size() == n
            assert station.GetOutputPort(f"{name}.torque_commanded").size() == n
            assert station.GetOutputPort(f"{name}.position_commanded").size() == n
        else:
            assert isinstance(driver, GripperDriver)
            assert station.GetInputPort(f"{name}.position").size() == 1
            assert station.GetInputPort(f"{name}.force_limit").size() == 1
            assert station.GetOutputPort(f"{name}.state_measured").size() == 2
            assert station.GetOutputPort(f"{name}.force_measured").size() == 1
    for name in scenario.force_torque_sensors:
        assert station.GetOutputPort(f"{name}.wrench").size() == 6
    for name, camera in scenario.cameras.items():
        for signal, enabled in (("rgb_image", camera.rgb), ("depth_image", camera.depth),
                                ("label_image", camera.label)):
            assert station.HasOutputPort(f"{name}.{signal}") == enabled
            if enabled:
                port = station.GetOutputPort(f"{name}.{signal}")
                assert port.get_data_type() == PortDataType.kAbstractValued
    for name in SIM_ONLY_PORTS:
        assert station.HasOutputPort(name)


def test_every_camera_renders_its_resolution(built):
    scenario, station = built
    _, context = _rendered_context(station)
    for name, camera in scenario.cameras.items():
        if camera.rgb:
            rgb = station.GetOutputPort(f"{name}.rgb_image").Eval(context)
            assert (rgb.height(), rgb.width()) == (camera.height, camera.width)
            pixels = np.asarray(rgb.data)[..., :3]
            if name == "finger_camera":  # looks across the finger gap at the lit panel
                assert np.percentile(pixels, 1) > 200, "the panel should fill the view"
            else:
                assert pixels.std() > 5, f"{name}: a blank image"
        if camera.depth:
            depth = station.GetOutputPort(f"{name}.depth_image").Eval(context)
            assert (depth.height(), depth.width()) == (camera.height, camera.width)


# The depth a downward camera sees at its centre pixel, checked against the model's surface.
DEPTH_CASES = [
    ("washer_loading", "overhead_camera", "basket", "inner_floor_center"),
    ("ironing", "overhead_camera", "board", "top_center"),
    ("unfolding", "overhead_camera", "table", "top_center"),
    ("bin_picking", "bin_camera", "basket", "inner_floor_center"),
]


@pytest.mark.parametrize(("task", "camera", "model", "frame"), DEPTH_CASES)
def test_overhead_depth_matches_the_model_within_1cm(task, camera, model, frame):
    scenario = _scenario(task, "ideal_depth")
    scenario.cameras = {camera: scenario.cameras[camera]}
    station = make_station(scenario)
    _, context = _rendered_context(station)
    plant = station_plant(station)
    plant_context = plant.GetMyContextFromRoot(context)
    surface_z = plant.CalcRelativeTransform(
        plant_context, plant.world_frame(),
        plant.GetFrameByName(frame, plant.GetModelInstanceByName(model)),
    ).translation()[2]
    camera_z = scenario.cameras[camera].X_PB.GetDeterministicValue().translation()[2]
    depth = np.asarray(station.GetOutputPort(f"{camera}.depth_image").Eval(context).data)
    h, w = depth.shape[:2]
    centre = depth[h // 2 - 2 : h // 2 + 3, w // 2 - 2 : w // 2 + 3]
    assert np.median(centre) == pytest.approx(camera_z - surface_z, abs=0.01)


def test_noisy_depth_is_noisy_but_close():
    scenario = _scenario("washer_loading")
    scenario.cameras = {"overhead_camera": scenario.cameras["overhead_camera"]}
    station = make_station(scenario)
    _, context = _rendered_context(station)
    ideal = _scenario("washer_loading", "ideal_depth")
    ideal.cameras = {"overhead_camera": ideal.cameras["overhead_camera"]}
    ideal_station = make_station(ideal)
    _, ideal_context = _rendered_context(ideal_station)
    noisy = np.asarray(station.GetOutputPort("overhead_camera.depth_image").Eval(context).data)
    clean = np.asarray(
        ideal_station.GetOutputPort("overhead_camera.depth_image").Eval(ideal_context).data
    )
    both = np.isfinite(noisy) & np.isfinite(clean) & (clean > 0)
    difference = noisy[both] - clean[both]
    robust_sigma = 1.4826 * np.median(np.abs(difference - np.median(difference)))
    assert 0.0005 < robust_sigma < 0.004  # Kinect v2 at 1-2 m: about 1.5 mm
    assert abs(np.median(difference)) < 0.002
    assert np.isnan(noisy).any(), "edges and grazing surfaces should drop pixels"


def test_arm_tracks_a_joint_step_within_1_mrad_after_1_s():
    scenario = _scenario("washer_loading", cameras=False)
    station = make_station(scenario)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    plant = station_plant(station)
    arm = plant.GetModelInstanceByName("arm")
    q0 = plant.GetPositions(plant.GetMyContextFromRoot(context), arm)
    step = np.array([0.2, -0.15, 0.1, 0.2, -0.2, 0.3])
    station.GetInputPort("arm.position").FixValue(context, q0 + step)
    simulator.AdvanceTo(1.0)
    q = station.GetOutputPort("arm.state_estimated").Eval(context)[:6]
    assert np.max(np.abs(q - (q0 + step))) < 1e-3


def test_iron_wrench_at_rest_reads_the_iron_weight():
    scenario = _scenario("ironing", cameras=False)
    station = make_station(scenario)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    simulator.AdvanceTo(0.5)
    plant = station_plant(station)
    plant_context = plant.GetMyContextFromRoot(context)
    iron = plant.GetModelInstanceByName("iron")
    mass = sum(plant.get_body(b).get_mass(plant_context) for b in plant.GetBodyIndices(iron))
    sensor = plant.GetFrameByName("ft_sensor", iron)
    R_WS = sensor.CalcPoseInWorld(plant_context).rotation()
    wrench = station.GetOutputPort("iron.wrench").Eval(context)
    f_W = R_WS @ wrench[3:]
    g = np.linalg.norm(plant.gravity_field().gravity_vector())
    assert f_W[2] == pytest.approx(-mass * g, rel=0.02)
    assert np.linalg.norm(f_W[:2]) < 0.02 * mass * g


def test_gripper_opens_to_its_command():
    scenario = _scenario("washer_loading", cameras=False)
    station = make_station(scenario)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    station.GetInputPort("gripper.position").FixValue(context, [0.09])
    simulator.AdvanceTo(1.0)
    width = station.GetOutputPort("gripper.state_measured").Eval(context)[0]
    assert width == pytest.approx(0.09, abs=2e-3)

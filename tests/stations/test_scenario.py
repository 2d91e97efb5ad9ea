"""Scenario loading: every bundled scenario loads; bad files name the file and the key."""

from __future__ import annotations

import pytest

from stations.drivers import GripperDriver, JointPositionDriver
from stations.packages import INTERNET_PACKAGES
from stations.scenario import ScenarioError, load_scenario, scenario_file
from tests.conftest import bundled_scenarios

TASK_FILES = ["washer_loading", "ironing", "unfolding", "bin_picking", "contour_tracing"]


@pytest.mark.parametrize("task", TASK_FILES)
def test_every_task_has_a_scenario_file(task):
    assert scenario_file(task).is_file()
    assert scenario_file(task.replace("_", "-")) == scenario_file(task)


@pytest.mark.parametrize(("path", "name"), bundled_scenarios(), ids=lambda x: str(x))
def test_bundled_scenario_loads(path, name):
    scenario = load_scenario(filename=path, scenario_name=name)
    assert scenario.directives, "a station needs models"
    assert scenario.model_drivers
    for driver in scenario.model_drivers.values():
        assert isinstance(driver, JointPositionDriver | GripperDriver)
    for camera_name, camera in scenario.cameras.items():
        assert camera.name == camera_name


def test_scenario_text_overrides_file():
    scenario = load_scenario(
        filename=scenario_file("washer_loading"), scenario_name="default",
        scenario_text="{simulation_duration: 0.25, random_seed: 7}",
    )
    assert scenario.simulation_duration == 0.25
    assert scenario.random_seed == 7


def test_anchored_variant_inherits_and_overrides():
    default = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    ideal = load_scenario(filename=scenario_file("washer_loading"), scenario_name="ideal_depth")
    assert len(ideal.directives) == len(default.directives)
    assert default.depth_noise["overhead_camera"].enabled
    assert not ideal.depth_noise["overhead_camera"].enabled


def test_unknown_key_names_file_and_key(tmp_scenario):
    path = tmp_scenario("default:\n  simulation_durration: 1.0\n")
    with pytest.raises(ScenarioError, match=r"bad\.scenarios\.yaml.*simulation_durration"):
        load_scenario(filename=path, scenario_name="default")


def test_wrong_type_names_file_and_key(tmp_scenario):
    path = tmp_scenario("default:\n  random_seed: [1, 2]\n")
    with pytest.raises(ScenarioError, match=r"bad\.scenarios\.yaml.*random_seed"):
        load_scenario(filename=path, scenario_name="default")


def test_missing_model_file_names_file_and_key(tmp_scenario):
    path = tmp_scenario(
        "default:\n  directives:\n"
        "    - add_model: {name: ghost, file: package://laundry_station/nope/ghost.sdf}\n"
    )
    with pytest.raises(ScenarioError, match=r"bad\.scenarios\.yaml.*directives\[0\]"
                                            r"\.add_model\.file.*ghost\.sdf"):
        load_scenario(filename=path, scenario_name="default")


def test_internet_models_are_refused(tmp_scenario):
    path = tmp_scenario(
        "default:\n  directives:\n"
        f"    - add_model: {{name: x, file: package://{INTERNET_PACKAGES[0]}/iiwa/x.sdf}}\n"
    )
    with pytest.raises(ScenarioError, match="internet"):
        load_scenario(filename=path, scenario_name="default")


def test_unknown_scenario_name_lists_the_names(tmp_scenario):
    path = tmp_scenario("default: {}\nother: {}\n")
    with pytest.raises(ScenarioError, match=r"no scenario named 'typo'.*default, other"):
        load_scenario(filename=path, scenario_name="typo")


def test_driver_for_missing_model_is_named(tmp_scenario):
    path = tmp_scenario("default:\n  model_drivers:\n    arm: !JointPositionDriver {}\n")
    with pytest.raises(ScenarioError, match=r"model_drivers\.arm"):
        load_scenario(filename=path, scenario_name="default")


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(filename=tmp_path / "none.yaml", scenario_name="default")


def test_unknown_depth_sensor_is_named(tmp_scenario):
    path = tmp_scenario(
        "default:\n  cameras:\n    cam: {name: cam}\n  depth_noise:\n    cam: {sensor: kinect_v9}\n"
    )
    with pytest.raises(ScenarioError, match=r"depth_noise\.cam\.sensor.*kinect_v9"):
        load_scenario(filename=path, scenario_name="default")


@pytest.mark.parametrize(("garments", "key"), [
    ("[{kind: towel, placement: attic}]", r"garments\[0\]\.placement.*attic"),
    ("[{kind: towel, count: 0}]", r"garments\[0\]\.count"),
    ("[{kind: towel, placement: basket}, {kind: polo, placement: table}]", "one placement"),
])
def test_bad_garments_are_named(garments, key):
    with pytest.raises(ScenarioError, match=key):
        load_scenario(scenario_text=f"{{garments: {garments}}}")


@pytest.mark.parametrize(("pinch", "key"), [
    ("{arm: {pad_clearance_m: 0.0}}", r"cloth_pinch\.arm: not a gripper"),
    ("{gripper: {pad_clearance_m: -0.001}}", r"cloth_pinch\.gripper\.pad_clearance_m.*-0\.001"),
])
def test_bad_cloth_pinch_is_named(pinch, key):
    with pytest.raises(ScenarioError, match=key):
        load_scenario(filename=scenario_file("unfolding"), scenario_name="default",
                      scenario_text=f"{{cloth_pinch: {pinch}}}")


def test_the_unfolding_gripper_pinches_from_its_fingertips():
    """The pad clearance reaches the cloth model's view of the gripper."""
    from stations.station import make_station

    scenario = load_scenario(filename=scenario_file("unfolding"), scenario_name="default",
                             scenario_text="{garments: [{kind: towel, placement: table}]}")
    cloth = make_station(scenario, None).GetSubsystemByName("cloth")
    (gripper,) = cloth.grippers
    assert gripper.geometry.pad_clearance_m == 0.0
    other = load_scenario(filename=scenario_file("unfolding"), scenario_name="default",
                          scenario_text="{garments: [{kind: towel, placement: table}], "
                                        "cloth_pinch: {gripper: {pad_clearance_m: 0.003}}}")
    (chosen,) = make_station(other, None).GetSubsystemByName("cloth").grippers
    assert chosen.geometry.pad_clearance_m == pytest.approx(0.003)

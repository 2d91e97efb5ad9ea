"""`laundry run bin-picking`: select → approach → close → lift → hold, scored from the cloth's
ground truth; and the selector on the station's rendered bin."""

from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.bin_picking import CAMERA, episode_garments
from diagrams.cli import main
from stations.cameras import camera_info
from stations.scenario import GarmentConfig, load_scenario, scenario_file
from stations.station import hold_default_commands, make_station, station_plant
from systems.cloth.cloth_system import CLOTH_LABEL_BASE
from systems.grasp import GraspSelector


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("bin_picking")
    status = main(["run", "bin-picking", "--method", "entropy", "--garments", "1", "--seed",
                   "4", "--out", str(out), "--no-progress"])
    assert status == 0
    return out


def test_one_garment_is_lifted_and_held(run_dir):
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["task"] == "bin-picking" and metrics["seed"] == 4
    for key in ("sim_time_s", "wall_time_s", "real_time_factor"):
        assert metrics[key] > 0
    row = metrics["methods"]["entropy"]
    assert row.keys() >= {"attempts", "successes", "success_rate", "mean_selection_time_s"}
    (episode,) = metrics["episodes"]
    assert episode["attempted"], episode["reason"]
    assert row["attempts"] == 1 and row["successes"] == int(episode["success"])
    assert episode["success"] and episode["garments_held"] == 1
    assert episode["lift_m"] > 0.24
    assert episode["sim_time_s"] < 14.0, "the run stops once the hold is over"


def test_run_writes_the_pictures_and_replay(run_dir):
    for name in ("grasps", "depth", "labels", "score_map", "mask", "convexity_map"):
        picture = cv2.imread(str(run_dir / f"entropy_{name}.png"))
        assert picture is not None, name
    grasps = cv2.imread(str(run_dir / "entropy_grasps.png"))
    green = (grasps[..., 1] > 200) & (grasps[..., 0] < 60) & (grasps[..., 2] < 60)
    assert green.sum() > 50, "the chosen grasp is drawn"
    assert (run_dir / "replay.html").stat().st_size > 10_000


def test_bad_method_or_garment_count_exits_2(capsys, tmp_path):
    assert main(["run", "bin-picking", "--method", "nope", "--out", str(tmp_path)]) == 2
    assert "nope" in capsys.readouterr().err
    assert main(["run", "bin-picking", "--garments", "9", "--out", str(tmp_path)]) == 2
    assert "--garments 9" in capsys.readouterr().err


def test_episode_garments_are_seeded_and_within_the_basket_limit():
    assert episode_garments(7) == episode_garments(7)
    counts = {len(episode_garments(s)) for s in range(40)}
    assert counts == {1, 2, 3, 4, 5}
    assert len(episode_garments(3, 2)) == 2


def test_selector_on_the_rendered_bin_grasps_cloth_inside_the_safe_crop():
    scenario = load_scenario(filename=scenario_file("bin_picking"), scenario_name="ideal_depth")
    scenario = replace(scenario, random_seed=11, garments=[
        GarmentConfig(kind="towel"), GarmentConfig(kind="t_shirt")])
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario))
    selector = builder.AddSystem(GraspSelector(camera_info(scenario.cameras[CAMERA]), "entropy"))
    builder.Connect(station.GetOutputPort(f"{CAMERA}.depth_image"),
                    selector.GetInputPort("depth_image"))
    builder.Connect(station.GetOutputPort(f"{CAMERA}.body_pose_in_world"),
                    selector.GetInputPort("X_WC"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    hold_default_commands(station, station.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(0.15)
    result = selector.GetOutputPort("grasp_candidates").Eval(selector.GetMyContextFromRoot(
        context))
    assert not result.is_empty, result.reason
    labels = station.GetOutputPort(f"{CAMERA}.label_image").Eval(
        station.GetMyContextFromRoot(context)).data[..., 0]
    plant = station_plant(station)
    plant_context = plant.CreateDefaultContext()
    basket = plant.GetModelInstanceByName("basket")
    lo = plant.GetFrameByName("rim_inner_min", basket).CalcPoseInWorld(plant_context)
    hi = plant.GetFrameByName("rim_inner_max", basket).CalcPoseInWorld(plant_context)
    lo, hi = np.minimum(lo.translation(), hi.translation()), np.maximum(
        lo.translation(), hi.translation())
    for c in result.candidates:
        r, col = c.pixel_rc
        window = labels[max(r - 1, 0):r + 2, max(col - 1, 0):col + 2]
        assert np.any(window >= CLOTH_LABEL_BASE), f"grasp at {c.pixel_rc} is not on cloth"
        assert np.all(c.position_m[:2] > lo[:2] + 0.02) and np.all(
            c.position_m[:2] < hi[:2] - 0.02), f"grasp {c.position_m} is not inside the crop"
        assert lo[2] - 0.30 < c.position_m[2] < hi[2]

"""`laundry run washer-loading`: the main job — its outputs, the browser check, and one full
episode with 2 garments that leaves the basket empty."""

from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from diagrams.bin_picking import basket_image_roi
from diagrams.cli import main
from diagrams.replay import screenshot_replay
from diagrams.washer_inspection import case_scenario
from diagrams.washer_loading import BASKET_CAMERA, Washer, run_drum_correction
from stations.cameras import camera_info
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from stations.station import hold_default_commands, make_station
from systems.camera import CameraIntrinsics
from systems.grasp.cloud import depth_to_points

METRIC_KEYS = {"task", "seed", "sim_time_s", "wall_time_s", "real_time_factor", "garments",
               "attempts", "complete", "partial", "fell", "recoveries", "garments_left",
               "all_loaded"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("washer_loading")
    status = main(["run", "washer-loading", "--out", str(out), "--no-progress",
                   "--scenario-text", "{simulation_duration: 1.0}"])
    assert status == 0
    return out


def test_run_writes_metrics_replay_and_camera_pictures(run_dir):
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics.keys() >= METRIC_KEYS
    assert metrics["task"] == "washer-loading"
    # one second in: the first load has started, nothing has left the basket yet
    assert metrics["garments"] == 3 and metrics["garments_left"] == 3
    assert metrics["attempts"] == 1 and metrics["all_loaded"] is False
    assert metrics["episodes"][0]["end_reason"].startswith("time bound")
    assert metrics["sim_time_s"] == pytest.approx(1.0)
    assert metrics["real_time_factor"] == pytest.approx(
        metrics["sim_time_s"] / metrics["wall_time_s"], rel=0.01)
    html = (run_dir / "replay.html").read_text()
    assert "<html" in html.lower() and len(html) > 10_000
    for camera in ("overhead_camera", "drum_camera", "floor_camera"):
        picture = cv2.imread(str(run_dir / f"{camera}_rgb.png"))
        assert picture is not None and picture.std() > 5
    assert cv2.imread(str(run_dir / "overhead_camera_depth.png")) is not None


def test_replay_draws_the_station_in_a_browser(run_dir):
    png = screenshot_replay(run_dir / "replay.html", run_dir / "replay_screenshot.png")
    picture = cv2.imread(str(png))
    assert picture is not None
    assert picture.std() > 10, "the canvas is blank"
    b, g, r = (picture[..., i].astype(int) for i in range(3))
    orange = (r > 170) & (g > 50) & (g < 170) & (b < 90) & (r - g > 60)
    assert orange.sum() > 300, f"the arm's orange covers only {orange.sum()} pixels"
    red = (r > 120) & (g < 60) & (b < 60)  # the T-shirt in the basket (cloth drawn by itself)
    assert red.sum() > 100, f"the cloth's red covers only {red.sum()} pixels"


def test_one_episode_with_two_garments_empties_the_basket_into_the_drum(tmp_path):
    assert main(["run", "washer-loading", "--garments", "2", "--seed", "3", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    episode = metrics["episodes"][0]
    assert episode["end_reason"].startswith("basket empty"), episode["end_reason"]
    assert metrics["garments"] == 2 and metrics["garments_left"] == 0
    assert metrics["garments_in_drum"] == 2 and metrics["all_loaded"] is True
    assert [end["share_inside"] for end in episode["garment_ends"]] == [1.0, 1.0]
    assert metrics["attempts"] >= 1
    assert metrics["complete"] + metrics["partial"] + metrics["fell"] == metrics["attempts"]
    for name in ("attempt1_grasp.png", "inspection00_drum.png", "inspection01_floor.png"):
        picture = cv2.imread(str(tmp_path / name))
        assert picture is not None and picture.std() > 1, name


def test_the_ground_truth_scoring_of_garments():
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    washer = Washer.from_scenario(scenario)
    X_WO = washer.X_WO

    def at(x_O, y_O, z_O):  # a point in the drum-opening frame, in world
        return (X_WO @ np.array([x_O, y_O, z_O, 1.0]))[:3]

    basket = 0.5 * (washer.basket_lo + washer.basket_hi)
    garments = {
        "in_drum": [at(-0.2, 0.0, -0.1), at(-0.05, 0.1, 0.0)],
        "on the lip, in the opening": [at(-0.2, 0.0, -0.1), at(0.015, 0.0, -0.15)],
        "partly_out": [at(-0.2, 0.0, -0.1), at(0.05, 0.0, -0.2)],
        "on_floor": [np.array([0.3, 0.0, 0.01]), np.array([0.3, 0.1, 0.05])],
        "in_basket": [basket, basket + 0.01],
        "elsewhere": [np.array([0.0, -0.5, 1.5])] * 2,
    }
    positions = np.array([p for points in garments.values() for p in points])
    garment_id = np.repeat(np.arange(len(garments)), 2)
    assert washer.classify(positions, garment_id) == [
        "in_drum", "in_drum", "partly_out", "on_floor", "in_basket", "elsewhere"]
    ends = washer.garment_ends(positions, garment_id)
    partly_out, on_floor = ends[2], ends[3]
    assert partly_out["share_inside"] == 0.5 and on_floor["share_on_floor"] == 0.5
    np.testing.assert_allclose(on_floor["centroid_m"], [0.3, 0.05, 0.03], atol=1e-3)
    np.testing.assert_allclose(on_floor["lowest_m"], [0.3, 0.0, 0.01], atol=1e-3)
    np.testing.assert_allclose(ends[5]["highest_m"], [0.0, -0.5, 1.5], atol=1e-3)
    assert ends[4]["share_in_basket"] == 1.0 and ends[5]["share_in_basket"] == 0.0


def test_bad_input_exits_2_with_one_line(capsys, tmp_path):
    assert main(["run", "washer-loading", "--scenario-name", "nope", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nope" in err
    assert main(["run", "washer-loading", "--method", "nope", "--out", str(tmp_path)]) == 2
    assert "--method 'nope'" in capsys.readouterr().err
    assert main(["run", "washer-loading", "--garments", "9", "--out", str(tmp_path)]) == 2
    assert "--garments 9" in capsys.readouterr().err
    assert main(["run", "washer-loading", "--method", "entropy+collar", "--out",
                 str(tmp_path)]) == 2
    assert "--method 'entropy+collar'" in capsys.readouterr().err


def test_the_basket_roi_holds_the_basket_interior_seen_by_the_overhead_camera():
    """MGAC's region (the fallback of the default method) against the rendered depth: the
    pixels that see the inside of the basket (floor and walls below the rim) lie in it, and
    it is not much larger."""
    scenario = replace(load_scenario(filename=scenario_file("washer_loading"),
                                     scenario_name="ideal_depth"), garments=[])
    station = make_station(scenario)
    context = station.CreateDefaultContext()
    hold_default_commands(station, context)
    depth = station.GetOutputPort(f"{BASKET_CAMERA}.depth_image").Eval(context).data[:, :, 0]
    X_WC = station.GetOutputPort(f"{BASKET_CAMERA}.body_pose_in_world").Eval(context)
    k = CameraIntrinsics.from_camera_info(camera_info(scenario.cameras[BASKET_CAMERA]))
    plant = make_planning_model(scenario).plant()
    roi = basket_image_roi(plant, scenario, BASKET_CAMERA)
    basket = plant.GetModelInstanceByName("basket")
    plant_context = plant.CreateDefaultContext()
    X_LW = plant.GetFrameByName("rim_inner_min", basket).CalcPoseInWorld(plant_context).inverse()
    hi_L = X_LW @ plant.GetFrameByName("rim_inner_max", basket).CalcPoseInWorld(
        plant_context).translation()
    p_C = depth_to_points(depth, k).reshape(-1, 3)
    p_L = (X_LW @ X_WC).multiply(np.nan_to_num(p_C, nan=1e3).T).T
    inside = ((p_L[:, 0] > -0.005) & (p_L[:, 0] < hi_L[0] + 0.005) & (p_L[:, 1] > -0.005)
              & (p_L[:, 1] < hi_L[1] + 0.005) & (p_L[:, 2] < -0.005) & (p_L[:, 2] > -0.35))
    rows, cols = np.divmod(np.flatnonzero(inside), k.width)
    assert len(rows) > 5000, "the camera sees the basket's inside"
    r0, r1, c0, c1 = roi
    assert (rows >= r0).all() and (rows < r1).all() and (cols >= c0).all() and (cols < c1).all()
    seen = (rows.max() - rows.min() + 1) * (cols.max() - cols.min() + 1)
    assert (r1 - r0) * (c1 - c0) < 1.15 * seen
    with pytest.raises(ValueError, match="no camera named 'nope'"):
        basket_image_roi(plant, scenario, "nope")


def test_the_drum_correction_tucks_a_towel_hanging_over_the_rim_into_the_drum():
    """The drum inspection of a towel hanging out over the door's lower rim, and its
    correction, in the whole diagram, scored by the cloth's ground truth: the tuck has the
    whole towel inside the drum when it lets go. Where the towel ends is chaotic, and a
    rate (`benchmarks/washer_corrections.py`): the open fingers leaving the drum can drag
    a towel draped over them out again (README, "The tuck-in's leave"), which this scene
    did when the cloth kernels were compiled for another CPU."""
    scenario = replace(case_scenario("door_rim", "towel", 0), simulation_duration=40.0)
    run = run_drum_correction(scenario)
    assert run["before"] == ["partly_out"]
    assert 0.0 < run["before_ends"][0]["share_inside"] < 1.0
    first = run["attempt"]
    assert first.outcome == "partial" and first.corrections[0].kind == "drum", first
    assert first.corrections[0].executed, first.corrections[0].reason
    assert run["release_ends"], "the tuck released"
    assert run["release_ends"][0][0]["share_inside"] == 1.0, run["release_ends"][0]

"""`laundry run collar-grasp` (diagrams.collar_grasp): a crumpled polo on the table, the
collar detector's grasp picked by the arm, scored by the cloth's ground truth. The detector
is trained here on a small rendered set (four images): whether it finds the collar is the
benchmark's figure, not this test's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from diagrams import collar_dataset
from diagrams import collar_grasp as mut
from diagrams.cli import main
from stations.scenario import load_scenario, scenario_file
from stations.station import make_station

SEED = 5


def _scenario(model: str = "", seed: int = SEED):
    scenario = load_scenario(filename=scenario_file("collars"), scenario_name="grasp")
    scenario.collar_model = model
    scenario.random_seed = seed
    return scenario


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    root = tmp_path_factory.mktemp("collar_data")
    scenes = collar_dataset.CollarScenes(SEED)
    collar_dataset.generate_subset(scenes, root / "blue_polo", "blue_polo", 4, SEED)
    out = root / "model.npz"
    collar_dataset.train_collars(root, out, feature_set="sift", sift_words=32,
                                 progress=False)
    return out


def test_the_crumpled_placement_drops_the_polo_onto_the_table():
    station = make_station(_scenario())
    cloth = station.GetSubsystemByName("cloth")
    p = cloth.cloth_state(cloth.CreateDefaultContext()).positions
    table_top = 0.75
    assert p[:, 2].min() > table_top - 0.002, "nothing below the table top"
    assert np.percentile(p[:, 2], 90) < table_top + 0.12, "lying on it, not flying"
    # crumpled: on a footprint under half the polo's laid flat (0.50 m²), in folds up to
    # several centimetres high
    from scipy.spatial import ConvexHull

    assert ConvexHull(p[:, :2]).volume < 0.25
    assert p[:, 2].std() > 0.01
    assert set(cloth.scene_truth) >= {"folds", "compression", "collar_indices"}
    assert len(mut.collar_particles(station)) > 10


def test_a_scenario_without_a_model_or_with_a_missing_one_is_named(tmp_path):
    with pytest.raises(ValueError, match="collar_model"):
        mut.build_collar_grasp(_scenario())
    with pytest.raises(ValueError, match=r"nowhere\.npz"):
        mut.build_collar_grasp(_scenario(str(tmp_path / "nowhere.npz")))


def test_one_grasp_picks_a_detection_and_scores_it_by_the_ground_truth(model, tmp_path):
    out = tmp_path / "run"
    assert main(["run", "collar-grasp", "--seed", str(SEED), "--out", str(out),
                 "--no-progress", "--scenario-text", f"{{collar_model: {model}}}"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["task"] == "collar-grasp" and metrics["episodes_run"] == 1
    (episode,) = metrics["episodes"]
    assert episode["method"] == "collar" and episode["garments"] == ["polo"]
    for name in ("replay.html", "collar_grasps.png", "collar_truth.png"):
        assert (out / name).is_file(), name
    assert episode["attempted"], episode["reason"]
    # The grasp picked is a detection's grasp point on the cloth ...
    scenario = _scenario(str(model))
    station = make_station(scenario)
    cloth = station.GetSubsystemByName("cloth")
    p0 = cloth.cloth_state(cloth.CreateDefaultContext()).positions
    grasp = np.array(episode["grasp_m"])
    assert np.linalg.norm(p0 - grasp, axis=1).min() < 0.015
    # ... scored against the collar particles where the polo lay, and what the pads hold
    collar = mut.collar_particles(station)
    distance = np.linalg.norm(p0[collar, :2] - grasp[:2], axis=1).min()  # in the table plane
    assert episode["collar_distance_m"] == pytest.approx(distance, abs=1e-4)
    assert episode["on_collar"] == (distance <= mut.ON_COLLAR_M)
    assert episode["collar_held"] == (episode["collar_particles_held"] > 0)
    assert metrics["on_collar"] == int(episode["on_collar"])
    assert episode["lifted"] == (episode["lift_m"] >= 0.8 * mut.LIFT_M)

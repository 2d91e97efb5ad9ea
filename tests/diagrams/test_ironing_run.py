"""The ironing task diagram: perceive → plan → iron on the simulated station."""

from __future__ import annotations

import json

import numpy as np
import pytest

from diagrams import ironing as mut
from diagrams.cli import main
from stations.scenario import load_scenario, scenario_file

METRIC_KEYS = ("task", "seed", "sim_time_s", "wall_time_s", "real_time_factor", "wrinkleness",
               "iterations", "force_error_rms_frac", "force_error_max_frac", "path_error_rms_m",
               "time_per_iteration_s")


def test_one_iteration_on_a_one_wrinkle_garment_lowers_the_true_wrinkle(tmp_path):
    scenario = load_scenario(
        filename=scenario_file("ironing"), scenario_name="default",
        scenario_text="{simulation_duration: 40.0, garments: [{kind: osawa_triangle, "
                      "placement: board, wrinkles: 1}]}")
    scenario.cameras[mut.CAMERA].fps = 2.0  # perception reads one settled frame: render less
    metrics = mut.run_ironing(scenario, mut.IroningTaskParams(max_iterations=1), tmp_path)
    assert metrics["iterations"] == 1, metrics["stop_reason"]
    assert metrics["faults"] == []
    heights = metrics["ground_truth_wrinkle_height_m"]
    assert len(heights) == 2
    assert heights[1] < 0.5 * heights[0], f"ground-truth wrinkle height {heights}"
    w = metrics["wrinkleness"]
    assert w[0] > 0.005 and w[1] < w[0]
    assert metrics["force_error_rms_frac"] < 0.05
    assert metrics["path_error_rms_m"] < 0.01
    for name in ("iteration_0_wild", "iteration_0_mask", "iteration_0_skeleton",
                 "iteration_0_path", "iteration_1_wild", "force_vs_time"):
        assert (tmp_path / f"{name}.png").stat().st_size > 500, name


def test_laundry_run_ironing_writes_the_metrics_keys_and_a_replay(tmp_path, capsys):
    assert main(["run", "ironing", "--scenario-name", "wrinkled", "--scenario-text",
                 "{simulation_duration: 2.6}", "--no-progress", "--out", str(tmp_path)]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    for key in METRIC_KEYS:
        assert key in metrics, key
    assert metrics["task"] == "ironing"
    assert len(metrics["wrinkleness"]) == 1, "perceived once before ironing"
    assert metrics["iterations"] == 0 and metrics["complete"] is False
    assert (tmp_path / "replay.html").stat().st_size > 10_000
    assert (tmp_path / "iteration_0_wild.png").is_file()
    assert (tmp_path / "force_vs_time.png").is_file()


@pytest.mark.parametrize("argv, words", [
    (["--scenario-name", "default"], "garment"),
    (["--scenario-name", "wrinkled", "--episodes", "2"], "episodes"),
    (["--scenario-name", "wrinkled", "--scenario-text",
      "{garments: [{kind: osawa_triangle, placement: table}]}"], "board"),
])
def test_bad_input_exits_2_with_a_one_line_reason(tmp_path, capsys, argv, words):
    assert main(["run", "ironing", *argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err


def test_force_plot_and_plan_pictures_of_an_empty_plan(tmp_path):
    t = np.linspace(0, 1, 11)
    mut.write_force_plot(t, -60 + 0 * t, np.full(11, 3.0), -60.0, tmp_path / "f.png")
    assert (tmp_path / "f.png").is_file()
    from systems.ironing.planner import IroningPlan

    assert mut.write_plan_pictures(IroningPlan.empty("no garment"), tmp_path, "x") == []

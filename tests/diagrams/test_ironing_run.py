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
               "time_per_iteration_s", "views_fused", "fused_points")


def test_one_iteration_on_a_one_wrinkle_garment_lowers_the_true_wrinkle(tmp_path):
    scenario = load_scenario(
        filename=scenario_file("ironing"), scenario_name="default",
        scenario_text="{simulation_duration: 40.0, garments: [{kind: osawa_triangle, "
                      "placement: board, wrinkles: 1}]}")
    metrics = mut.run_ironing(scenario, mut.IroningTaskParams(max_iterations=1), tmp_path)
    assert metrics["iterations"] == 1, metrics["stop_reason"]
    assert metrics["views_fused"] == 2  # the overhead Kinect v2 and the second one
    assert len(metrics["fused_points"]) == 2 and min(metrics["fused_points"]) > 20_000
    assert metrics["faults"] == []
    heights = metrics["ground_truth_wrinkle_height_m"]
    fold = metrics["ground_truth_wrinkle_field_max_rad"]
    assert len(heights) == len(fold) == 2
    # One stroke over the planned path: 11.4 → 9.5 mm high, wrinkle field maximum 0.34 →
    # 0.21 rad on this garment (11.4 → 6.3 mm, 0.34 → 0.15 rad when the cameras sampled at
    # 2 Hz and perception saw the cloth 0.1 s earlier). One stroke's effect swings with a
    # few millimetres of path: the benchmark's first strokes lower the height by 0–26 %.
    assert heights[1] < 0.9 * heights[0], f"ground-truth wrinkle height {heights}"
    assert fold[1] < 0.75 * fold[0], f"ground-truth wrinkle field maximum {fold}"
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
    assert metrics["views_fused"] == 2 and len(metrics["fused_points"]) == 1
    assert metrics["iterations"] == 0 and metrics["complete"] is False
    assert (tmp_path / "replay.html").stat().st_size > 10_000
    assert (tmp_path / "iteration_0_wild.png").is_file()
    assert (tmp_path / "force_vs_time.png").is_file()


def test_a_single_view_is_fused_and_planned_in_the_diagram():
    from pydrake.systems.analysis import Simulator

    scenario = load_scenario(
        filename=scenario_file("ironing"), scenario_name="single_view",
        scenario_text="{garments: [{kind: osawa_triangle, placement: board, wrinkles: 1}]}")
    task = mut.build_ironing(scenario)
    assert task.fusion.num_views == 1 and task.fusion.view_names == [mut.CAMERA]
    lo, hi = task.fusion.params.bounds_W  # the board's top (1.22 × 0.38 m at z 0.9), grown
    np.testing.assert_allclose([lo[2], hi[2]], [0.85, 1.05], atol=1e-6)
    np.testing.assert_allclose(np.subtract(hi, lo)[:2], [0.58, 1.42], atol=1e-6)
    simulator = Simulator(task.diagram)
    simulator.AdvanceTo(0.05)  # one camera frame
    root = simulator.get_context()
    cloud = task.fusion.GetOutputPort("point_cloud").Eval(task.fusion.GetMyContextFromRoot(root))
    xyz = cloud.xyzs().T
    assert cloud.size() > 20_000 and cloud.has_rgbs()
    assert np.all(xyz >= np.array(lo) - 1e-6) and np.all(xyz <= np.array(hi) + 1e-6)
    plan = task.planner.GetOutputPort("plan").Eval(task.planner.GetMyContextFromRoot(root))
    assert plan.n_input_points == cloud.size()
    assert plan.n_garment_points > 2000, plan.reason


def test_the_fused_views_are_named_and_checked():
    scenario = load_scenario(filename=scenario_file("ironing"), scenario_name="wrinkled")
    assert mut.ironing_views(scenario) == ["overhead_camera", "overhead_camera_2"]
    one = mut.IroningTaskParams(cameras=("overhead_camera_2",))
    assert mut.ironing_views(scenario, one) == ["overhead_camera_2"]
    with pytest.raises(ValueError, match="no camera 'nope' to fuse"):
        mut.check_ironing_scenario(scenario, mut.IroningTaskParams(cameras=("nope",)))
    with pytest.raises(ValueError, match="tuple of camera names"):
        mut.IroningTaskParams(cameras="overhead_camera")
    for camera in scenario.cameras.values():
        camera.depth = False
    with pytest.raises(ValueError, match="needs a depth camera"):
        mut.check_ironing_scenario(scenario)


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

"""``laundry run contour-tracing``: a full trace of the rectangle in the two-arm station,
lost contour and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from diagrams.cli import main
from diagrams.contour_tracing import run_contour_tracing
from stations.scenario import load_scenario, scenario_file

KEYS = {"task", "seed", "sim_time_s", "wall_time_s", "real_time_factor", "shape", "varsigma_px",
        "side_lengths_m", "true_side_lengths_m", "corner_angles_deg", "gap_before_m",
        "gap_after_m", "E_H_before", "E_H_after", "corners_detected", "local_image_time_s"}


def test_full_trace_of_the_rectangle_finds_four_corners_and_a_closed_shape(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "contour-tracing", "--shape", "rectangle", "--varsigma", "200",
                 "--out", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) >= KEYS
    assert metrics["task"] == "contour-tracing" and metrics["shape"] == "rectangle"
    assert metrics["status"] == "done", metrics["reason"]
    assert metrics["corners_detected"] == 4
    assert metrics["regrasps"] == 3  # at P_2, P_3, P_4 (Osawa §4.2)
    assert len(metrics["side_lengths_m"]) == 4
    np.testing.assert_allclose(metrics["side_lengths_m"], metrics["true_side_lengths_m"],
                               atol=0.006)
    np.testing.assert_allclose(metrics["corner_angles_deg"], 90.0, atol=3.0)
    assert metrics["gap_after_m"] < 1e-6
    assert metrics["gap_before_m"] > 1e-6
    assert metrics["E_H_after"] < 0.05
    assert 0 < metrics["local_image_time_s"] < 0.05
    for name in ("replay.html", "traced_contour.png", "developed_shape.png"):
        assert (out / name).stat().st_size > 1000, name
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["shape"] == "rectangle"


def test_no_cloth_in_the_finger_camera_stops_with_the_reason():
    scenario = load_scenario(filename=scenario_file("contour_tracing"), scenario_name="default")
    speck = np.array([[0.0, 0.0], [0.002, 0.001], [0.001, -0.002]])  # 2 mm: no region
    _, status, *_ = run_contour_tracing(scenario, "rectangle", 200, outline_D=speck)
    assert status.mode == "stopped"
    assert "lost contour" in status.reason and "no cloth" in status.reason
    assert status.acquisition is None


@pytest.mark.parametrize("args, words", [
    (["--shape", "hexagon"], "--shape hexagon"),
    (["--varsigma", "7"], "--varsigma 7"),
    (["--episodes", "2"], "--episodes 2"),
])
def test_bad_input_exits_2_with_a_one_line_reason(tmp_path, capsys, args, words):
    assert main(["run", "contour-tracing", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and len(err.splitlines()) == 1


def test_the_hanging_hand_lifts_the_cloth_before_the_tracing_hand_gets_too_low():
    from systems.contour.dual_arm import TaskParams

    scenario = load_scenario(filename=scenario_file("contour_tracing"), scenario_name="default")
    task = TaskParams(hold_position_W=(0.30, -0.05, 0.82), floor_clearance_m=0.70, lift_m=0.05)
    _, status, *_ = run_contour_tracing(scenario, "rectangle", 200, task=task)
    assert status.lifts >= 1 and status.hold_W[2] == pytest.approx(0.82 + 0.05 * status.lifts)
    assert status.mode == "done", status.reason
    assert status.acquisition.corners_detected == 4

"""``laundry run unfolding``: bad options are refused up front with the option named."""

from diagrams.cli import main


def test_bad_options_exit_2_naming_the_option(capsys, tmp_path):
    for args, named in ((["--garment", "sock"], "--garment sock"),
                        (["--folds", "3"], "--folds 3"),
                        (["--garments", "2"], "--garments")):
        assert main(["run", "unfolding", *args, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and named in err, err


def test_an_episode_perceives_picks_places_and_measures_coverage(tmp_path):
    """A folded towel on the table: the first perception finds the fold, a pick and
    place follows, and it spreads the towel (coverage up); the §10 keys, the planner's
    pictures and the replay are written."""
    import json

    out = tmp_path / "unfold"
    assert main(["run", "unfolding", "--garment", "towel", "--folds", "1", "--seed", "3001",
                 "--scenario-text", "{simulation_duration: 13.0}", "--no-progress",
                 "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("garment", "folds", "stages", "coverage", "actions"):
        assert key in metrics, key
    assert metrics["garment"] == "towel" and metrics["folds"] == 1
    assert set(metrics["stages"]) == {"segmentation", "clustering", "pick_place"}
    episode = metrics["episodes"][0]
    assert episode["planner_stages"]["pick_place"], episode["steps"][0]["reason"]
    assert metrics["actions"] >= 1
    before, after = metrics["coverage"][:2]
    assert 0.35 < before < 0.65, "folded once near its middle"
    assert after > before + 0.03, metrics["coverage"]
    # The first action spread the towel, so its pinch held cloth; one count per action.
    assert len(episode["pinched_per_action"]) == metrics["actions"]
    assert episode["pinched_per_action"][0] > 0
    assert 0.3 < episode["flap_share"] < 0.7, "folded near its middle"
    for name in ("step1_segmentation.png", "step1_clusters.png", "step1_paths.png",
                 "replay.html"):
        assert (out / name).is_file(), name


def test_the_cloth_under_a_pick_is_the_topmost_triangle_over_it():
    """A flap (z = 1 cm) over the layer it was folded onto (z = 0), its particles offset
    from those beneath: at (0.45, 0.45) the nearest particle is one of the layer beneath,
    but a gripper coming down meets the flap."""
    import numpy as np

    from diagrams.unfolding import top_triangle

    g = np.array([[x, y] for y in (0.0, 0.5, 1.0) for x in (0.0, 0.5, 1.0)])
    lower = np.column_stack([g, np.zeros(9)])  # a 3 × 3 grid: a particle at its middle
    cells = [(r * 3 + c, r * 3 + c + 1, r * 3 + c + 4, r * 3 + c + 3)
             for r in range(2) for c in range(2)]
    square = np.array([[0.1, 0.1], [0.9, 0.1], [0.9, 0.9], [0.1, 0.9]])
    upper = np.column_stack([square, np.full(4, 0.01)])
    positions = np.vstack([lower, upper])
    triangles = np.array([t for a, b, c, d in cells for t in ((a, b, c), (a, c, d))]
                         + [[9, 10, 11], [9, 11, 12]])
    pick = np.array([0.45, 0.45])
    assert np.argmin(np.hypot(*(positions[:, :2] - pick).T)) == 4
    assert top_triangle(positions, triangles, pick) in (8, 9)
    assert top_triangle(positions, triangles, np.array([0.05, 0.5])) < 8
    assert top_triangle(positions, triangles, np.array([1.5, 0.5])) is None


def test_the_summary_counts_empty_grasps_over_all_actions():
    from diagrams.unfolding import summarize

    def record(pinched, coverage):
        return {"stages": {"segmentation": True, "clustering": True, "pick_place": True},
                "coverage": coverage, "unfolded": False, "actions": len(pinched),
                "planning_time_s": [1.0], "pinched_per_action": pinched}

    summary = summarize([record([0, 3, 0], [0.5, 0.5, 0.7, 0.7]), record([2], [0.6, 0.9]),
                         {**record([], [0.4]), "pinched_per_action": None}])
    assert summary["empty_grasp_rate"] == 0.5  # 2 of the 4 actions held nothing
    assert summary["coverage_after_1"] == 0.7  # (0.5 + 0.9) / 2

"""`laundry perceive`: perception methods on a user's capture, result.json and pictures."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import open3d as o3d
import pytest

from diagrams.cli import main

REAL = Path(__file__).resolve().parents[3] / "shared" / "data" / "real" / "textiles"


def _run(capsys, *argv) -> tuple[int, str]:
    status = main(["perceive", *map(str, argv)])
    return status, capsys.readouterr().err


@pytest.mark.parametrize("method", ["wild", "grasp"])
def test_perceive_on_a_real_kinect_cloud(method, tmp_path, capsys):
    capture = REAL / "towel01_1_fold.pcd"
    assert capture.is_file(), f"{capture} missing (shared/ must lie beside the checkout)"
    status, err = _run(capsys, method, capture, "--out", tmp_path)
    assert status == 0, err
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["method"] == method
    assert result["status"] in ("ok", "empty", "empty_input", "no_bin", "flat", "no_wrinkle")
    assert (result["status"] == "ok") != bool(result["reason"])
    if method == "wild":
        assert {"wrinkleness", "path_m", "path_px"} <= result.keys()
        assert len(result["path_m"]) == len(result["path_px"])
        for row, col in result["path_px"]:
            assert 0 <= row < 480 and 0 <= col < 640
        assert (tmp_path / "wild.png").is_file() and (tmp_path / "path.png").is_file()
    else:
        for grasp in result["grasps"]:
            R = np.array(grasp["rotation_matrix"])
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-6)
            assert np.isfinite(grasp["position_m"]).all()
        assert (tmp_path / "entropy.png").is_file()


@pytest.mark.parametrize("grasp_method", ["mgac", "wrinkledness"])
def test_perceive_grasp_image_methods_on_a_real_kinect_cloud(grasp_method, tmp_path, capsys):
    capture = REAL / "towel01_1_fold.pcd"
    status, err = _run(capsys, "grasp", capture, "--method", grasp_method, "--out", tmp_path)
    assert status == 0, err
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["grasp_method"] == grasp_method
    assert (result["status"] == "ok") != bool(result["reason"])
    for grasp in result["grasps"]:
        assert grasp["method"] == grasp_method
        z = np.array(grasp["rotation_matrix"])[:, 2]
        assert z @ [0, 0, -1.0] > 0.99  # approach straight down in the z-up world
        assert 0.0 < grasp["position_m"][2] < 1.2  # below the default camera, 1.2 m up
    assert (tmp_path / f"{grasp_method}.png").is_file()


def test_intrinsics_of_an_organized_cloud_are_recovered():
    from diagrams.perceive import fit_intrinsics
    from systems.camera import CameraIntrinsics
    from systems.grasp.cloud import depth_to_points

    k = CameraIntrinsics(64, 48, 52.0, 51.0, 31.5, 24.0)
    depth = np.full((48, 64), 1.5)
    depth[::7, ::5] = np.nan
    fit = fit_intrinsics(depth_to_points(depth, k), Path("x.pcd"))
    assert (fit.fx, fit.fy, fit.cx, fit.cy) == pytest.approx((52.0, 51.0, 31.5, 24.0), abs=1e-6)


def test_perceive_on_a_depth_png_of_a_flat_table_finds_nothing_to_iron(tmp_path, capsys):
    depth_mm = np.full((120, 160), 1000, dtype=np.uint16)  # a plane 1 m from the camera
    png = tmp_path / "flat.png"
    cv2.imwrite(str(png), depth_mm)
    status, err = _run(capsys, "wild", png, "--intrinsics", "140,140,79.5,59.5",
                       "--out", tmp_path / "out")
    assert status == 0, err
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["status"] == "empty" and result["reason"] and result["path_m"] == []


@pytest.mark.parametrize(("argv", "words"), [
    (["wild", "/nonexistent/cloud.pcd"], "no such file"),
    (["wild", "depth.png"], "--intrinsics"),
    (["grasp", "cloud.xyz"], "unsupported input"),
    (["wild", "cloud.pcd", "--method", "mgac"], "only 'perceive grasp'"),
    (["wild", "flat.png", "--intrinsics", "1,2,3"], "--intrinsics"),
])
def test_bad_input_exits_2_with_one_line(argv, words, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("depth.png", "flat.png"):
        cv2.imwrite(str(tmp_path / name), np.ones((4, 4), np.uint16))
    (tmp_path / "cloud.xyz").touch()
    status, err = _run(capsys, *argv)
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and words in err


def test_perceive_unfold_on_a_real_kinect_cloud(tmp_path, capsys):
    """towel01_1_fold: a navy towel, its corner folded over, on a white table."""
    from diagrams.perceive import DEFAULT_CAMERA_POSE, camera_pose
    from systems.grasp.cloud import read_organized_pcd

    capture = REAL / "towel01_1_fold.pcd"
    status, err = _run(capsys, "unfold", capture, "--out", tmp_path)
    assert status == 0, err
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["method"] == "unfold"
    assert result["status"] == "ok" and result["reason"] == ""
    assert result["stages"] == {"segmentation": True, "clustering": True, "pick_place": True}
    grid_C, rgb = read_organized_pcd(capture)
    X = camera_pose(list(DEFAULT_CAMERA_POSE)).GetAsMatrix4()
    # pick_px is [row, col] of the input grid: the cloud's point there is the pick point
    # (on the towel's upper layer, navy), seen from the camera.
    r, c = result["pick_px"]
    assert 0 <= r < 480 and 0 <= c < 640
    p_W = grid_C[r, c] @ X[:3, :3].T + X[:3, 3]
    assert np.linalg.norm(p_W - result["pick_m"]) < 0.02
    assert rgb[r, c].max() < 120
    # The place point is off the towel: on the white table, or beyond the image border.
    r, c = result["place_px"]
    if 0 <= r < 480 and 0 <= c < 640:
        assert rgb[r, c].min() > 150
    assert np.array(result["fold_edge_px"]).shape == (2, 2)
    assert np.array(result["fold_edge_m"]).shape == (2, 3)
    for name in ("segmentation", "clusters", "paths", "unfold"):
        picture = cv2.imread(str(tmp_path / f"{name}.png"))
        assert picture is not None and picture.ndim == 3, name
    assert cv2.imread(str(tmp_path / "unfold.png")).shape == (480, 640, 3)


def test_perceive_unfold_on_an_unorganized_cloud_and_on_a_bare_table(tmp_path, capsys):
    from diagrams.perceive import DEFAULT_CAMERA_POSE, camera_pose
    from tests.systems.unfolding import scenes

    scene = scenes.edge_flap()
    X = camera_pose(list(DEFAULT_CAMERA_POSE)).GetAsMatrix4()
    p_W = scene.grid_W.reshape(-1, 3)
    p_W = p_W[np.isfinite(p_W).all(axis=1)]
    ply = tmp_path / "flap.ply"
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector((p_W - X[:3, 3]) @ X[:3, :3]))
    assert o3d.io.write_point_cloud(str(ply), cloud)
    status, err = _run(capsys, "unfold", ply, "--out", tmp_path / "ply")
    assert status == 0, err
    result = json.loads((tmp_path / "ply" / "result.json").read_text())
    assert result["status"] == "ok"
    assert result["pick_px"] is None and result["place_px"] is None  # no image grid
    assert np.linalg.norm(np.array(result["pick_m"])[:2] - scene.flap[2]) < 0.01
    assert not (tmp_path / "ply" / "unfold.png").exists()
    assert (tmp_path / "ply" / "paths.png").is_file()

    png = tmp_path / "table.png"
    cv2.imwrite(str(png), np.full((120, 160), 1000, dtype=np.uint16))
    status, err = _run(capsys, "unfold", png, "--intrinsics", "140,140,79.5,59.5",
                       "--out", tmp_path / "table")
    assert status == 0, err
    result = json.loads((tmp_path / "table" / "result.json").read_text())
    assert result["status"] == "no garment" and result["reason"]
    assert result["pick_m"] is None and result["pick_px"] is None
    assert result["fold_edge_px"] is None

"""Cloud plumbing (back-projection, PCD reading, rasterizing) and the result types."""

from pathlib import Path

import numpy as np
import pytest

from systems.grasp import cloud as mut
from systems.grasp import types
from tests.systems.grasp import scenes

REAL = Path(__file__).resolve().parents[4] / "shared" / "data" / "real" / "textiles"


def test_depth_to_points():
    k = mut.CameraIntrinsics(4, 3, 2.0, 4.0, 1.5, 1.0)
    depth = np.full((3, 4), 2.0)
    depth[0, 0] = np.nan
    depth[0, 1] = 0.0
    depth[0, 2] = np.inf
    p = mut.depth_to_points(depth, k)
    assert np.isnan(p[0, :3]).all()
    assert np.allclose(p[2, 3], [(3 - 1.5) * 2 / 2, (2 - 1) * 2 / 4, 2.0])
    with pytest.raises(ValueError, match="depth"):
        mut.depth_to_points(np.zeros((4, 3)), k)
    with pytest.raises(ValueError, match="fx"):
        mut.CameraIntrinsics(4, 3, -1.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="width"):
        mut.CameraIntrinsics(0, 3, 1.0, 1.0, 0.0, 0.0)


def test_fov_intrinsics_match_the_scenario_camera():
    assert scenes.PICO.fx == pytest.approx(112 / np.tan(np.radians(31)))
    assert scenes.PICO.fy == pytest.approx(85.5 / np.tan(np.radians(22.5)))


def test_read_organized_pcd():
    path = REAL / "towel02_2_fold.pcd"
    assert path.exists(), f"{path} not present (shared/ must lie beside the checkout)"
    grid, rgb = mut.read_organized_pcd(path)
    assert grid.shape == (480, 640, 3) and rgb.shape == (480, 640, 3)
    z = grid[..., 2]
    assert 0.9 < np.nanmedian(z) < 1.2  # about 1 m, as the README says
    assert np.isnan(z).any()
    with pytest.raises(ValueError, match="path"):
        mut.read_organized_pcd(REAL / "missing.pcd")


def test_rasterize_keeps_the_highest_point_per_cell():
    up = np.array([0.0, 0.0, 1.0])
    pts = np.array([[0.001, 0.001, 0.0], [0.002, 0.002, 0.5], [0.012, 0.001, 0.1],
                    [np.nan, 0.0, 0.0]])
    grid = mut.rasterize_top_down(pts, up, 0.01)
    assert grid.shape == (1, 2, 3)
    heights = grid[..., :] @ up
    assert sorted(heights.ravel().tolist()) == [0.1, 0.5]
    with pytest.raises(ValueError, match="metres"):
        mut.rasterize_top_down(np.array([[0, 0, 0], [1e5, 1e5, 0]], float), up, 0.005)


def test_footprint_ignores_depth_noise():
    g = scenes.grid_from_heights(lambda x, y: 0 * x, half_x=0.1, half_y=0.1, spacing=0.004,
                                 distance_m=0.8, noise_m=0.01, seed=0)
    assert mut.pixel_footprint(g, np.array([0, 0, -1.0])) == pytest.approx(0.004, rel=1e-6)
    assert mut.downsample_stride(g, 0.012, np.array([0, 0, -1.0])) == 3


def test_transforms():
    assert np.array_equal(mut.as_transform(None), np.eye(4))
    with pytest.raises(ValueError, match="X_WC"):
        mut.as_transform(np.diag([1.0, 1.0, -1.0, 1.0]))  # a reflection
    X = scenes.X_WC(0.8)
    assert np.allclose(mut.up_in_frame(X), [0, 0, -1])
    with pytest.raises(ValueError, match="up"):
        mut.check_unit_vector([0, 0, np.nan], "up")


def test_candidate_validation_and_json():
    R = types.grasp_rotation(np.array([1.0, 1.0, 0.3]), np.array([0.0, 0.0, 1.0]))
    c = types.GraspCandidate([0.1, 0.2, 0.3], R, 0.5, "entropy")
    d = c.as_dict()
    assert set(d) == {"position_m", "rotation_matrix", "score", "method"}
    assert np.allclose(d["rotation_matrix"], R)
    assert np.allclose(R[:, 0], np.array([1, 1, 0]) / np.sqrt(2))
    with pytest.raises(ValueError, match="rotation"):
        types.GraspCandidate([0, 0, 0], np.eye(3) * 2, 0.5, "entropy")
    with pytest.raises(ValueError, match="finite"):
        types.GraspCandidate([0, np.nan, 0], np.eye(3), 0.5, "entropy")
    with pytest.raises(ValueError, match="method"):
        types.GraspCandidate([0, 0, 0], np.eye(3), 0.5, "guess")
    with pytest.raises(ValueError, match="parallel"):
        types.grasp_rotation(np.array([0.0, 0.0, 2.0]), np.array([0.0, 0.0, 1.0]))
    empty = types.GraspResult.empty("entropy", types.STATUS_FLAT, "flat")
    assert empty.as_dict() == {"grasps": [], "status": "flat", "reason": "flat"}
    with pytest.raises(ValueError, match="status"):
        types.GraspResult.empty("entropy", types.STATUS_OK, "")


def test_maps_upsampling():
    m = types.GraspMaps(np.arange(4, dtype=np.float32).reshape(2, 2), np.ones((2, 2), bool),
                        np.zeros((2, 2), bool), np.ones((2, 2), np.int16), stride=2)
    up = m.upsampled((5, 3))
    assert up.score.shape == (5, 3) and np.isnan(up.score[4]).all()
    assert up.score[1, 1] == 0 and up.score[2, 2] == 3


def test_method_chains_parse_and_refuse_bad_names():
    assert types.parse_method_chain("entropy") == ("entropy",)
    assert types.parse_method_chain("collar") == ("collar",)
    assert types.parse_method_chain("entropy+mgac") == ("entropy", "mgac")
    for bad in ("entropy+", "entropy+entropy", "entropy+collar", "random", "mgac+random"):
        with pytest.raises(ValueError, match="method"):
            types.parse_method_chain(bad)


def _candidate(method):
    return types.GraspCandidate(np.zeros(3), np.eye(3), 1.0, method)


def _chain(results):
    """first_grasps over fixed per-method results, recording which methods ran."""
    ran = []

    def select(method):
        ran.append(method)
        return results[method]

    return types.first_grasps(tuple(results), select), ran


def test_a_chain_falls_back_only_where_cloth_was_seen_without_a_grasp():
    no_wrinkle = types.GraspResult.empty("entropy", types.STATUS_NO_WRINKLE, "no curve",
                                         timings_s={"total": 0.5})
    flat = types.GraspResult.empty("entropy", types.STATUS_FLAT, "flat", timings_s={"total": 0.1})
    mgac_ok = types.GraspResult((_candidate("mgac"),), "mgac", timings_s={"total": 2.0})
    mgac_none = types.GraspResult.empty("mgac", types.STATUS_NO_CLUSTER, "no cluster",
                                        timings_s={"total": 2.0})
    entropy_ok = types.GraspResult((_candidate("entropy"),), "entropy")
    # Cloth without a wrinkle: MGAC's grasps, with both methods' times.
    result, ran = _chain({"entropy": no_wrinkle, "mgac": mgac_ok})
    assert ran == ["entropy", "mgac"] and result.best.method == "mgac"
    assert result.timings_s["total"] == pytest.approx(2.5) and "mgac/total" in result.timings_s
    # No cloth, or a grasp already: the chain stops there.
    for first in (flat, entropy_ok):
        result, ran = _chain({"entropy": first, "mgac": mgac_ok})
        assert ran == ["entropy"] and result is first
    # Both without a grasp: cloth was seen, so the result must not say "no cloth".
    result, ran = _chain({"entropy": no_wrinkle, "mgac": mgac_none})
    assert ran == ["entropy", "mgac"] and result.is_empty
    assert not result.saw_no_cloth and result.status == types.STATUS_NO_WRINKLE
    assert result.reason == "entropy: no curve; mgac: no cluster"

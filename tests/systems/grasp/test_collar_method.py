"""GraspSelector ``method="collar"`` (systems.grasp.collar_method): the collar detector's
grasp points as world-frame candidates, its empty results, and its model-file errors. The
detector is trained here on the procedural collar scenes of the detector's own tests."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.camera import CameraIntrinsics
from systems.collar import (
    CollarDetector,
    CollarParams,
    DetectionParams,
    FeatureParams,
    TrainingParams,
    save_model,
    train_collar_detector,
)
from systems.grasp import grasp_selector_system as mut
from systems.grasp.collar_method import select_grasps_collar
from systems.grasp.types import STATUS_EMPTY_INPUT, STATUS_NO_COLLAR, STATUS_OK
from tests.systems.collar.synthetic import HW, TABLE_M, make_set

H, W = HW
K = CameraIntrinsics(W, H, 200.0, 200.0, W / 2 - 0.5, H / 2 - 0.5)
X_WC = np.eye(4)
X_WC[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # looking straight down
X_WC[:3, 3] = [0.3, -0.1, TABLE_M + 0.75]  # the scenes' table 1 m below, on a 0.75 m table


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    params = CollarParams(
        features=FeatureParams(grid_step_px=6, patch_px=24, focal_px=200.0),
        training=TrainingParams(feature_set="both", sift_vocabulary_size=32,
                                gdh_vocabulary_size=16, n_window_shapes=4),
        detection=DetectionParams(peak_min_distance_px=18))
    model = train_collar_detector(make_set(1, 16), params, np.random.default_rng(0))
    return save_model(tmp_path_factory.mktemp("collar") / "model.npz", model)


def _selector(path, **kw):
    return mut.GraspSelector(CameraInfo(W, H, K.fx, K.fy, K.cx, K.cy), "collar",
                             collar_model_path=path, **kw)


def _evaluate(dut, rgb, depth, pose=X_WC):
    context = dut.CreateDefaultContext()
    colour = ImageRgba8U(W, H)
    colour.mutable_data[:, :, :3] = rgb
    colour.mutable_data[:, :, 3] = 255
    image = ImageDepth32F(W, H)
    image.mutable_data[:, :, 0] = depth
    dut.GetInputPort("rgb_image").FixValue(context, colour)
    dut.GetInputPort("depth_image").FixValue(context, image)
    dut.GetInputPort("X_WC").FixValue(context, RigidTransform(pose))
    return dut, context


def test_candidates_on_the_collar_in_the_world_frame(model_path):
    dut = _selector(model_path)
    held_out = make_set(2, 8)
    firsts = 0
    for rgb, depth, boxes in held_out:
        dut, context = _evaluate(dut, rgb, depth)
        result = dut.GetOutputPort("grasp_candidates").Eval(context)
        assert result.status == STATUS_OK and result.method == "collar"
        assert [c.score for c in result.candidates] == sorted(
            (c.score for c in result.candidates), reverse=True)
        r0, r1, c0, c1 = boxes[0]
        best = result.candidates[0]
        firsts += r0 <= best.pixel_rc[0] < r1 and c0 <= best.pixel_rc[1] < c1
        for c in result.candidates:
            r, col = c.pixel_rc
            z = depth[r, col]
            p_C = np.array([(col - K.cx) * z / K.fx, (r - K.cy) * z / K.fy, z])
            assert c.position_m == pytest.approx(X_WC[:3, :3] @ p_C + X_WC[:3, 3])
            assert c.rotation_matrix[:, 2] == pytest.approx([0, 0, -1])  # approach from above
            assert c.method == "collar"
        labels = dut.GetOutputPort("labels").Eval(context).data[:, :, 0]
        assert labels[best.pixel_rc] == 1  # inside the best window
    assert firsts >= 6, f"the first candidate lay on the collar in {firsts} of 8 scenes"


def test_pure_function_and_the_selector_agree(model_path):
    rgb, depth, _ = make_set(4, 1)[0]
    detector = CollarDetector.load(model_path)
    direct = select_grasps_collar(detector, rgb, depth.astype(np.float32), K, X_WC=X_WC)
    dut, context = _evaluate(_selector(model_path), rgb, depth)
    via = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert [c.as_dict() for c in direct.candidates] == [c.as_dict() for c in via.candidates]
    score = dut.GetOutputPort("entropy_map").Eval(context).data[:, :, 0]
    assert np.nanmax(score) <= 1.0 and np.isfinite(score).any()  # the probability map


def test_nothing_found_is_an_empty_result_with_a_reason(model_path):
    rgb, depth, _ = make_set(5, 1)[0]
    strict = _selector(model_path, params=DetectionParams(min_probability=1.0))
    dut, context = _evaluate(strict, rgb, depth)
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.is_empty and result.status == STATUS_NO_COLLAR and "no collar" in result.reason
    dut, context = _evaluate(_selector(model_path), rgb, np.full(depth.shape, np.nan))
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.is_empty and result.status == STATUS_EMPTY_INPUT and result.reason


def test_model_file_errors_name_the_file(model_path, tmp_path):
    with pytest.raises(ValueError, match="needs collar_model_path"):
        _selector(None)
    missing = tmp_path / "absent_model.npz"
    with pytest.raises(ValueError, match=r"absent_model\.npz: no such model file"):
        _selector(missing)
    broken = tmp_path / "broken_model.npz"
    broken.write_bytes(model_path.read_bytes()[:500])
    with pytest.raises(ValueError, match=r"broken_model\.npz"):
        _selector(broken)
    with pytest.raises(ValueError, match="focal length of 200 px"):
        mut.GraspSelector(CameraInfo(W, H, 400.0, 400.0, K.cx, K.cy), "collar",
                          collar_model_path=model_path)
    with pytest.raises(ValueError, match="DetectionParams"):
        _selector(model_path, params=TrainingParams())
    with pytest.raises(ValueError, match="collar_model_path is for method 'collar'"):
        mut.GraspSelector(CameraInfo(W, H, K.fx, K.fy, K.cx, K.cy), "entropy",
                          collar_model_path=model_path)


def _on_a_table(rgb, depth, border_px=12):
    """The scene with a ``border_px`` ring of bare white table around its cloth."""
    rgb, depth = rgb.copy(), depth.copy()
    ring = np.ones(depth.shape, bool)
    ring[border_px:-border_px, border_px:-border_px] = False
    rgb[ring] = (235, 235, 240)
    depth[ring] = TABLE_M
    return rgb, depth, ring


def test_a_model_trained_on_cloth_masks_gets_the_table_segmented_away(model_path, tmp_path):
    """Without a mask given, a model that needs one (``info["cloth_mask"]``) has the cloth
    segmented from the table (systems.collar.cloth_mask): no candidate on the bare table,
    and a bare table is "no collar" with the segmentation's reason."""
    from dataclasses import replace

    from systems.collar import load_model

    model = load_model(model_path)
    masked = save_model(tmp_path / "masked.npz",
                        replace(model, info={**model.info, "cloth_mask": True}))
    detector = CollarDetector.load(masked)
    found = 0
    for rgb, depth, _ in make_set(7, 4):
        rgb, depth, table = _on_a_table(rgb, depth)
        result = select_grasps_collar(detector, rgb, depth, K, X_WC=X_WC)
        assert result.timings_s["segmentation"] > 0
        for c in result.candidates:
            assert not table[c.pixel_rc], "a candidate on the bare table"
        found += result.status == STATUS_OK
    assert found >= 3
    rgb, depth, _ = make_set(7, 1)[0]
    bare = select_grasps_collar(detector, np.full_like(rgb, 235),
                                np.full(depth.shape, TABLE_M), K, X_WC=X_WC)
    assert bare.status == STATUS_NO_COLLAR and "no cloth on the table" in bare.reason

"""The whole detector (Ramisa §II-A–D) trained on procedurally drawn scenes with a known
collar, its model file, and its handling of bad or empty inputs."""

import json
import zipfile

import numpy as np
import pytest

from systems.camera import CameraIntrinsics
from systems.collar import (
    CollarDetector,
    CollarModelError,
    CollarParams,
    CollarSample,
    DetectionParams,
    FeatureParams,
    TrainingParams,
    jaccard,
    load_model,
    save_model,
    train_collar_detector,
)
from systems.collar.model import expected_arrays
from tests.systems.collar.synthetic import HW, make_scene, make_set

FEATURES = FeatureParams(grid_step_px=6, patch_px=24)  # small images: a finer grid


def _params(feature_set: str) -> CollarParams:
    return CollarParams(
        features=FEATURES,
        training=TrainingParams(feature_set=feature_set, sift_vocabulary_size=32,
                                gdh_vocabulary_size=16, n_window_shapes=4),
        detection=DetectionParams(peak_min_distance_px=18),
    )


@pytest.fixture(scope="module")
def model():
    return train_collar_detector(make_set(1, 24), _params("both"), np.random.default_rng(0))


@pytest.fixture(scope="module")
def held_out():
    return make_set(2, 10)


def _top1_jaccards(detector, scenes, **kw):
    out = []
    for rgb, depth, boxes in scenes:
        dets = detector.detect(rgb, depth, **kw)
        out.append(jaccard(dets[0].box, boxes[0]) if dets else 0.0)
    return np.array(out)


def test_finds_the_collar_in_held_out_images_and_refinement_does_not_hurt(model, held_out):
    det = CollarDetector(model)
    refined = _top1_jaccards(det, held_out)
    plain = _top1_jaccards(det, held_out, refine=False)
    assert (refined > 0.5).sum() >= 8, refined
    assert (refined > 0.5).sum() >= (plain > 0.5).sum()
    assert refined.mean() >= plain.mean()
    # a detector that ignores the image would not: the same boxes on other images miss
    shuffled = [(rgb, d, held_out[(k + 3) % len(held_out)][2])
                for k, (rgb, d, _) in enumerate(held_out)]
    assert (_top1_jaccards(det, shuffled) > 0.5).sum() <= 3


def test_detections_ranked_with_grasp_points_inside_their_boxes(model, held_out):
    rgb, depth, _ = held_out[0]
    K = CameraIntrinsics(HW[1], HW[0], 200.0, 200.0, HW[1] / 2 - 0.5, HW[0] / 2 - 0.5)
    X_WC = np.eye(4)
    X_WC[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # looking down
    X_WC[:3, 3] = [0.1, 0.2, 1.5]
    result = CollarDetector(model).detect_with_maps(rgb, depth, intrinsics=K, X_WC=X_WC)
    dets = result.detections
    assert 1 <= len(dets) <= model.params.detection.max_peaks
    assert [d.score for d in dets] == sorted((d.score for d in dets), reverse=True)
    for d in dets:
        r0, r1, c0, c1 = d.box
        r, c = d.grasp_px
        assert r0 <= r < r1 and c0 <= c < c1
        assert d.refined and 0.0 <= d.probability <= 1.0
        if d.grasp.p_C is not None:
            z = depth[r, c]
            assert d.grasp.p_C == pytest.approx([(c - K.cx) * z / K.fx, (r - K.cy) * z / K.fy, z])
            assert d.grasp_W == pytest.approx(X_WC[:3, :3] @ d.grasp.p_C + X_WC[:3, 3])
        json.dumps(d.as_dict())
    assert result.probability_map.shape == result.grid.shape
    assert result.probability_map_px().shape == HW
    assert set(result.timings_s) >= {"features_s", "windows_s", "refine_s", "grasp_s", "total_s"}


def test_save_load_round_trip_gives_identical_detections(model, held_out, tmp_path):
    path = save_model(tmp_path / "collar", model)
    assert path.name == "collar.npz"
    loaded = load_model(path)
    a, b = CollarDetector(model), CollarDetector.load(path)
    for rgb, depth, _ in held_out[:3]:
        da, db = a.detect(rgb, depth), b.detect(rgb, depth)
        assert [d.as_dict() for d in da] == [d.as_dict() for d in db]
    assert loaded.params == model.params and loaded.info == model.info
    with zipfile.ZipFile(path) as z:
        assert not any(name.endswith(".pkl") for name in z.namelist())


def _rewrite(src, dst, drop=(), meta_edit=None, array_edit=None):
    with np.load(src, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files if k not in drop}
    if meta_edit is not None:
        meta = json.loads(str(arrays["meta"][()]))
        meta_edit(meta)
        arrays["meta"] = np.array(json.dumps(meta))
    if array_edit is not None:
        array_edit(arrays)
    np.savez(dst, **arrays)
    return dst


def test_bad_model_files_refused_with_clear_errors(model, tmp_path):
    good = save_model(tmp_path / "good.npz", model)
    with pytest.raises(CollarModelError, match="no such model file"):
        load_model(tmp_path / "nothing.npz")
    with pytest.raises(CollarModelError, match="svm_dual_coef"):
        load_model(_rewrite(good, tmp_path / "a.npz", drop=("svm_dual_coef",)))
    with pytest.raises(CollarModelError, match="no 'meta'"):
        load_model(_rewrite(good, tmp_path / "b.npz", drop=("meta",)))

    def version(m):
        m["version"] = 99

    with pytest.raises(CollarModelError, match="version 99"):
        load_model(_rewrite(good, tmp_path / "c.npz", meta_edit=version))

    def unknown_param(m):
        m["params"]["features"]["grid_stepp_px"] = 8

    with pytest.raises(CollarModelError, match="grid_stepp_px"):
        load_model(_rewrite(good, tmp_path / "d.npz", meta_edit=unknown_param))

    def no_gamma(m):
        del m["svm"]["gamma"]

    with pytest.raises(CollarModelError, match="gamma"):
        load_model(_rewrite(good, tmp_path / "e.npz", meta_edit=no_gamma))

    def flip(arrays):
        arrays["logistic_coef"] = arrays["logistic_coef"] * 1.0001

    with pytest.raises(CollarModelError, match=r"logistic_coef.*checksum"):
        load_model(_rewrite(good, tmp_path / "f.npz", array_edit=flip))

    truncated = tmp_path / "g.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(CollarModelError, match="corrupted"):
        load_model(truncated)
    not_npz = tmp_path / "h.npz"
    not_npz.write_text("hello")
    with pytest.raises(CollarModelError, match=r"h\.npz"):
        load_model(not_npz)
    assert "svm_support_vectors" in expected_arrays("both")


def test_bad_inputs_name_the_argument(model):
    det = CollarDetector(model)
    rgb, depth, _ = make_scene(np.random.default_rng(5))
    with pytest.raises(ValueError, match="rgb is empty"):
        det.detect(np.zeros((0, 0, 3), np.uint8), np.zeros((0, 0)))
    with pytest.raises(ValueError, match="rgb must be uint8"):
        det.detect(rgb.astype(float), depth)
    with pytest.raises(ValueError, match=r"rgb must be an \(H, W, 3\)"):
        det.detect(rgb[..., 0], depth)
    with pytest.raises(ValueError, match="depth has shape"):
        det.detect(rgb, depth[:-1])
    with pytest.raises(ValueError, match="depth must be float metres"):
        det.detect(rgb, (np.nan_to_num(depth) * 1000).astype(np.uint16))
    with pytest.raises(ValueError, match="mask has shape"):
        det.detect(rgb, depth, mask=np.ones((3, 3), bool))
    with pytest.raises(ValueError, match="intrinsics"):
        det.detect(rgb, depth, intrinsics=CameraIntrinsics(10, 10, 1.0, 1.0, 5.0, 5.0))
    with pytest.raises(ValueError, match="X_WC"):
        det.detect(rgb, depth, X_WC=np.ones((4, 4)))
    with pytest.raises(ValueError, match=r"samples\[1\]\.boxes"):
        train_collar_detector([(rgb, depth, [(0, 10, 0, 10)]), (rgb, depth, [(5, 2, 0, 1)])],
                              _params("sift"))
    with pytest.raises(ValueError, match="samples is empty"):
        train_collar_detector([], _params("sift"))
    with pytest.raises(ValueError, match="no annotated collar"):
        train_collar_detector([CollarSample(rgb, depth, np.zeros((0, 4)))], _params("sift"))


def test_nothing_to_find_gives_an_empty_list(model):
    det = CollarDetector(model)
    rgb, depth, _ = make_scene(np.random.default_rng(6))
    # smaller than one patch: no grid point, no window
    assert det.detect(rgb[:20, :20], depth[:20, :20]) == []
    # a cloth mask that leaves nothing
    assert det.detect(rgb, depth, mask=np.zeros(depth.shape, bool)) == []


def test_nan_depth(model):
    rgb, depth, _ = make_scene(np.random.default_rng(7))
    no_depth = np.full(depth.shape, np.nan)
    K = CameraIntrinsics(HW[1], HW[0], 200.0, 200.0, 79.5, 59.5)
    # SIFT still sees the collar; the grasp point falls back to the box centre, and has no
    # 3-D position
    dets = CollarDetector(model).detect(rgb, no_depth, intrinsics=K, X_WC=np.eye(4))
    assert dets and all(d.grasp.p_W is None and np.isnan(d.grasp.wrinkledness) for d in dets)
    r0, r1, c0, c1 = dets[0].box
    assert dets[0].grasp_px == (round((r0 + r1 - 1) / 2), round((c0 + c1 - 1) / 2))
    # a depth-only model has nothing to go on
    gdh_model = train_collar_detector(make_set(3, 8), _params("gdh"), np.random.default_rng(1))
    assert CollarDetector(gdh_model).detect(rgb, no_depth) == []
    assert CollarDetector(gdh_model).detect(rgb, depth)  # but works with depth

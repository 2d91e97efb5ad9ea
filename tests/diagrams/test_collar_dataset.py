"""`laundry dataset collars` and `laundry train collars` (diagrams.collar_dataset), the
GraspSelector's "collar" method on a rendered polo, and `perceive collar` on a rendered pair.

One small dataset is rendered per module (two blue-polo images, one mixed pile) and reused.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from diagrams import collar_dataset as mut
from diagrams.cli import main
from diagrams.perceive_collar import perceive_collar
from systems.cloth.cloth_system import CLOTH_LABEL_BASE
from systems.cloth.mesh import Part
from systems.collar import CollarDetector, load_model
from systems.grasp import GraspSelector
from systems.grasp.types import STATUS_OK

SEED = 3


@pytest.fixture(scope="module")
def scenes():
    return mut.CollarScenes(SEED)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, scenes):
    root = tmp_path_factory.mktemp("collars")
    mut.generate_subset(scenes, root / "blue_polo", "blue_polo", 2, SEED)
    mut.generate_subset(scenes, root / "mixed", "mixed", 1, SEED)
    return root


def _annotations(root: Path, subset: str) -> dict:
    return json.loads((root / subset / "annotations.json").read_text())


def test_files_and_annotation_schema(dataset):
    for subset, n in (("blue_polo", 2), ("mixed", 1)):
        data = _annotations(dataset, subset)
        assert data["format"] == mut.FORMAT and data["version"] == mut.VERSION
        assert data["subset"] == subset and data["seed"] == SEED
        assert data["intrinsics"] == {"width": 640, "height": 480, "fx": 525.0, "fy": 525.0,
                                      "cx": 319.5, "cy": 239.5}
        assert "millimetres" in data["depth_format"]
        assert [r["index"] for r in data["images"]] == list(range(n))
        for r in data["images"]:
            rgb = cv2.imread(str(dataset / subset / r["rgb"]))
            depth = cv2.imread(str(dataset / subset / r["depth"]), cv2.IMREAD_ANYDEPTH)
            label = cv2.imread(str(dataset / subset / r["label"]), cv2.IMREAD_ANYDEPTH)
            assert rgb.shape == (480, 640, 3) and rgb.std() > 10
            assert depth.dtype == np.uint16 and label.dtype == np.uint16
            valid = depth[depth > 0]
            # the table top is 0.85–1.2 m below the camera, tilted at most 20°
            assert 700 < np.median(valid) < 1400, np.median(valid)
            X = np.array(r["X_WC"])
            assert X.shape == (4, 4) and np.allclose(X[:3, :3].T @ X[:3, :3], np.eye(3))
            assert X[:3, 2] @ [0, 0, -1] > np.cos(np.radians(21)), "looks down"
            assert r["collars"], "every image has a visible collar"
            kinds = {g["index"]: g["kind"] for g in r["garments"]}
            for c in r["collars"]:
                assert kinds[c["garment"]] == "polo"
                r0, r1, c0, c1 = c["box_px"]
                assert 0 <= r0 < r1 <= 480 and 0 <= c0 < c1 <= 640
                assert c["visible_px"] >= mut.MIN_VISIBLE_PX
    mixed = _annotations(dataset, "mixed")["images"][0]
    assert len(mixed["garments"]) >= 2 and mixed["garments"][0]["name"] == "polo"
    assert {g["render_label"] for g in mixed["garments"]} == {
        CLOTH_LABEL_BASE + k for k in range(len(mixed["garments"]))}


def test_boxes_lie_on_the_collar(dataset, scenes):
    """The boxes against the particles, an independent route: the polo's collar particles
    that the camera sees (projected with the intrinsics and X_WC, in front of the rendered
    depth) fall in the box, the body's mostly do not, and the box is on the polo's label."""
    data = _annotations(dataset, "blue_polo")
    k = mut.CameraIntrinsics(**data["intrinsics"])
    for r in data["images"]:
        plan = mut.plan_image("blue_polo", r["index"], SEED, scenes.table_top_W)
        image = scenes.render(plan, r["attempts"] - 1)  # the same drop, rendered again
        r0, r1, c0, c1 = r["collars"][0]["box_px"]
        X = np.array(r["X_WC"])
        p_C = (image.scene.state.positions - X[:3, 3]) @ X[:3, :3]
        u = np.rint(k.fx * p_C[:, 0] / p_C[:, 2] + k.cx).astype(int)
        v = np.rint(k.fy * p_C[:, 1] / p_C[:, 2] + k.cy).astype(int)
        on = (u >= 0) & (u < 640) & (v >= 0) & (v < 480)
        # seen: on the polo's pixels, at the rendered depth (the collar lies a layer gap,
        # ~8 mm, over the body: a particle under another layer is not seen)
        seen = np.zeros(len(u), bool)
        seen[on] = (np.abs(image.depth_ideal[v[on], u[on]] - p_C[on, 2]) < 0.005) & (
            image.label[v[on], u[on]] == CLOTH_LABEL_BASE)
        collar = image.scene.model.mesh.part == Part.COLLAR
        in_box = (v >= r0) & (v < r1) & (u >= c0) & (u < c1)
        near_box = (v >= r0 - 2) & (v < r1 + 2) & (u >= c0 - 2) & (u < c1 + 2)  # rounding
        # the dataset annotates a collar from MIN_VISIBLE_PX = 300 visible pixels: at the
        # camera's 0.85-1.2 m a collar particle's 21 mm cell covers 85-120 px, so about 3
        assert (seen & collar).sum() >= 3
        assert (near_box[seen & collar]).mean() > 0.95
        body = seen & ~collar
        assert in_box[body].mean() < 0.2
        label = cv2.imread(str(dataset / "blue_polo" / r["label"]), cv2.IMREAD_ANYDEPTH)
        assert (label[r0:r1, c0:c1] == CLOTH_LABEL_BASE).mean() > 0.4


def test_a_drop_not_clear_of_the_station_is_drawn_again(scenes, tmp_path, monkeypatch):
    real, calls = scenes.render, []

    def render(plan, attempt=0):
        calls.append(attempt)
        if attempt == 0:
            raise ValueError("drop_on_table: no layout clear of the colliders")
        return real(plan, attempt)

    monkeypatch.setattr(scenes, "render", render)
    r = mut.generate_subset(scenes, tmp_path / "retry", "blue_polo", 1, SEED)["images"][0]
    assert calls[:2] == [0, 1] and r["attempts"] >= 2
    plan = mut.plan_image("blue_polo", 0, SEED, scenes.table_top_W)
    assert r["drop_seed"] == plan.drop_seeds[r["attempts"] - 1]

    def never(plan, attempt=0):
        raise ValueError("drop_on_table: no layout clear of the colliders")

    monkeypatch.setattr(scenes, "render", never)
    with pytest.raises(ValueError, match="no drop in"):
        mut.generate_subset(scenes, tmp_path / "never", "blue_polo", 1, SEED)


def test_same_seed_same_images_other_seed_other_boxes(dataset, tmp_path, scenes):
    mut.generate_subset(scenes, tmp_path / "again", "blue_polo", 1, SEED)
    first = _annotations(dataset, "blue_polo")["images"][0]
    again = json.loads((tmp_path / "again" / "annotations.json").read_text())["images"][0]
    assert again["collars"] == first["collars"]
    assert again["X_WC"] == first["X_WC"]
    a = cv2.imread(str(dataset / "blue_polo" / first["depth"]), cv2.IMREAD_ANYDEPTH)
    b = cv2.imread(str(tmp_path / "again" / again["depth"]), cv2.IMREAD_ANYDEPTH)
    assert np.array_equal(a, b)
    other = mut.plan_image("blue_polo", 0, SEED + 1, scenes.table_top_W)
    plan = mut.plan_image("blue_polo", 0, SEED, scenes.table_top_W)
    assert other.drop_seeds != plan.drop_seeds and other.camera != plan.camera


def test_loader_and_bad_arguments(dataset, tmp_path):
    found = mut.load_collar_dataset(dataset)
    assert set(found) == {"blue_polo", "mixed"}
    im = found["blue_polo"][0]
    sample = im.sample(with_mask=True)
    assert sample.rgb.shape == (480, 640, 3) and sample.depth.dtype == np.float64
    assert np.nanmin(sample.depth) > 0.5
    assert sample.mask.any() and not sample.mask.all()
    assert len(mut.load_collar_dataset(dataset / "mixed")["mixed"]) == 1
    with pytest.raises(ValueError, match="no subset others"):
        mut.load_collar_dataset(dataset, ["others"])
    with pytest.raises(ValueError, match=str(tmp_path)):
        mut.load_collar_dataset(tmp_path)
    with pytest.raises(ValueError, match="--subset"):
        mut.generate_collars(tmp_path, 1, 0, "everything")
    with pytest.raises(ValueError, match="--images"):
        mut.generate_collars(tmp_path, 0, 0)


def test_train_cli_writes_a_model_and_rejects_bad_data(dataset, tmp_path, capsys):
    out = tmp_path / "model"
    status = main(["train", "collars", "--data", str(dataset), "--out", str(out),
                   "--sift-words", "16", "--gdh-words", "8", "--no-progress"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    summary = json.loads(captured.out.strip().splitlines()[-1])
    assert summary["subsets"] == ["blue_polo"] and summary["images"] == 2
    assert summary["positives"] == 2 and summary["words"] == {"sift": 16, "gdh": 8}
    model = load_model(summary["model"])
    assert model.feature_set == "both" and model.params.features.focal_px == 525.0
    assert model.vocabularies["sift"].shape == (16, 128)
    assert model.vocabularies["gdh"].shape == (8, 88)
    missing = tmp_path / "no_such_dataset"
    status = main(["train", "collars", "--data", str(missing), "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and str(missing) in err and len(err.strip().splitlines()) == 1
    status = main(["train", "collars", "--data", str(dataset), "--out", str(out),
                   "--feature-set", "colour"])
    assert status == 2 and "--feature-set" in capsys.readouterr().err


@pytest.fixture(scope="module")
def views(scenes):
    """One crumpled blue polo seen from six cameras and lights (five to train on, one
    held out)."""
    base = mut.plan_image("blue_polo", 7, SEED, scenes.table_top_W)
    out = []
    for k in range(6):
        other = mut.plan_image("blue_polo", 100 + k, SEED, scenes.table_top_W)
        plan = replace(base, camera={**other.camera, "target_W": base.camera["target_W"]},
                       lights=other.lights, index=100 + k)
        image = scenes.render(plan)
        collars = mut.annotate(image)
        assert collars, f"view {k}: no visible collar"
        out.append((image, collars[0]["box_px"]))
    return out


@pytest.fixture(scope="module")
def view_model(views, tmp_path_factory):
    from systems.collar import (
        CollarParams,
        FeatureParams,
        TrainingParams,
        save_model,
        train_collar_detector,
    )

    params = CollarParams(features=FeatureParams(focal_px=525.0),
                          training=TrainingParams(feature_set="sift", sift_vocabulary_size=48))
    samples = [(im.rgb, im.depth.astype(np.float64), [box]) for im, box in views[:5]]
    model = train_collar_detector(samples, params, np.random.default_rng(0))
    return save_model(tmp_path_factory.mktemp("model") / "collar.npz", model)


@pytest.fixture(scope="module")
def masked_model(view_model, tmp_path_factory):
    """``view_model`` marked as trained on cloth masks, as the station's is (`laundry train
    collars --cloth-mask`): the selector and `perceive collar` then segment the cloth."""
    from systems.collar import save_model

    model = load_model(view_model)
    return save_model(tmp_path_factory.mktemp("masked") / "masked.npz",
                      replace(model, info={**model.info, "cloth_mask": True}))


def test_selector_collar_method_on_a_rendered_polo(views, masked_model):
    """The selector's collar method is the detector's answer in the world frame: the same
    grasp pixels in the same order, each back-projected through X_WC onto the rendered
    cloth. The model is marked as trained on cloth masks, as the station's is (`laundry
    train collars --cloth-mask`), so the selector segments the cloth and the detector's
    windows and grasp points lie on it; without a mask a window's most wrinkled pixel can
    be the table's edge or the arm's base (seen on a nearly flat drop). (Whether the
    detector finds the collar is the benchmark's figure; on synthetic scenes,
    `tests/systems/collar/test_detector.py`.)"""
    from systems.collar.cloth_mask import segment_cloth

    image, _ = views[5]  # held out
    k = image.intrinsics
    dut = GraspSelector(CameraInfo(k.width, k.height, k.fx, k.fy, k.cx, k.cy), "collar",
                        collar_model_path=masked_model)
    context = dut.CreateDefaultContext()
    colour = ImageRgba8U(k.width, k.height)
    colour.mutable_data[:, :, :3] = image.rgb
    colour.mutable_data[:, :, 3] = 255
    depth = ImageDepth32F(k.width, k.height)
    depth.mutable_data[:, :, 0] = image.depth
    X_WC = RigidTransform(image.X_WC)
    dut.GetInputPort("rgb_image").FixValue(context, colour)
    dut.GetInputPort("depth_image").FixValue(context, depth)
    dut.GetInputPort("X_WC").FixValue(context, X_WC)
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.status == STATUS_OK and result.method == "collar"
    scores = [c.score for c in result.candidates]
    assert scores == sorted(scores, reverse=True)
    cloth_mask = segment_cloth(image.rgb, image.depth, k, image.X_WC).mask
    detections = CollarDetector(load_model(masked_model)).detect(
        image.rgb, image.depth.astype(np.float64), mask=cloth_mask)
    assert [c.pixel_rc for c in result.candidates] == [d.grasp_px for d in detections]
    cloth = image.scene.state.positions
    for c in result.candidates:
        # world point = the grasp pixel's depth back-projected and moved by X_WC
        p_C = image.X_WC[:3, :3].T @ (c.position_m - image.X_WC[:3, 3])
        assert k.fx * p_C[0] / p_C[2] + k.cx == pytest.approx(c.pixel_rc[1], abs=0.6)
        assert k.fy * p_C[1] / p_C[2] + k.cy == pytest.approx(c.pixel_rc[0], abs=0.6)
        assert c.rotation_matrix[:, 2] @ [0, 0, -1] == pytest.approx(1.0)
        assert np.linalg.norm(cloth - c.position_m, axis=1).min() < 0.015, "on the cloth"
    prob = dut.GetOutputPort("entropy_map").Eval(context).data[:, :, 0]
    assert np.nanmax(prob) <= 1.0 and np.isfinite(prob).mean() > 0.5


def test_perceive_collar_writes_result_json(views, view_model, tmp_path):
    image, _ = views[5]
    rgb_path, depth_path = tmp_path / "rgb.png", tmp_path / "depth.png"
    cv2.imwrite(str(rgb_path), cv2.cvtColor(cv2.resize(image.rgb, (1280, 960)),
                                            cv2.COLOR_RGB2BGR))  # another size than depth
    mm = np.where(np.isfinite(image.depth), np.round(image.depth * 1000), 0).astype(np.uint16)
    cv2.imwrite(str(depth_path), mm)
    k = image.intrinsics
    X = RigidTransform(image.X_WC)
    rpy = np.degrees(X.rotation().ToRollPitchYaw().vector())
    pose = ",".join(f"{v:.9f}" for v in [*X.translation(), *rpy])
    out = tmp_path / "out"
    record = perceive_collar(view_model, rgb_path, depth_path, out,
                             intrinsics_text=f"{k.fx},{k.fy},{k.cx},{k.cy}",
                             camera_pose_text=pose)
    saved = json.loads((out / "result.json").read_text())
    assert saved == json.loads(json.dumps(record))
    from diagrams.cli import main

    cli_out = tmp_path / "cli"  # the same through `laundry perceive collar`
    assert main(["perceive", "collar", str(rgb_path), str(depth_path), "--model",
                 str(view_model), "--intrinsics", f"{k.fx},{k.fy},{k.cx},{k.cy}",
                 f"--camera-pose={pose}", "--out", str(cli_out)]) == 0
    assert json.loads((cli_out / "result.json").read_text())["grasps"] == saved["grasps"]
    assert main(["perceive", "collar", str(rgb_path), "--model", str(view_model),
                 "--intrinsics", "525,525,319.5,239.5", "--out", str(cli_out)]) == 2
    assert saved["method"] == "collar" and saved["status"] == "ok"
    assert saved["color_to_depth"]["sx"] == pytest.approx(0.5)
    assert saved["box_px"] == saved["grasps"][0]["box_px"]
    assert saved["score"] == saved["grasps"][0]["score"]
    for g in saved["grasps"]:
        r, c = g["grasp_px"]
        b = g["box_px"]
        assert b[0] <= r < b[1] and b[2] <= c < b[3]
        assert {"position_m", "rotation_matrix", "score", "method"} <= g.keys()
    assert (out / "probability.png").is_file() and (out / "detections.png").is_file()
    with pytest.raises(ValueError, match=r"no_model\.npz"):
        perceive_collar(tmp_path / "no_model.npz", rgb_path, depth_path, out,
                        intrinsics_text="525,525,319.5,239.5")
    with pytest.raises(ValueError, match="--intrinsics"):
        perceive_collar(view_model, rgb_path, depth_path, out, intrinsics_text="525,525")


def test_perceive_collar_segments_the_cloth_for_a_mask_model(views, masked_model, tmp_path):
    """A model trained on cloth masks gets the cloth segmented from the table (no --mask):
    every grasp lies on the segmented cloth, and a bare table gives no_collar with the
    segmentation's reason in the notes."""
    from systems.collar.cloth_mask import segment_cloth

    image, _ = views[5]
    k = image.intrinsics
    X = RigidTransform(image.X_WC)
    rpy = np.degrees(X.rotation().ToRollPitchYaw().vector())
    pose = ",".join(f"{v:.9f}" for v in [*X.translation(), *rpy])
    mm = np.where(np.isfinite(image.depth), np.round(image.depth * 1000), 0).astype(np.uint16)
    rgb_path, depth_path = tmp_path / "rgb.png", tmp_path / "depth.png"
    cv2.imwrite(str(rgb_path), cv2.cvtColor(image.rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(depth_path), mm)
    intrinsics = f"{k.fx},{k.fy},{k.cx},{k.cy}"
    record = perceive_collar(masked_model, rgb_path, depth_path, tmp_path / "out",
                             intrinsics_text=intrinsics, camera_pose_text=pose)
    cloth = segment_cloth(image.rgb, mm / 1000.0, k, image.X_WC).mask
    assert record["grasps"], record["reason"]
    for g in record["grasps"]:
        assert cloth[tuple(g["grasp_px"])]
    cv2.imwrite(str(rgb_path), np.full_like(image.rgb, 200)[..., ::-1])
    cv2.imwrite(str(depth_path), np.full_like(mm, round(1000 * np.nanmedian(image.depth))))
    bare = perceive_collar(masked_model, rgb_path, depth_path, tmp_path / "bare",
                           intrinsics_text=intrinsics, camera_pose_text=pose)
    assert bare["status"] == "no_collar"
    assert any(n.startswith("cloth segmentation: no") for n in bare["notes"])

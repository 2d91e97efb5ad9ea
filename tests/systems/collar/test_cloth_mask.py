"""The cloth mask the collar detector assumes (systems.collar.cloth_mask), on constructed
RGB-D images of a table seen from above: a raised pile, a flat patch of another colour lying
in the table's plane, the floor around the table, and an object floating above it."""

import numpy as np
import pytest

from systems.camera import CameraIntrinsics
from systems.collar.cloth_mask import ClothMaskParams, color_distance, lab_image, segment_cloth

H, W = 240, 320
K = CameraIntrinsics(W, H, 300.0, 300.0, W / 2 - 0.5, H / 2 - 0.5)
CAMERA_HEIGHT_M = 1.0  # above the table top
X_WC = np.eye(4)
X_WC[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # looking straight down
X_WC[:3, 3] = [0.5, 0.0, 0.75 + CAMERA_HEIGHT_M]
TABLE_RGB = (140, 100, 60)


def _scene(seed: int = 0, cloth: bool = True):
    """(rgb, depth, truth mask, named regions) of the constructed scene."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:H, 0:W]
    table = (yy >= 20) & (yy < 220) & (xx >= 20) & (xx < 300)
    rgb = np.where(table[..., None], TABLE_RGB, (120, 120, 125)).astype(float)
    height = np.where(table, 0.0, -0.75)  # the floor 0.75 m below the table top
    pile = ((yy - 110) / 45.0) ** 2 + ((xx - 130) / 60.0) ** 2 <= 1
    patch = (yy >= 150) & (yy < 200) & (xx >= 220) & (xx < 280)
    floating = (yy >= 40) & (yy < 70) & (xx >= 230) & (xx < 290)
    hole = (yy >= 100) & (yy < 112) & (xx >= 120) & (xx < 132)
    if cloth:
        r2 = ((yy - 110) / 45.0) ** 2 + ((xx - 130) / 60.0) ** 2
        height = np.where(pile, 0.002 + 0.06 * np.clip(1 - r2, 0, 1), height)
        rgb[pile] = (30, 50, 150)
        height = np.where(patch, 0.001, height)  # flat: only its colour tells it apart
        rgb[patch] = (235, 235, 230)
    height = np.where(floating, 0.15, height)  # the arm's hand 15 cm above the table
    rgb[floating] = (230, 110, 20)
    rgb = np.clip(rgb * rng.uniform(0.9, 1.1, (H, W, 1)) + rng.normal(0, 3, rgb.shape), 0, 255)
    depth = CAMERA_HEIGHT_M - height + rng.normal(0, 0.0015, (H, W))
    if cloth:
        depth[hole] = np.nan  # no return inside the pile
    truth = (pile | patch) if cloth else np.zeros((H, W), bool)
    return rgb.astype(np.uint8), depth, truth, {"floor": ~table, "floating": floating,
                                                "hole": hole, "patch": patch}


def test_the_pile_and_a_flat_patch_of_another_colour_are_cloth_the_rest_is_not():
    rgb, depth, truth, regions = _scene()
    result = segment_cloth(rgb, depth, K, X_WC)
    assert result.reason == ""
    iou = (result.mask & truth).sum() / (result.mask | truth).sum()
    assert iou > 0.95
    assert not result.mask[regions["floor"]].any()
    assert result.mask[regions["floating"]].mean() < 0.01, "it does not touch the table"
    assert result.mask[regions["hole"]].all(), "no depth inside the pile: still cloth"
    assert result.mask[regions["patch"]].mean() > 0.95
    assert color_distance(result.table_lab, lab_image(np.uint8([[TABLE_RGB]]))[0, 0],
                          1.0) < 5


def test_the_flat_patch_is_found_by_colour_not_by_height():
    rgb, depth, _, regions = _scene()
    rgb[regions["patch"]] = TABLE_RGB  # the same patch, in the table's colour
    result = segment_cloth(rgb, depth, K, X_WC)
    assert result.mask[regions["patch"]].mean() < 0.05


def test_a_bare_table_has_no_cloth_and_says_so():
    rgb, depth, _, _ = _scene(cloth=False)
    result = segment_cloth(rgb, depth, K, X_WC)
    assert result.empty and result.reason.startswith("no cloth on the table")


def test_no_depth_and_no_table_are_named():
    rgb, depth, _, _ = _scene()
    assert segment_cloth(rgb, np.full((H, W), np.nan), K, X_WC).reason == "no valid depth"
    side = X_WC.copy()
    side[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # looking sideways: the plane is a wall
    assert segment_cloth(rgb, depth, K, side).reason.startswith("no table")
    narrow = segment_cloth(rgb, depth, K, X_WC, ClothMaskParams(edge_margin_m=5.0))
    assert narrow.empty and "inside the table's edge" in narrow.reason


def test_malformed_inputs_are_named():
    rgb, depth, _, _ = _scene()
    with pytest.raises(ValueError, match="depth"):
        segment_cloth(rgb, depth[:100], K, X_WC)
    with pytest.raises(ValueError, match="rgb"):
        segment_cloth(rgb[..., 0], depth, K, X_WC)
    with pytest.raises(ValueError, match="intrinsics"):
        segment_cloth(rgb, depth, CameraIntrinsics(W // 2, H // 2, 150.0, 150.0, 80, 60),
                      X_WC)
    with pytest.raises(ValueError, match="color_threshold"):
        ClothMaskParams(color_threshold=0.0)


def test_a_spread_garment_covering_most_of_the_table_is_cloth_not_table():
    """The table's colour comes from its border: a flat garment over most of the table
    would otherwise be taken for the table (and the table for cloth)."""
    rgb, depth, _, _ = _scene(cloth=False)
    yy, xx = np.mgrid[0:H, 0:W]
    spread = (yy >= 45) & (yy < 200) & (xx >= 45) & (xx < 280)  # 65 % of the table
    rgb[spread] = (30, 50, 150)
    depth[spread] = CAMERA_HEIGHT_M - 0.001
    result = segment_cloth(rgb, depth, K, X_WC)
    iou = (result.mask & spread).sum() / (result.mask | spread).sum()
    assert iou > 0.95

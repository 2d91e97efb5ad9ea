"""The unfolding planner on the real Kinect-class captures (../shared/data/real/textiles,
see its README): folded towels and a blanket on a white table, seen from about 1 m.

The captures carry no labels, so the garment's outline, its upper layer (the flap on top)
and, for the towels, the fold line were marked by hand on the clouds' own pixel grid
(``LABELS``, [col, row] vertices, read off the colour and height images; the blanket's
flap includes its hem, the rolled band along its lower-left edge); the planner never sees
them. The pick point must lie on the upper layer, the place point off the garment
outline, and the towels' fold edge on their fold line.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from systems.camera import CameraIntrinsics
from systems.grasp.cloud import depth_to_points, read_organized_pcd
from systems.unfolding import OK, plan_unfold
from systems.unfolding.image_points import to_image_px
from systems.unfolding.planner import STATUSES

DATA = Path(__file__).resolve().parents[4] / "shared" / "data" / "real" / "textiles"
PCDS = sorted(DATA.glob("*.pcd"))
# The capturing code's intrinsics (the README); the clouds are in the camera frame.
K = CameraIntrinsics(640, 480, 525.0, 525.0, 319.5, 239.5)
# World frame: the camera 1.2 m above the origin looking straight down, z up.
X_WC = np.diag([1.0, -1.0, -1.0, 1.0])
X_WC[2, 3] = 1.2

LABELS = {
    "towel01_1_fold": {"outline": [(15, 125), (315, 80), (585, 255), (588, 345), (25, 405)],
                       "upper": [(320, 85), (575, 250), (372, 285)],
                       "fold": [(320, 85), (575, 250)]},
    "towel02_2_fold": {"outline": [(208, 70), (560, 40), (570, 160), (405, 410), (195, 420)],
                       "upper": [(352, 235), (570, 162), (405, 410)],
                       "fold": [(570, 162), (405, 410)]},
    "blanket01_3_fold": {"outline": [(65, 78), (405, 30), (550, 230), (450, 300), (390, 395),
                                     (70, 435)],
                         "upper": [(300, 222), (398, 32), (552, 230), (440, 297)],
                         "fold": None},
}


def test_the_real_captures_are_there():
    assert {p.stem for p in PCDS} >= set(LABELS), f"real captures missing in {DATA}"


def _load(path: Path) -> tuple[np.ndarray, np.ndarray]:
    grid_C, rgb = read_organized_pcd(path)
    assert grid_C.shape == (480, 640, 3) and rgb is not None
    return grid_C @ X_WC[:3, :3].T + X_WC[:3, 3], rgb


@pytest.fixture(scope="module")
def plans() -> dict:
    """One plan per capture (the colour-assisted default), computed once."""
    return {p.stem: plan_unfold(grid, colors=rgb) for p in PCDS if p.stem in LABELS
            for grid, rgb in [_load(p)]}


def _px(p_W: np.ndarray) -> np.ndarray:
    """[col, row] in the capture's own grid."""
    return to_image_px(np.atleast_2d(p_W), X_WC, K)[:, ::-1]


def _signed_distance(polygon, point) -> float:
    """> 0 inside the polygon, < 0 outside [px]."""
    return cv2.pointPolygonTest(np.array(polygon, np.float32)[:, None, :],
                                tuple(map(float, point)), True)


@pytest.mark.parametrize("name", sorted(LABELS))
def test_pick_on_the_upper_layer_and_place_off_the_garment(plans, name):
    plan = plans[name]
    label = LABELS[name]
    assert plan.status == OK, plan.reason
    assert all(plan.stages.values())
    assert plan.method == "color k-means"
    pick, place = _px(plan.pick_W)[0], _px(plan.place_W)[0]
    # On the upper layer: inside the hand-marked flap (1 cm ≈ 5 px of slack for the marks).
    assert _signed_distance(label["upper"], pick) > -5, (name, pick)
    # Off the garment: outside the hand-marked outline by 1 cm at least (or out of view).
    assert _signed_distance(label["outline"], place) < -5, (name, place)
    # The pick lies on the far side of the flap from the fold edge, and the move is about
    # as long as the flap is deep: at least a third of the flap's longest side.
    flap = np.array(label["upper"], float)
    longest = max(np.linalg.norm(flap[i] - flap[i - 1]) for i in range(len(flap)))
    assert np.linalg.norm(place - pick) > longest / 3
    # The upper layer is higher than the rest of the garment by more than a layer: the 7 mm
    # these captures were tuned with, and the threshold adapted to the frame's noise.
    assert plan.info["rise_m"] > 0.007
    assert plan.info["rise_m"] > plan.info["layer_threshold_m"]


@pytest.mark.parametrize("name", ["towel01_1_fold", "towel02_2_fold"])
def test_fold_edge_is_the_towels_fold_line(plans, name):
    plan = plans[name]
    a, b = (np.array(v, float) for v in LABELS[name]["fold"])
    ends = _px(plan.fold_edge_W)
    u = (b - a) / np.linalg.norm(b - a)
    off_line = np.abs((ends - a) @ np.array([-u[1], u[0]]))
    assert off_line.max() < 12, off_line  # ≈ 2.5 cm: the marks and the frayed edges
    assert np.linalg.norm(ends[1] - ends[0]) > 0.7 * np.linalg.norm(b - a)


def test_pictures_of_the_real_captures_are_drawn(plans):
    for plan in plans.values():
        for image in (plan.segmentation_image, plan.clusters_image, plan.paths_image):
            assert image.dtype == np.uint8 and image.ndim == 3 and min(image.shape[:2]) > 200


def test_depth_only_segmentation_works_on_the_thick_blanket():
    """The paper's depth-only segmentation (§3.1): a blanket's layers stand well clear of
    the table's depth noise, unlike a towel's single layer (see ``garment_points``)."""
    grid_W, _ = _load(DATA / "blanket01_3_fold.pcd")
    plan = plan_unfold(grid_W)
    assert plan.status == OK and plan.method == "geometry"
    label = LABELS["blanket01_3_fold"]
    assert _signed_distance(label["upper"], _px(plan.pick_W)[0]) > -5
    assert _signed_distance(label["outline"], _px(plan.place_W)[0]) < -5


def test_depth_only_polo_capture_gives_a_defined_plan():
    """polo01_1_fold.mat: 640 lines × 480 depths in mm (transpose to 480 × 640), 0 invalid;
    no colour, so the segmentation is the paper's geometric one."""
    depth = np.loadtxt(DATA / "polo01_1_fold.mat").T / 1000.0
    grid_W = depth_to_points(depth, K) @ X_WC[:3, :3].T + X_WC[:3, 3]
    plan = plan_unfold(grid_W)
    assert plan.status in STATUSES and plan.method == "geometry"
    assert plan.segmentation and plan.clustering
    if plan.is_ok:
        pick = np.rint(_px(plan.pick_W)[0]).astype(int)
        assert np.isfinite(depth[pick[1], pick[0]]) and depth[pick[1], pick[0]] > 0

"""The MGAC method on synthetic images of coloured garments in a basket-coloured ROI."""

import math

import numpy as np
import pytest
from skimage.color import rgb2lab

from systems.grasp import mgac as mut
from systems.grasp.types import STATUS_EMPTY_INPUT, STATUS_NO_CLUSTER, STATUS_OK
from tests.systems.grasp import scenes

K = scenes.PICO
H, W = K.height, K.width
FLOOR_DEPTH = 0.788  # the basket floor seen from the bin camera [m]
BASKET_RGB = (40, 80, 200)  # blue plastic
X_WC = scenes.X_WC(0.8)


def basket_image(blobs, seed=0):
    """RGB (uint8) and depth of ellipses (centre rc, semi-axes, colour) on the basket floor,
    1.2 cm thick."""
    rng = np.random.default_rng(seed)
    rgb = np.empty((H, W, 3))
    rgb[:] = BASKET_RGB
    depth = np.full((H, W), FLOOR_DEPTH)
    v, u = np.mgrid[0:H, 0:W]
    masks = []
    for (r, c), (a, b), colour in blobs:
        m = ((v - r) / a) ** 2 + ((u - c) / b) ** 2 <= 1
        rgb[m] = colour
        depth[m] = FLOOR_DEPTH - 0.012
        masks.append(m)
    rgb = np.clip(rgb + rng.normal(0, 3, rgb.shape), 0, 255).astype(np.uint8)
    return rgb, depth, masks


def area_cm2(mask, depth):
    return float((mut.pixel_areas_m2(depth, K)[mask]).sum() * 1e4)


BLOBS = [((60, 60), (30, 40), (200, 40, 40)), ((115, 160), (35, 25), (40, 180, 40)),
         ((42, 182), (7, 8), (230, 220, 50))]  # the last one under 40 cm², on a seed


def test_sw_filter_formula():
    rgb = np.array([[[200, 40, 40], [40, 80, 200]], [[0, 0, 0], [255, 255, 255]]],
                   dtype=np.uint8)
    lab = rgb2lab(rgb / 255.0)
    expected = np.sqrt(4 * lab[..., 0] ** 2 + 1.5 * lab[..., 1] ** 2 + 1.5 * lab[..., 2] ** 2)
    assert np.allclose(mut.sw_filter(rgb), expected)
    assert np.allclose(mut.sw_filter(rgb, 1, 0, 0), lab[..., 0])  # P_L = 1, colour off


def test_one_candidate_per_garment_small_one_dropped():
    rgb, depth, masks = basket_image(BLOBS)
    assert area_cm2(masks[2], depth) < 40 < min(area_cm2(m, depth) for m in masks[:2])
    r = mut.select_grasps_mgac(rgb, depth, K, X_WC=X_WC)
    assert r.status == STATUS_OK
    assert len(r.candidates) == 2
    for m in masks[:2]:
        rows, cols = np.nonzero(m)
        centroid = np.array([rows.mean(), cols.mean()])
        hits = [c for c in r.candidates if np.linalg.norm(np.array(c.pixel_rc) - centroid) < 3]
        assert len(hits) == 1
        # 3-D point on the garment: back-projected at its depth, in the world.
        p = hits[0].position_m
        assert p[2] == pytest.approx(0.8 - (FLOOR_DEPTH - 0.012), abs=1e-6)
        assert np.allclose(hits[0].rotation_matrix[:, 2], [0, 0, -1])
    # The clusters reproduce the blobs.
    labels = r.maps.labels
    for m in masks[:2]:
        ids, counts = np.unique(labels[m], return_counts=True)
        k = ids[np.argmax(counts)]
        assert k > 0
        iou = np.count_nonzero((labels == k) & m) / np.count_nonzero((labels == k) | m)
        assert iou > 0.9


def test_scores_follow_the_weights():
    rgb, depth, _ = basket_image(BLOBS[:2])
    r = mut.select_grasps_mgac(rgb, depth, K)
    scores = [c.score for c in r.candidates]
    assert scores == sorted(scores, reverse=True)
    pts = np.array([c.pixel_rc for c in r.candidates], dtype=float)
    assert np.allclose(scores, mut.cluster_weights(pts, (H, W)), atol=0.01)  # rc rounded
    # Without X_WC the point stays in the camera frame.
    c = r.candidates[0]
    z = FLOOR_DEPTH - 0.012
    assert c.position_m[2] == pytest.approx(z)
    assert c.position_m[0] == pytest.approx((c.pixel_rc[1] - K.cx) * z / K.fx)


def test_weights_by_construction():
    shape = (100, 200)  # wide: the distance to the (long) top/bottom edges is scaled by 2
    pts = np.array([[49.5, 99.5], [10.0, 99.5], [49.5, 10.0]])
    w = mut.cluster_weights(pts, shape)
    assert np.argmax(w) == 0  # the centre wins
    half = 199 / 2
    d_h = np.array([49.5, 10.0, 49.5]) * 2.0 / half
    d_v = np.array([99.5, 99.5, 10.0]) / half
    w_rc = 1 / (np.array([0.0, 39.5, 89.5]) + 1)
    assert np.allclose(w, d_h + d_v + w_rc / w_rc.max())
    # The scaling makes the two edge distances comparable: a point 10 px from a long edge
    # scores like one 20 px from a short edge.
    a, b = mut.cluster_weights(np.array([[10.0, 99.5], [49.5, 20.0]]), shape)
    tall = mut.cluster_weights(np.array([[99.5, 10.0], [20.0, 49.5]]), (200, 100))
    assert np.allclose(tall, [a, b])  # the transposed basket weighs the same


def test_merge_rule_cases():
    img = np.zeros((50, 50))
    img[:, 25:] = 0.5
    big = np.zeros((50, 50), bool)
    big[5:45, 5:45] = True
    almost = big.copy()
    almost[5, 5:20] = False  # over-segmented twin: > η overlap both ways
    merged = mut.merge_clusters([big, almost], img, eta=0.95)
    assert len(merged) == 1 and np.array_equal(merged[0], big)
    # A small cluster inside a big one of the same median colour: part of it.
    same = np.zeros((50, 50), bool)
    same[10:20, 30:40] = True
    one = np.zeros((50, 50), bool)
    one[5:45, 26:49] = True
    assert len(mut.merge_clusters([same, one], img)) == 1
    # A small cluster of another colour inside a big one: two clusters, small and difference.
    other = np.zeros((50, 50), bool)
    other[10:20, 10:20] = True  # median 0 vs the big one's 0.5 (mostly right half)
    both = np.zeros((50, 50), bool)
    both[5:45, 5:49] = True
    out = mut.merge_clusters([other, both], img)
    assert len(out) == 2
    sizes = sorted(int(c.sum()) for c in out)
    assert sizes == sorted([int(other.sum()), int((both & ~other).sum())])
    # Partial overlap below η both ways: left alone.
    a = np.zeros((50, 50), bool)
    a[0:30, 0:30] = True
    b = np.zeros((50, 50), bool)
    b[20:50, 20:50] = True
    assert len(mut.merge_clusters([a, b], img)) == 2
    with pytest.raises(ValueError, match="eta"):
        mut.merge_clusters([a], img, eta=0.0)


def test_over_segmented_garment_is_merged_in_the_pipeline():
    rgb, depth, _ = basket_image(BLOBS[:1])
    params = mut.MgacParams(skip_covered_seeds=False)  # every seed on the garment runs
    found = mut.find_clusters(rgb, depth, K, params)
    assert len(found.clusters) == 1
    r = mut.select_grasps_mgac(rgb, depth, K, params=params)
    assert len(r.candidates) == 1


def test_empty_basket_nan_depth_and_small_garments():
    rgb, depth, _ = basket_image([])
    r = mut.select_grasps_mgac(rgb, depth, K)
    assert r.status == STATUS_NO_CLUSTER and r.is_empty
    rgb, depth, _ = basket_image(BLOBS)
    r = mut.select_grasps_mgac(rgb, np.full_like(depth, np.nan), K)
    assert r.status == STATUS_EMPTY_INPUT and "depth" in r.reason
    rgb, depth, _ = basket_image([BLOBS[2]])
    r = mut.select_grasps_mgac(rgb, depth, K)
    assert r.status == STATUS_NO_CLUSTER and "40 cm²" in r.reason
    # The same small garment counts when the area rule is relaxed.
    r = mut.select_grasps_mgac(rgb, depth, K, params=mut.MgacParams(min_area_m2=10e-4))
    assert len(r.candidates) == 1


def test_roi_offsets_pixels():
    rgb, depth, masks = basket_image(BLOBS[:2])
    r = mut.select_grasps_mgac(rgb, depth, K, roi=(10, 165, 20, 220))
    rows, cols = np.nonzero(masks[1])
    assert any(np.hypot(c.pixel_rc[0] - rows.mean(), c.pixel_rc[1] - cols.mean()) < 3
               for c in r.candidates)


def test_bad_inputs_name_the_argument():
    rgb, depth, _ = basket_image(BLOBS[:1])
    with pytest.raises(ValueError, match="rgb"):
        mut.select_grasps_mgac(rgb[..., 0], depth, K)
    with pytest.raises(ValueError, match="depth"):
        mut.select_grasps_mgac(rgb, depth[None], K)
    with pytest.raises(ValueError, match="same size"):
        mut.select_grasps_mgac(rgb[:-1], depth[:-1], K)
    with pytest.raises(ValueError, match="roi"):
        mut.select_grasps_mgac(rgb, depth, K, roi=(0, 500, 0, 10))
    with pytest.raises(ValueError, match="eta"):
        mut.MgacParams(eta=1.5)
    assert math.isfinite(mut.MgacParams().alpha)

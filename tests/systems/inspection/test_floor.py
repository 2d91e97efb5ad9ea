"""The floor inspection (paper §2.3) on constructed images with known answers."""

import cv2
import numpy as np
import pytest

from systems.inspection import floor as mut
from systems.inspection.types import STATUS_OK
from tests.systems.inspection.synthetic import K, _paste, look_at

X_WC = look_at(np.array([0.5, -1.0, 1.3]), [0.5, 0.0, 0.0])
CENTER = np.array([0.6, -0.2, 0.0])  # the fallen item's centre on the floor
S = 500.0  # floor texture px/m, ±0.8 m about (0.5, 0)


def floor_image(floor_rgb, item_rgb=None, radius=0.08):
    n = int(1.6 * S)
    tex = np.zeros((n + 1, n + 1, 3), np.uint8)
    tex[:] = floor_rgb
    if item_rgb is not None:  # texture col = (x − (0.5 − 0.8)) S, row = (0.8 − y) S
        c = (round((CENTER[0] - 0.5 + 0.8) * S), round((0.8 - CENTER[1]) * S))
        cv2.circle(tex, c, round(radius * S), item_rgb, -1, cv2.LINE_AA)
    img = np.full((K.height, K.width, 3), 60, np.uint8)
    _paste(img, tex, [(0, 0), (n, 0), (n, n), (0, n)],
           np.array([[-0.3, 0.8, 0], [1.3, 0.8, 0], [1.3, -0.8, 0], [-0.3, -0.8, 0]]), X_WC, K)
    return img


GREY = (178, 178, 178)
BEIGE = (178, 150, 110)  # hue ≈ 17 (OpenCV), value 178


@pytest.mark.parametrize("floor", [GREY, BEIGE])
def test_an_empty_floor_against_itself_has_nothing_fallen(floor):
    img = floor_image(floor)
    report = mut.inspect_floor(img, img, K, X_WC)
    assert report.status == STATUS_OK and not report.item_fallen
    assert report.grasp_W is None and report.images.difference.max() == 0


@pytest.mark.parametrize(("floor", "item", "channel"), [
    (GREY, (200, 30, 30), "both"),  # red on grey
    (GREY, (70, 70, 70), "value"),  # dark grey on light grey: no hue at all
    (BEIGE, (110, 150, 178), "hue"),  # same value, another hue
])
def test_a_fallen_item_is_found_on_hue_or_value(floor, item, channel):
    ref = floor_image(floor)
    img = floor_image(floor, item)
    report = mut.inspect_floor(img, ref, K, X_WC)
    assert report.item_fallen, report.reason
    assert np.linalg.norm(report.grasp_W - CENTER) < 0.02
    assert abs(report.item_area_m2 - np.pi * 0.08**2) < 0.25 * np.pi * 0.08**2
    dh, dv = report.images.hue_difference.max(), report.images.value_difference.max()
    if channel == "value":
        assert dh == 0 and dv > 50
    if channel == "hue":
            assert dv < 50 <= dh  # below the threshold: only the hue finds it


def test_the_larger_item_wins_and_tiny_changes_are_noise():
    ref = floor_image(GREY)
    img = floor_image(GREY, (30, 30, 200))
    cv2.circle(img, (100, 400), 4, (0, 0, 0), -1)  # a speck elsewhere
    report = mut.inspect_floor(img, ref, K, X_WC)
    assert np.linalg.norm(report.grasp_W - CENTER) < 0.02
    speck = ref.copy()
    cv2.circle(speck, (100, 400), 4, (0, 0, 0), -1)
    assert not mut.inspect_floor(speck, ref, K, X_WC).item_fallen


def test_a_ring_shaped_item_gets_a_grasp_point_on_it():
    component = np.zeros((100, 100), bool)
    cv2.circle(component.view(np.uint8), (50, 50), 30, 1, 6)
    (cr, cc), (gr, gc) = mut.grasp_pixel(component)
    assert abs(cr - 50) < 1 and abs(cc - 50) < 1
    assert component[gr, gc]


def test_hue_difference_is_circular():
    a = np.zeros((8, 8, 3), np.uint8)
    a[:] = (255, 0, 10)  # hue ≈ 179 (just below red's wrap)
    b = np.zeros((8, 8, 3), np.uint8)
    b[:] = (255, 10, 0)  # hue ≈ 1
    dh, _, _ = mut.hsv_difference(a, b)
    assert dh.max() < 15


def test_the_roi_excludes_pixels_and_bad_inputs_raise():
    ref = floor_image(GREY)
    img = floor_image(GREY, (200, 30, 30))
    roi = np.zeros(img.shape[:2], bool)
    roi[:, :50] = True
    assert not mut.inspect_floor(img, ref, K, X_WC, roi=roi).item_fallen
    with pytest.raises(ValueError, match="roi"):
        mut.inspect_floor(img, ref, K, X_WC, roi=roi[:10])
    with pytest.raises(ValueError, match="H×W×3"):
        mut.inspect_floor(img[..., 0], ref, K, X_WC)
    with pytest.raises(ValueError, match="closing_kernel_px"):
        mut.FloorParams(closing_kernel_px=0)

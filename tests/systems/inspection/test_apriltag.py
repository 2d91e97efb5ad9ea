"""AprilTag detection and pose on constructed images (systems/inspection/apriltag.py)."""

import cv2
import numpy as np
import pytest

from systems.inspection import apriltag as mut
from systems.inspection.drum import find_tag
from tests.systems.inspection.synthetic import P_WT, X_WC_FRONT, K, look_at, washer_image


def test_tag_pose_on_a_constructed_view():
    img = washer_image()
    tag = find_tag(img, K, mut.TagParams())
    assert tag is not None and tag.tag_id == 0
    X_WT = X_WC_FRONT @ tag.X_CT
    assert np.linalg.norm(X_WT.translation() - P_WT) < 0.005
    angle = np.degrees(np.arccos(np.clip((np.trace(X_WT.rotation().matrix()) - 1) / 2, -1, 1)))
    assert angle < 1.0
    assert tag.reprojection_error_px < 0.5


@pytest.mark.parametrize("height", [1.2, 1.8])
def test_tag_pose_from_other_viewpoints(height):
    X_WC = look_at(np.array([1.1, -0.3, height]), [0.2, 0.0, 0.7])
    tag = find_tag(washer_image(X_WC), K, mut.TagParams())
    assert tag is not None
    assert np.linalg.norm((X_WC @ tag.X_CT).translation() - P_WT) < 0.005


def test_a_square_of_known_pose_round_trips_through_solvepnp():
    obj = mut.tag_object_points(0.1)
    X_CT_true = look_at(np.array([0.0, -0.3, 0.8]), [0.0, 0.0, 0.0]).inverse()
    p_C = obj @ X_CT_true.rotation().matrix().T + X_CT_true.translation()
    corners = np.column_stack([K.fx * p_C[:, 0] / p_C[:, 2] + K.cx,
                               K.fy * p_C[:, 1] / p_C[:, 2] + K.cy])
    X_CT, err = mut.estimate_tag_pose(corners, K, 0.1)
    assert err < 1e-6
    assert np.allclose(X_CT.GetAsMatrix4(), X_CT_true.GetAsMatrix4(), atol=1e-6)


def test_no_tag_wrong_id_and_wrong_family_find_nothing():
    assert find_tag(washer_image(tag=False), K, mut.TagParams()) is None
    assert find_tag(washer_image(), K, mut.TagParams(tag_id=3)) is None
    assert find_tag(washer_image(), K, mut.TagParams(family="tag16h5")) is None
    grey = cv2.cvtColor(washer_image(), cv2.COLOR_RGB2GRAY)
    assert [i for i, _ in mut.detect_tags(grey)] == [0]


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="family"):
        mut.TagParams(family="qr")
    with pytest.raises(ValueError, match="size_m"):
        mut.TagParams(size_m=0.0)

"""Pinhole helpers shared by the inspectors and the basket region of MGAC."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from systems.inspection import projection as mut
from tests.systems.inspection.synthetic import K

# 2 m above the origin looking straight down (camera x = world x, y = −world y).
X_WC = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, 2.0])


def test_bounding_box_holds_the_projected_points_and_is_clipped():
    square = np.array([[x, y, 0.0] for x in (-0.2, 0.2) for y in (-0.1, 0.1)])
    r0, r1, c0, c1 = mut.bounding_box_px(K, X_WC, square)
    rc = mut.project(K, X_WC.inverse().multiply(square.T).T)
    assert (rc[:, 0] >= r0).all() and (rc[:, 0] < r1).all()
    assert (rc[:, 1] >= c0).all() and (rc[:, 1] < c1).all()
    # 0.4 m (along x: columns) × 0.2 m (rows) at 2 m with f = 700 px: 140 × 70 px
    assert (c1 - c0, r1 - r0) == pytest.approx((141, 71), abs=1)
    huge = 100 * square
    assert mut.bounding_box_px(K, X_WC, huge) == (0, K.height, 0, K.width)


def test_bounding_box_of_points_behind_or_beside_the_camera_is_none():
    assert mut.bounding_box_px(K, X_WC, [[0.0, 0.0, 3.0]]) is None  # behind
    assert mut.bounding_box_px(K, X_WC, [[50.0, 50.0, 0.0], [51.0, 51.0, 0.0]]) is None
    with pytest.raises(ValueError, match="N × 3"):
        mut.bounding_box_px(K, X_WC, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="N × 3"):
        mut.bounding_box_px(K, X_WC, [[np.nan, 0.0, 0.0]])

"""The third layer (Ramisa §II-D): the most wrinkled point of a window, from the grasp
selector's wrinkledness layer, computed on a crop that must not change it."""

import numpy as np
import pytest

from systems.camera import CameraIntrinsics
from systems.collar.grasp_point import collar_grasp_point
from systems.grasp.wrinkledness import highest_wrinkledness_point, wrinkledness_map

K = CameraIntrinsics(160, 120, 200.0, 200.0, 79.5, 59.5)


def _scene():
    yy, xx = np.mgrid[0:120, 0:160]
    depth = np.full((120, 160), 1.0)
    # a cone (pyramid-like, graspable) at (60, 100) and a plain slope elsewhere
    cone = np.clip(0.03 - 0.0015 * np.hypot(yy - 60, xx - 100), 0, None)
    return depth - cone - 0.0002 * xx, yy, xx


def test_grasp_point_is_the_crop_free_wrinkledness_peak_of_the_box():
    depth, _, _ = _scene()
    box = (30, 90, 60, 140)
    g = collar_grasp_point(depth, box, intrinsics=K)
    full = highest_wrinkledness_point(wrinkledness_map(depth, K), (30, 90, 60, 140))
    assert g.pixel_rc == (full.row, full.col)
    assert g.wrinkledness == pytest.approx(full.value, abs=1e-12)
    assert np.hypot(g.pixel_rc[0] - 60, g.pixel_rc[1] - 100) < 10  # on the cone
    z = depth[g.pixel_rc]
    assert g.p_C == pytest.approx([(g.pixel_rc[1] - K.cx) * z / K.fx,
                                   (g.pixel_rc[0] - K.cy) * z / K.fy, z])
    assert g.p_W is None


def test_grasp_point_world_frame_and_box_at_the_border():
    depth, _, _ = _scene()
    X_WC = np.eye(4)
    X_WC[:3, 3] = [1.0, 2.0, 3.0]
    g = collar_grasp_point(depth, (0, 40, 0, 50), intrinsics=K, X_WC=X_WC)
    assert 0 <= g.pixel_rc[0] < 40 and 0 <= g.pixel_rc[1] < 50
    assert g.p_W == pytest.approx(g.p_C + np.array([1.0, 2.0, 3.0]))
    full = highest_wrinkledness_point(wrinkledness_map(depth, K), (0, 40, 0, 50))
    assert g.pixel_rc == (full.row, full.col)


def test_no_intrinsics_gives_pixels_only_and_bad_intrinsics_refused():
    depth, _, _ = _scene()
    g = collar_grasp_point(depth, (30, 90, 60, 140))
    assert g.p_C is None and g.p_W is None and np.isfinite(g.wrinkledness)
    with pytest.raises(ValueError, match="intrinsics"):
        collar_grasp_point(depth, (30, 90, 60, 140),
                           intrinsics=CameraIntrinsics(10, 10, 1.0, 1.0, 5.0, 5.0))

"""The drum inspection (paper §2.2) on constructed images with known answers."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from systems.inspection import drum as mut
from systems.inspection.projection import intersect_pixels_with_plane
from systems.inspection.types import (
    SOURCE_HOUGH,
    SOURCE_MODEL,
    STATUS_NO_REFERENCE,
    STATUS_OK,
    STATUS_TAG_NOT_FOUND,
)
from tests.systems.inspection.synthetic import (
    P_WO,
    R_IN,
    R_OUT,
    X_WC_FRONT,
    K,
    project_W,
    washer_image,
)

# A red garment hanging over the door's lower lip: y in ±5 cm, z_O from −22 to −12 cm.
PATCH = (-0.05, 0.05, -0.22, -0.12, (200, 30, 30))


@pytest.fixture(scope="module")
def empty():
    return washer_image()


def test_empty_drum_against_itself_is_found_with_nothing_outside(empty):
    report = mut.inspect_drum(empty, empty, K, X_WC_FRONT)
    assert report.status == STATUS_OK, report.reason
    assert not report.item_outside and report.grasp_W is None
    # The drum from the tag and the model (here the washer is unrotated: axis +x).
    assert np.linalg.norm(report.p_WO - P_WO) < 0.005
    assert report.drum_axis_W @ np.array([1.0, 0.0, 0.0]) > math.cos(math.radians(1.0))
    assert np.linalg.norm(report.p_WD - [0.105, 0.0, 0.45]) < 0.006
    # Both circles from the Hough transform, where the model and the tag put them.
    for circle, radius in ((report.inner, R_IN), (report.outer, R_OUT)):
        assert circle.source == SOURCE_HOUGH
        assert abs(circle.radius_m - radius) < 0.004
        assert np.hypot(*circle.center_O_m) < 0.004
        truth_xy = project_W(K, X_WC_FRONT, P_WO)[0]
        assert np.hypot(circle.center_rc[0] - truth_xy[1],
                        circle.center_rc[1] - truth_xy[0]) < 3.0
    pred = report.predicted_center_rc
    assert np.hypot(pred[0] - report.outer.center_rc[0], pred[1] - report.outer.center_rc[1]) < 3
    # The ROI is a band of columns in log-polar space: nothing changed in it.
    assert report.images.log_polar.shape == (360, 160, 3)
    assert report.images.mask.max() == 0


def test_a_garment_across_the_rim_is_found_with_a_grasp_point_on_it(empty):
    image = washer_image(patch=PATCH)
    report = mut.inspect_drum(image, empty, K, X_WC_FRONT)
    assert report.status == STATUS_OK and report.item_outside, report.reason
    y0, y1, z0, z1, _ = PATCH
    g = report.grasp_W - P_WO
    assert abs(g[0]) < 0.002  # on the door plane
    assert y0 <= g[1] <= y1 and z0 <= g[2] <= z1  # on the garment ...
    assert R_IN <= np.hypot(g[1], g[2]) <= R_OUT  # ... where it crosses the gasket
    assert abs(report.item_angle_rad - 1.5 * math.pi) < math.radians(10)  # at the bottom
    # The grasp pixel's ray meets the door plane (found from the tag) at the 3D grasp point.
    p, ok = intersect_pixels_with_plane(K, X_WC_FRONT, [report.grasp_rc], report.p_WO,
                                        report.drum_axis_W)
    assert ok[0] and np.linalg.norm(p[0] - report.grasp_W) < 1e-6
    # Share of the annulus: the patch covers ~ 0.1 m of the 2π · 0.17 m circumference.
    assert 0.05 < report.item_area_frac < 0.15
    assert report.images.mask.max() == 255


def test_a_garment_over_the_seam_at_theta_zero_is_one_item(empty):
    # A patch at the right of the opening straddles θ = 0 of the log-polar rows.
    image = washer_image(patch=(0.12, 0.22, -0.04, 0.04, (30, 30, 200)))
    report = mut.inspect_drum(image, empty, K, X_WC_FRONT)
    assert report.item_outside
    g = report.grasp_W - P_WO
    assert 0.12 <= g[1] <= 0.22 and -0.04 <= g[2] <= 0.04
    assert 0.03 < report.item_area_frac < 0.12  # one region, not two halves


def test_a_faint_change_below_the_threshold_is_ignored(empty):
    # Seal 140, cabinet 235: the patch differs from both by less than 50 (the ROI covers the
    # gasket and the strip of the face just outside it).
    image = washer_image(patch=(-0.05, 0.05, -0.22, -0.12, (187, 187, 187)))
    report = mut.inspect_drum(image, empty, K, X_WC_FRONT)
    assert report.status == STATUS_OK and not report.item_outside


def test_a_covered_tag_is_reported_not_guessed(empty):
    report = mut.inspect_drum(washer_image(tag=False), empty, K, X_WC_FRONT)
    assert report.status == STATUS_TAG_NOT_FOUND and not report.found
    assert not report.item_outside
    assert report.p_WO is None and report.inner is None and report.grasp_W is None
    assert "not found" in report.reason


def test_without_circles_in_the_image_the_model_circles_are_used():
    image = washer_image()
    # Paint the door region flat: no edges for the Hough transform.
    flat = washer_image(patch=(-0.3, 0.3, -0.3, 0.3, (235, 235, 235)))
    report = mut.inspect_drum(flat, image, K, X_WC_FRONT)
    assert report.inner.source == SOURCE_MODEL and report.outer.source == SOURCE_MODEL
    assert report.inner.radius_m == R_IN


def test_no_reference_still_locates_the_drum(empty):
    report = mut.inspect_drum(empty, None, K, X_WC_FRONT)
    assert report.status == STATUS_NO_REFERENCE
    assert np.linalg.norm(report.p_WO - P_WO) < 0.005


def test_bad_inputs_raise_clear_errors(empty):
    with pytest.raises(ValueError, match="H×W×3"):
        mut.inspect_drum(empty[..., 0], empty, K, X_WC_FRONT)
    with pytest.raises(ValueError, match="uint8"):
        mut.inspect_drum(empty.astype(float), empty, K, X_WC_FRONT)
    with pytest.raises(ValueError, match="camera is 480×640"):
        mut.inspect_drum(empty[:200], empty[:200], K, X_WC_FRONT)
    with pytest.raises(ValueError, match="X_WC"):
        mut.inspect_drum(empty, empty, K, np.eye(4))
    with pytest.raises(ValueError, match="inner_radius_m"):
        mut.DrumGeometry(inner_radius_m=0.2, outer_radius_m=0.1)
    with pytest.raises(ValueError, match="difference_threshold"):
        mut.DrumParams(difference_threshold=300)


def test_default_geometry_is_the_bundled_washer_models():
    from pydrake.multibody.plant import MultibodyPlant

    from stations.packages import make_parser

    plant = MultibodyPlant(0.0)
    (washer,) = make_parser(plant).AddModels(url="package://laundry_station/washer/washer.sdf")
    read = mut.DrumGeometry.from_plant(plant, washer)
    default = mut.DrumGeometry()
    for a, b in ((read.X_TO, default.X_TO), (read.X_TD, default.X_TD)):
        assert np.allclose(a.GetAsMatrix4(), b.GetAsMatrix4(), atol=1e-9)


def test_drum_pose_from_tag_composes_the_model_transform():
    X_WT, X_WO, X_WD = mut.drum_pose_from_tag(RigidTransform([1, 2, 3]), RigidTransform(),
                                              mut.DrumGeometry())
    assert np.allclose(X_WT.translation(), [1, 2, 3])
    assert np.allclose(X_WO.translation(), [1.15, 2.0, 3 - 0.401])
    assert np.allclose(X_WD.translation(), [1 - 0.045, 2.0, 3 - 0.401])

"""The GraspSelector LeafSystem: ports, caching, methods and empty results."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.grasp import grasp_selector_system as mut
from systems.grasp.entropy_method import EntropyGraspParams
from systems.grasp.mgac import MgacParams
from systems.grasp.types import STATUS_FLAT, STATUS_OK, GraspResult
from systems.grasp.wrinkles import CurveParams
from tests.systems.grasp import scenes
from tests.systems.grasp.test_mgac import BLOBS, basket_image

K = scenes.PICO
D = 0.8
X_WC = RigidTransform(scenes.X_WC(D))
BOX = scenes.Box()
RIDGE_ANGLE = 0.6


@pytest.fixture(scope="module")
def bin_depth():
    ridge = scenes.ridge_fn(0.05, 0.015, RIDGE_ANGLE, through=(0.02, -0.02), length=0.2)
    return scenes.render_depth(BOX.height_fn(ridge), K, D, z_min=0.45, z_max=D + 0.02,
                               step=0.002)


def camera_info():
    return CameraInfo(K.width, K.height, K.fx, K.fy, K.cx, K.cy)


def fix_inputs(dut, context, depth, rgb=None, pose=X_WC):
    image = ImageDepth32F(K.width, K.height)
    image.mutable_data[:, :, 0] = depth
    dut.GetInputPort("depth_image").FixValue(context, image)
    if rgb is not None:
        colour = ImageRgba8U(K.width, K.height)
        colour.mutable_data[:, :, :3] = rgb
        colour.mutable_data[:, :, 3] = 255
        dut.GetInputPort("rgb_image").FixValue(context, colour)
    if pose is not None:
        dut.GetInputPort("X_WC").FixValue(context, pose)


def test_ports():
    dut = mut.GraspSelector(camera_info())
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "rgb_image", "depth_image", "X_WC"]
    assert [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())] == [
        "grasp_candidates", "entropy_map", "convexity_map", "mask", "labels"]
    assert dut.method == "entropy"


def test_entropy_method_on_a_rendered_bin(bin_depth):
    dut = mut.GraspSelector(camera_info(), "entropy")
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, bin_depth)  # no rgb: the entropy method does not read it
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert isinstance(result, GraspResult) and result.status == STATUS_OK
    best = result.candidates[0]
    d = np.array([math.cos(RIDGE_ANGLE), math.sin(RIDGE_ANGLE)])
    q = best.position_m[:2] - np.array([0.02, -0.02])
    assert abs(q @ np.array([-d[1], d[0]])) < 0.012  # on the ridge, in the world frame
    x = best.rotation_matrix[:2, 0]
    assert math.degrees(math.acos(abs(x @ d) / np.linalg.norm(x))) < 5.0
    # Diagnostic images of the camera's size, consistent with the result.
    entropy = dut.GetOutputPort("entropy_map").Eval(context).data[:, :, 0]
    mask = dut.GetOutputPort("mask").Eval(context).data[:, :, 0]
    labels = dut.GetOutputPort("labels").Eval(context).data[:, :, 0]
    convex = dut.GetOutputPort("convexity_map").Eval(context).data[:, :, 0]
    assert entropy.shape == (K.height, K.width)
    assert np.nanmax(entropy) == pytest.approx(1.0)
    row, col = best.pixel_rc
    assert mask[row, col] == 255 and labels[row, col] == 1  # label 1: the best wrinkle
    assert set(np.unique(mask)) <= {0, 255} and convex.max() == 255
    assert np.all(entropy[mask == 255] > 0.5)


def test_result_is_cached_on_the_inputs(bin_depth):
    dut = mut.GraspSelector(camera_info())
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, bin_depth)
    a = dut.GetOutputPort("grasp_candidates").Eval(context)
    b = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert a.timings_s == b.timings_s  # computed once
    fix_inputs(dut, context, np.full_like(bin_depth, np.nan))
    c = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert c.is_empty and "NaN" in c.reason


def test_empty_bin_is_an_empty_result_not_an_error():
    depth = scenes.render_depth(BOX.height_fn(), K, D, z_min=0.45, z_max=D + 0.02, step=0.002)
    dut = mut.GraspSelector(camera_info())
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, depth)
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.is_empty and result.status == STATUS_FLAT
    assert dut.GetOutputPort("mask").Eval(context).data.max() == 0


def test_mgac_method_and_default_pose():
    rgb, depth, masks = basket_image(BLOBS)
    dut = mut.GraspSelector(camera_info(), "mgac", MgacParams(), X_WC=X_WC)
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, depth, rgb, pose=None)  # X_WC port left unconnected
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.status == STATUS_OK and len(result.candidates) == 2
    labels = dut.GetOutputPort("labels").Eval(context).data[:, :, 0]
    assert labels[masks[0]].max() > 0 and labels[masks[1]].max() > 0
    assert np.isclose(result.candidates[0].position_m[2], D - depth[masks[0]][0])


def test_a_chain_grasps_with_mgac_where_entropy_sees_cloth_without_a_wrinkle(bin_depth):
    rgb, depth, masks = basket_image(BLOBS)
    rows, cols = np.mgrid[0:K.height, 0:K.width]
    for (r, c), (a, b), _ in BLOBS:  # domes up to 6 cm high: above the depth threshold
        depth -= 0.06 * np.sqrt(np.clip(1 - ((rows - r) / a) ** 2 - ((cols - c) / b) ** 2,
                                        0, None))
    # Wrinkle curves need more points than the scene has: cloth, but no wrinkle.
    no_curves = EntropyGraspParams(curve=CurveParams(min_curve_points=100_000))
    dut = mut.GraspSelector(camera_info(), "entropy+mgac", {"entropy": no_curves})
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, depth, rgb)
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.status == STATUS_OK and {c.method for c in result.candidates} == {"mgac"}
    assert "mgac/total" in result.timings_s and "curves" in result.timings_s
    labels = dut.GetOutputPort("labels").Eval(context).data[:, :, 0]
    assert labels[masks[0]].max() > 0  # MGAC's clusters in the diagnostic images
    # Where entropy finds a wrinkle, MGAC does not run.
    dut = mut.GraspSelector(camera_info(), "entropy+mgac")
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, bin_depth, rgb)
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.candidates[0].method == "entropy"
    assert not any(k.startswith("mgac/") for k in result.timings_s)
    with pytest.raises(ValueError, match="mapping"):
        mut.GraspSelector(camera_info(), "entropy+mgac", MgacParams())
    with pytest.raises(ValueError, match="not in the chain"):
        mut.GraspSelector(camera_info(), "entropy+mgac", {"wrinkledness": None})
    with pytest.raises(ValueError, match="MgacParams"):
        mut.GraspSelector(camera_info(), "entropy+mgac", {"mgac": no_curves})


def test_wrinkledness_method(bin_depth):
    dut = mut.GraspSelector(camera_info(), "wrinkledness")
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, bin_depth)
    result = dut.GetOutputPort("grasp_candidates").Eval(context)
    assert result.status == STATUS_OK and result.candidates[0].method == "wrinkledness"


def test_missing_pose_and_bad_construction():
    dut = mut.GraspSelector(camera_info())
    context = dut.CreateDefaultContext()
    fix_inputs(dut, context, np.full((K.height, K.width), 0.8), pose=None)
    with pytest.raises(ValueError, match="X_WC"):
        dut.GetOutputPort("grasp_candidates").Eval(context)
    with pytest.raises(ValueError, match="method"):
        mut.GraspSelector(camera_info(), "random")
    with pytest.raises(ValueError, match="params"):
        mut.GraspSelector(camera_info(), "mgac", EntropyGraspParams())
    with pytest.raises(ValueError, match="roi"):
        mut.GraspSelector(camera_info(), "mgac", roi=(0, 999, 0, 10))
    with pytest.raises(ValueError, match="X_WC"):
        mut.GraspSelector(camera_info(), X_WC=np.eye(4))

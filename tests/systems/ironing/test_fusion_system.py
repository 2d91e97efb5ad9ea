"""The TsdfFusion LeafSystem: N depth views of known pose → one fused world cloud."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.ironing import fusion
from systems.ironing import fusion_system as mut
from systems.ironing.wild_system import WiLDPathPlanner
from tests.systems.ironing.test_fusion import K, looking_down, render_height_field, ridge_height

INFO = CameraInfo(K.width, K.height, K.fx, K.fy, K.cx, K.cy)
PARAMS = fusion.FusionParams(voxel_m=0.003, bounds_W=((-0.3, -0.3, 0.25), (0.3, 0.3, 0.4)))
POSES = [looking_down([0.0, 0.0, 1.0]), looking_down([0.12, 0.1, 0.95], 0.2, -0.15)]


def depth_image(X_WC, size=(K.width, K.height)) -> ImageDepth32F:
    img = ImageDepth32F(*size)
    if size == (K.width, K.height):
        img.mutable_data[:, :, 0] = render_height_field(X_WC, ridge_height).astype(np.float32)
    return img


def color_image(rgb=(30, 50, 155)) -> ImageRgba8U:
    img = ImageRgba8U(K.width, K.height)
    img.mutable_data[:] = (*rgb, 255)
    return img


def fixed(dut, poses, *, colors=True):
    ctx = dut.CreateDefaultContext()
    for k, X in enumerate(poses):
        dut.GetInputPort(f"depth_image_{k}").FixValue(ctx, depth_image(X))
        dut.GetInputPort(f"camera_pose_{k}").FixValue(ctx, RigidTransform(X))
        if colors:
            dut.GetInputPort(f"color_image_{k}").FixValue(ctx, color_image())
    return ctx


def test_two_views_fuse_into_the_pure_functions_cloud_with_colour_and_normals():
    dut = mut.TsdfFusion([INFO, K], PARAMS, view_names=["top", "side"])
    assert dut.num_views == 2
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "depth_image_0", "camera_pose_0", "color_image_0",
        "depth_image_1", "camera_pose_1", "color_image_1"]
    ctx = fixed(dut, POSES)
    cloud = dut.GetOutputPort("point_cloud").Eval(ctx)
    assert cloud.has_xyzs() and cloud.has_rgbs() and cloud.has_normals()
    ref = fusion.fuse_with_params([render_height_field(X, ridge_height) for X in POSES], K,
                                  POSES, PARAMS)
    assert cloud.size() == len(ref.points) > 5000
    xyz = cloud.xyzs().T
    np.testing.assert_allclose(xyz, np.asarray(ref.points), atol=1e-6)
    np.testing.assert_array_equal(np.median(cloud.rgbs(), axis=1), [30, 50, 155])
    assert np.median(np.abs(cloud.normals()[2])) > 0.95
    one = mut.TsdfFusion([INFO], PARAMS)  # a single view works too
    single = one.GetOutputPort("point_cloud").Eval(fixed(one, POSES[:1], colors=False))
    assert 0.3 * cloud.size() < single.size() < cloud.size() and not single.has_rgbs()


def test_the_fused_cloud_feeds_the_planner():
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    dut = builder.AddSystem(mut.TsdfFusion([INFO, INFO], PARAMS))
    planner = builder.AddSystem(WiLDPathPlanner())
    builder.Connect(dut.GetOutputPort("point_cloud"), planner.GetInputPort("point_cloud"))
    for k in range(2):
        builder.ExportInput(dut.GetInputPort(f"depth_image_{k}"), f"depth_{k}")
        builder.ExportInput(dut.GetInputPort(f"camera_pose_{k}"), f"pose_{k}")
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    for k, X in enumerate(POSES):
        diagram.GetInputPort(f"depth_{k}").FixValue(ctx, depth_image(X))
        diagram.GetInputPort(f"pose_{k}").FixValue(ctx, RigidTransform(X))
    plan = planner.GetOutputPort("plan").Eval(planner.GetMyContextFromRoot(ctx))
    assert plan.n_input_points == dut.GetOutputPort("point_cloud").Eval(
        dut.GetMyContextFromRoot(ctx)).size()


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="at least one view"):
        mut.TsdfFusion([])
    with pytest.raises(ValueError, match="2 views but 1 view names"):
        mut.TsdfFusion([INFO, INFO], view_names=["a"])
    dut = mut.TsdfFusion([INFO, INFO], PARAMS, view_names=["top", "side"])
    ctx = fixed(dut, POSES)
    dut.GetInputPort("color_image_1").FixValue(ctx, ImageRgba8U(4, 4))
    with pytest.raises(ValueError, match="side: colour image"):
        dut.GetOutputPort("point_cloud").Eval(ctx)
    ctx = fixed(dut, POSES)
    dut.GetInputPort("depth_image_0").FixValue(ctx, depth_image(POSES[0], size=(8, 6)))
    with pytest.raises(ValueError, match=r"top: depth image .* does not match"):
        dut.GetOutputPort("point_cloud").Eval(ctx)
    ctx = fixed(dut, POSES, colors=False)
    dut.GetInputPort("color_image_0").FixValue(ctx, color_image())
    with pytest.raises(ValueError, match="not for side"):
        dut.GetOutputPort("point_cloud").Eval(ctx)
    ctx = dut.CreateDefaultContext()
    dut.GetInputPort("depth_image_0").FixValue(ctx, depth_image(POSES[0]))
    with pytest.raises(ValueError, match="top: input port 'camera_pose_0' is not connected"):
        dut.GetOutputPort("point_cloud").Eval(ctx)

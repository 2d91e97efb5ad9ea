"""The WiLDPathPlanner LeafSystem (cloud mode and depth mode)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

import systems.ironing.wild_system as mut
from systems.ironing.clouds import to_open3d
from systems.ironing.planner import plan_ironing
from tests.systems.ironing.scenes import Ridge, garment_scene, render_top_down, scene_height

RIDGE = Ridge((-0.15, -0.05), (0.1, 0.08), height_m=0.015, width_m=0.06)


def drake_cloud(points: np.ndarray, colors: np.ndarray | None) -> PointCloud:
    fields = BaseField.kXYZs | (BaseField.kRGBs if colors is not None else 0)
    pc = PointCloud(len(points), Fields(fields))
    pc.mutable_xyzs()[:] = points.T
    if colors is not None:
        pc.mutable_rgbs()[:] = np.round(colors.T * 255).astype(np.uint8)
    return pc


def test_cloud_mode_outputs_are_the_pure_plan_and_computed_once(monkeypatch):
    sc = garment_scene(ridges=(RIDGE,))
    pc = drake_cloud(sc.points, sc.colors)
    calls = []

    def counting(arrays, params):
        calls.append(1)
        return plan_ironing(arrays, params)

    monkeypatch.setattr(mut, "plan_ironing", counting)
    dut = mut.WiLDPathPlanner()
    names = [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())]
    assert names == ["plan", "ironing_path", "wrinkleness", "wrinkle_mask", "wild_image"]
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "point_cloud"]
    ctx = dut.CreateDefaultContext()
    dut.GetInputPort("point_cloud").FixValue(ctx, pc)
    assert calls == []  # lazy
    path = dut.GetOutputPort("ironing_path").Eval(ctx)
    w = dut.GetOutputPort("wrinkleness").Eval(ctx)
    mask = dut.GetOutputPort("wrinkle_mask").Eval(ctx)
    img = dut.GetOutputPort("wild_image").Eval(ctx)
    plan = dut.GetOutputPort("plan").Eval(ctx)
    assert len(calls) == 1
    # Drake clouds hold float32 points and 8-bit colours.
    ref = plan_ironing(to_open3d(sc.points.astype(np.float32).astype(float),
                                 np.round(sc.colors * 255) / 255))
    np.testing.assert_allclose(path, ref.path_W)
    assert w[0] == pytest.approx(ref.wrinkleness) and plan.wrinkleness == w[0]
    np.testing.assert_array_equal(mask, ref.wrinkle_mask)
    np.testing.assert_array_equal(np.isnan(img), np.isnan(ref.wild_image))
    # A new input invalidates the cached plan: a flat garment has nothing to iron.
    flat = garment_scene()
    dut.GetInputPort("point_cloud").FixValue(ctx, drake_cloud(flat.points, flat.colors))
    assert dut.GetOutputPort("ironing_path").Eval(ctx).shape == (0, 3)
    assert dut.GetOutputPort("plan").Eval(ctx).reason.startswith("no wrinkle")
    assert dut.GetOutputPort("wrinkleness").Eval(ctx)[0] == 0.0
    assert len(calls) == 2


def _depth_inputs(with_ridge=True):
    ridges = (RIDGE,) if with_ridge else ()
    depth, label, X_WC, (w, h, f, cx, cy) = render_top_down(
        lambda xy: scene_height(xy, ridges=ridges))
    info = CameraInfo(w, h, f, f, cx, cy)
    img = ImageDepth32F(w, h)
    img.mutable_data[:, :, 0] = depth.astype(np.float32)
    img.mutable_data[0:3, 0:3, 0] = np.inf  # no return
    rgba = ImageRgba8U(w, h)
    palette = np.array([[115, 90, 75, 255], [235, 235, 230, 255], [30, 50, 155, 255]],
                       np.uint8)
    rgba.mutable_data[:] = palette[label]
    return info, img, RigidTransform(X_WC), rgba


@pytest.mark.parametrize("with_color", [True, False])
def test_depth_mode_plans_along_the_ridge(with_color):
    info, depth, X_WC, rgba = _depth_inputs()
    dut = mut.WiLDPathPlanner(camera_info=info)
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "depth_image", "camera_pose", "color_image"]
    ctx = dut.CreateDefaultContext()
    dut.GetInputPort("depth_image").FixValue(ctx, depth)
    dut.GetInputPort("camera_pose").FixValue(ctx, X_WC)
    if with_color:
        dut.GetInputPort("color_image").FixValue(ctx, rgba)
    plan = dut.GetOutputPort("plan").Eval(ctx)
    assert not plan.is_empty, plan.reason
    assert plan.segmentation_method == ("color k-means" if with_color
                                        else "board-plane (no colour)")
    rel = plan.path_W[:, :2] - [0.05, 0.0]
    a, b = np.array(RIDGE.start), np.array(RIDGE.end)
    t = np.clip(((rel - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    dist = np.linalg.norm(rel - (a + t[:, None] * (b - a)), axis=1)
    assert np.median(dist) < 0.005 and dist.max() < 0.02
    assert 0 < dut.GetOutputPort("wrinkleness").Eval(ctx)[0] < 0.5
    # The waypoints' input indices are depth pixels: back-projected, they are the points.
    rows, cols = np.divmod(plan.path_input_index, info.width())
    z = depth.data[rows, cols, 0]
    X = X_WC.GetAsMatrix4()
    p_C = np.stack([z * (cols - info.center_x()) / info.focal_x(),
                    z * (rows - info.center_y()) / info.focal_y(), z], axis=1)
    p_W = p_C @ X[:3, :3].T + X[:3, 3]
    assert np.max(np.linalg.norm(p_W[:, :2] - plan.path_W[:, :2], axis=1)) < 0.005


def test_planner_in_a_diagram():
    info, depth, X_WC, _ = _depth_inputs(with_ridge=False)
    builder = DiagramBuilder()
    dut = builder.AddSystem(mut.WiLDPathPlanner(camera_info=info))
    d_src = builder.AddSystem(ConstantValueSource(AbstractValue.Make(depth)))
    x_src = builder.AddSystem(ConstantValueSource(AbstractValue.Make(X_WC)))
    builder.Connect(d_src.get_output_port(), dut.GetInputPort("depth_image"))
    builder.Connect(x_src.get_output_port(), dut.GetInputPort("camera_pose"))
    builder.ExportOutput(dut.GetOutputPort("wrinkleness"), "wrinkleness")
    builder.ExportOutput(dut.GetOutputPort("plan"), "plan")
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(0.01)
    ctx = sim.get_context()
    plan = diagram.GetOutputPort("plan").Eval(ctx)
    assert plan.is_empty and plan.reason.startswith("no wrinkle")
    assert diagram.GetOutputPort("wrinkleness").Eval(ctx)[0] == 0.0

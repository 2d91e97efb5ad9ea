"""``UnfoldPlanner``: the planner as a Drake system on a depth camera's image."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.camera import CameraIntrinsics
from systems.grasp.cloud import depth_to_points
from systems.unfolding import NO_GARMENT, OK, UnfoldParams, plan_unfold
from systems.unfolding import unfold_planner_system as mut
from systems.unfolding.image_points import to_image_px
from tests.systems.unfolding import scenes

K = CameraIntrinsics(320, 240, 300.0, 300.0, 159.5, 119.5)
# 0.9 m above the middle of the scene, looking straight down (camera z = −world z).
X_WC = RigidTransform(RollPitchYaw(np.pi, 0.0, 0.0), [0.2, 0.2, 0.9])


def render_depth(points_W: np.ndarray) -> np.ndarray:
    """A z-buffered depth image [m] of world points seen by the camera (NaN: no point)."""
    p = points_W.reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)]
    X = X_WC.GetAsMatrix4()
    p_C = (p - X[:3, 3]) @ X[:3, :3]
    rc = np.rint(to_image_px(p, X_WC, K)).astype(np.int64)
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < K.height) & (rc[:, 1] >= 0) & (rc[:, 1] < K.width)
    depth = np.full(K.height * K.width, np.inf)
    np.minimum.at(depth, rc[ok, 0] * K.width + rc[ok, 1], p_C[ok, 2])
    depth[np.isinf(depth)] = np.nan
    return depth.reshape(K.height, K.width)


def _image(depth: np.ndarray) -> ImageDepth32F:
    image = ImageDepth32F(K.width, K.height)
    image.mutable_data[:, :, 0] = depth.astype(np.float32)
    return image


@pytest.fixture(scope="module")
def scene():
    return scenes.edge_flap()


@pytest.fixture(scope="module")
def depth(scene):
    return render_depth(scene.grid_W)


def test_ports_and_the_plan_of_a_depth_image(scene, depth):
    dut = mut.UnfoldPlanner(K)
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "depth_image", "X_WC", "rgb_image"]
    assert dut.get_output_port(0).get_name() == "plan"
    context = dut.CreateDefaultContext()
    dut.GetInputPort("depth_image").FixValue(context, _image(depth))
    dut.GetInputPort("X_WC").FixValue(context, X_WC)
    plan = dut.GetOutputPort("plan").Eval(context)
    assert plan.status == OK, plan.reason
    # The thin wrapper: exactly the pure function on the back-projected image.
    X = X_WC.GetAsMatrix4()
    grid_W = depth_to_points(depth.astype(np.float32), K) @ X[:3, :3].T + X[:3, 3]
    expected = plan_unfold(grid_W)
    np.testing.assert_array_equal(plan.pick_W, expected.pick_W)
    np.testing.assert_array_equal(plan.place_W, expected.place_W)
    # And it is the right answer: the fold edge on the folded edge, the pick on the flap,
    # pick_inset_m in from its tip, the place its mirror (the camera's footprint is 3 mm;
    # its cells ≈ 6 mm).
    cell = plan.frame.cell_m
    ends = plan.fold_edge_W[:, :2]
    assert scenes.point_line_distance(ends, scene.fold_a, scene.fold_b).max() < 1.5 * cell
    assert scenes.inside(plan.pick_W[:2], scene.flap, tol=cell)
    assert abs(np.linalg.norm(plan.pick_W[:2] - scene.flap[2])
               - UnfoldParams().pick_inset_m) < 1.5 * cell
    mirrored = scenes.mirror(plan.pick_W[:2], scene.fold_a, scene.fold_b)
    assert np.linalg.norm(plan.place_W[:2] - mirrored) < 1.5 * cell
    # The pick seen back in the depth image: just inside the flap's edge (the contour of
    # §3.3), so the flap's top, two layers up, is within a pixel of it.
    r, c = np.rint(to_image_px(plan.pick_W, X_WC, K)[0]).astype(int)
    assert np.nanmin(depth[r - 1:r + 2, c - 1:c + 2]) == pytest.approx(
        0.9 - 2 * scenes.LAYER_M, abs=0.003)


def test_plan_follows_the_inputs_and_uses_colour_when_given(depth):
    dut = mut.UnfoldPlanner(CameraInfo(K.width, K.height, K.fx, K.fy, K.cx, K.cy),
                            UnfoldParams(min_layer_m=0.006))
    assert dut.params.min_layer_m == 0.006
    context = dut.CreateDefaultContext()
    dut.GetInputPort("X_WC").FixValue(context, X_WC)
    table = np.where(np.isfinite(depth), 0.9, np.nan)  # the same view without the garment
    dut.GetInputPort("depth_image").FixValue(context, _image(table))
    assert dut.GetOutputPort("plan").Eval(context).status == NO_GARMENT
    dut.GetInputPort("depth_image").FixValue(context, _image(depth))
    assert dut.GetOutputPort("plan").Eval(context).method == "geometry"
    rgb = ImageRgba8U(K.width, K.height)
    dark = np.isfinite(depth) & (depth < 0.9 - 0.004)
    rgb.mutable_data[:] = 235
    rgb.mutable_data[dark, :3] = 40
    dut.GetInputPort("rgb_image").FixValue(context, rgb)
    plan = dut.GetOutputPort("plan").Eval(context)
    assert plan.status == OK and plan.method == "color k-means"


def test_all_nan_depth_has_no_garment_and_x_wc_is_required():
    dut = mut.UnfoldPlanner(K)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("depth_image").FixValue(context, _image(np.full((K.height, K.width),
                                                                     np.nan)))
    with pytest.raises(Exception, match="X_WC"):
        dut.GetOutputPort("plan").Eval(context)
    dut.GetInputPort("X_WC").FixValue(context, X_WC)
    plan = dut.GetOutputPort("plan").Eval(context)
    assert plan.status == NO_GARMENT and "finite points" in plan.reason
    dut.GetInputPort("depth_image").FixValue(context, ImageDepth32F(10, 8))  # wrong size
    with pytest.raises(Exception, match="intrinsics"):
        dut.GetOutputPort("plan").Eval(context)


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match="UnfoldParams"):
        mut.UnfoldPlanner(K, params={"min_layer_m": 0.01})
    with pytest.raises(ValueError, match="width"):
        mut.UnfoldPlanner(CameraIntrinsics(0, 240, 300.0, 300.0, 159.5, 119.5))

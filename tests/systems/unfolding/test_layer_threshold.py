"""The adaptive layer threshold: max(min_layer_m, k · σ_t), σ_t the working plane's measured
depth noise; and the multi-frame depth average that lowers σ_t (``depth_average``)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import ImageDepth32F

from systems.unfolding import ALREADY_UNFOLDED, OK, UnfoldParams, plan_unfold
from systems.unfolding.depth_average import DepthAverager, average_depth
from systems.unfolding.garment_points import clipped_sigma, garment_points, plane_noise
from systems.unfolding.planner import as_cloud_arrays
from tests.systems.unfolding import scenes

STEP_M = 0.0035  # a thin simulated garment's fold: the flap 3.5 mm above the layer below
CAMERA_Z_M = 1.2  # the depth camera's height for the averaged scenes


@pytest.fixture(scope="module")
def stepped() -> tuple[np.ndarray, np.ndarray]:
    """The flat rectangle, noise-free, with the half y > 0.17 m one thin layer higher (a
    flap folded over the edge y = 0.30), and the flap's mask."""
    grid = scenes.flat_rectangle(noise_m=0.0)
    flap = (grid[..., 1] > 0.17) & (grid[..., 2] > 0.001)
    grid[flap, 2] += STEP_M
    return grid, flap


def _noisy(grid: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    out = grid.copy()
    out[..., 2] += rng.normal(0.0, sigma, grid.shape[:2])
    return out


def test_the_threshold_is_a_layer_or_k_sigma():
    p = UnfoldParams()
    assert p.layer_threshold(0.0) == p.min_layer_m
    assert p.layer_threshold(float("nan")) == p.min_layer_m
    assert p.layer_threshold(0.003) == pytest.approx(p.noise_sigma_factor * 0.003)
    assert UnfoldParams(noise_sigma_factor=0.0).layer_threshold(0.01) == p.min_layer_m


def test_clipped_sigma_is_robust_and_sees_quantized_noise():
    rng = np.random.default_rng(0)
    v = rng.normal(0.0, 0.002, 20000)
    assert clipped_sigma(v) == pytest.approx(0.002, rel=0.05)
    v[:500] = 0.05  # 2.5 % outliers (a garment's edge, another object)
    assert clipped_sigma(v) == pytest.approx(0.002, rel=0.08)
    # Quantized more coarsely than σ (an Xtion at 1.2 m): the MAD is 0, this is not.
    step = 0.0042
    q = np.round(rng.normal(0.0, 0.0015, 20000) / step) * step
    assert np.median(np.abs(q - np.median(q))) == 0
    assert clipped_sigma(q) > 0.001
    assert np.isnan(clipped_sigma(np.array([np.nan])))


def test_plane_noise_measures_the_table_around_the_garment(stepped):
    grid, _ = stepped
    for sigma in (0.0, 0.001, 0.003):
        cloud = as_cloud_arrays(_noisy(grid, sigma, np.random.default_rng(1)))
        garment = garment_points(cloud, UnfoldParams(segmentation="geometry"))
        measured, n = plane_noise(cloud, garment, 0.004, 0.01, 0.05)
        assert n > 1000
        assert measured == pytest.approx(sigma, abs=0.15 * sigma + 1e-5)


def test_a_thin_layer_step_without_noise_is_a_fold(stepped):
    grid, _ = stepped
    plan = plan_unfold(grid)
    assert plan.status == OK, plan.reason
    assert plan.info["layer_threshold_m"] == UnfoldParams().min_layer_m
    assert plan.info["rise_m"] == pytest.approx(STEP_M, abs=0.0005)
    # The pick lies on the raised half, the place is mirrored over the edge y = 0.30.
    assert plan.pick_W[1] > 0.17 and plan.place_W[1] > scenes.RECT[1]


def test_the_same_step_in_3_mm_noise_is_no_fold_on_one_frame(stepped):
    grid, _ = stepped
    plan = plan_unfold(_noisy(grid, 0.003, np.random.default_rng(2)))
    assert plan.status == ALREADY_UNFOLDED, plan.reason
    assert plan.info["plane_sigma_m"] == pytest.approx(0.003, rel=0.15)
    assert plan.info["layer_threshold_m"] > 2 * STEP_M


def test_the_same_step_in_3_mm_noise_is_a_fold_on_16_averaged_frames(stepped):
    grid, _ = stepped
    rng = np.random.default_rng(3)
    depths = [CAMERA_Z_M - _noisy(grid, 0.003, rng)[..., 2] for _ in range(16)]
    averaged = grid.copy()
    averaged[..., 2] = CAMERA_Z_M - average_depth(depths)
    plan = plan_unfold(averaged)
    assert plan.status == OK, plan.reason
    assert plan.info["plane_sigma_m"] == pytest.approx(0.003 / 4, rel=0.2)
    assert plan.pick_W[1] > 0.17 and plan.place_W[1] > scenes.RECT[1]


def test_average_depth_is_nan_aware():
    a = np.array([[1.0, np.nan, 2.0, 0.0]])
    b = np.array([[3.0, np.nan, np.nan, 0.0]])
    c = np.array([[2.0, 1.0, np.inf, 0.0]])
    out = average_depth([a, b, c])
    assert out.dtype == np.float32
    assert out[0, 0] == pytest.approx(2.0)
    assert np.isnan(out[0, 1]) and np.isnan(out[0, 2])  # 1 of 3 frames has a return
    assert np.isnan(out[0, 3])  # 0 = no return
    assert average_depth([a, b, c], min_valid_fraction=0.3)[0, 1] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        average_depth([])
    with pytest.raises(ValueError):
        average_depth([a], min_valid_fraction=0.0)
    with pytest.raises(ValueError):
        average_depth([a, np.ones((2, 2))])


class _Status:
    def __init__(self, mode: str) -> None:
        self.mode = mode


def _image(value: float) -> ImageDepth32F:
    image = ImageDepth32F(4, 3)
    image.mutable_data[:] = value
    return image


def test_depth_averager_keeps_the_last_still_frames():
    dut = DepthAverager(4, 3, num_frames=3, period_s=0.1, offset_s=0.05,
                        is_still=lambda s: s.mode == "wait", still_model=_Status("wait"))
    context = dut.CreateDefaultContext()
    depth_port, still_port = dut.GetInputPort("depth_image"), dut.GetInputPort("still")
    out = dut.GetOutputPort("depth_image")
    depth_port.FixValue(context, _image(1.0))
    still_port.FixValue(context, _Status("wait"))
    # No frame kept yet: the live frame passes through.
    assert out.Eval(context).data[0, 0, 0] == pytest.approx(1.0)

    simulator = Simulator(dut, context)
    simulator.Initialize()

    def sample(value: float, mode: str = "wait") -> float:
        depth_port.FixValue(context, _image(value))
        still_port.FixValue(context, _Status(mode))
        simulator.AdvanceTo(context.get_time() + 0.1)  # one periodic sample
        return float(out.Eval(context).data[0, 0, 0])

    assert sample(1.0) == pytest.approx(1.0)
    assert sample(2.0) == pytest.approx(1.5)
    assert sample(3.0) == pytest.approx(2.0)
    assert sample(6.0) == pytest.approx(11 / 3)  # the oldest frame dropped
    assert len(dut.frames(context)) == 3
    assert sample(9.0, mode="execute") == pytest.approx(9.0)  # moving: frames dropped
    assert dut.frames(context) == ()


def test_depth_averager_samples_periodically_in_a_diagram():
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(_image(1.5))))
    dut = builder.AddSystem(DepthAverager(4, 3, num_frames=5, period_s=0.1))
    builder.Connect(source.get_output_port(), dut.GetInputPort("depth_image"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.35)  # samples at 0, 0.1, 0.2, 0.3; the still port left open
    context = dut.GetMyContextFromRoot(simulator.get_context())
    assert len(dut.frames(context)) == 4
    assert dut.GetOutputPort("depth_image").Eval(context).data[0, 0, 0] == pytest.approx(1.5)


def test_depth_averager_refuses_bad_arguments():
    with pytest.raises(ValueError, match="num_frames"):
        DepthAverager(4, 3, num_frames=0, period_s=0.1)
    with pytest.raises(ValueError, match="period"):
        DepthAverager(4, 3, num_frames=2, period_s=0.1, offset_s=0.2)

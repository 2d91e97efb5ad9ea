"""Tests of stations/depth_noise.py on constructed depth images whose answer is known."""

import dataclasses
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import CameraInfo, ImageDepth32F

from stations.depth_noise import (
    CameraIntrinsics,
    DepthNoiseParams,
    DepthNoiseSystem,
    apply_depth_noise,
    axial_sigma,
    frame_rng,
    incidence_angles,
    intrinsics_from_camera_info,
    lateral_sigma_px,
    surface_normals_from_depth,
)

F = 570.0  # px, close to both Kinects


def intrinsics(width: int = 160, height: int = 120) -> CameraIntrinsics:
    return CameraIntrinsics(width, height, F, F, (width - 1) / 2, (height - 1) / 2)


def plane(k: CameraIntrinsics, normal: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Depth image of the plane n·(P − point) = 0 (+inf where the ray misses it)."""
    v, u = np.indices((k.height, k.width), dtype=np.float64)
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1)
    z = (normal @ point) / (rays @ normal)
    return np.where(z > 0, z, np.inf).astype(np.float32)


def tilted_plane(k: CameraIntrinsics, angle_deg: float, distance: float = 1.0) -> np.ndarray:
    """Plane through (0, 0, distance) whose normal is ``angle_deg`` from the optical axis."""
    a = math.radians(angle_deg)
    return plane(k, np.array([0.0, math.sin(a), -math.cos(a)]), np.array([0.0, 0.0, distance]))


def noise(depth: np.ndarray, params: DepthNoiseParams, seed: int = 0) -> np.ndarray:
    k = intrinsics(depth.shape[1], depth.shape[0])
    return apply_depth_noise(depth, k, params, np.random.default_rng(seed))


def test_axial_and_lateral_sigma_follow_the_papers() -> None:
    kv2 = DepthNoiseParams.kinect_v2()
    # Fankhauser 2015: 1.5 − 0.5 z + 0.3 z² + 0.1 z^1.5 θ²/(π/2 − θ)² [mm].
    assert axial_sigma(1.0, 0.0, kv2) == pytest.approx(1.3e-3)
    assert axial_sigma(2.0, 0.0, kv2) == pytest.approx(1.7e-3)
    assert axial_sigma(1.0, math.pi / 4, kv2) == pytest.approx(1.4e-3)  # θ²/(π/2−θ)² = 1
    assert axial_sigma(4.0, math.pi / 4, kv2) == pytest.approx((1.5 - 2 + 4.8 + 0.8) * 1e-3)
    assert lateral_sigma_px(0.5, kv2) == pytest.approx(1.6)
    # Nguyen 2012: 0.0012 + 0.0019 (z − 0.4)² [m], + 0.0001/√z θ²/(π/2 − θ)² above 60°.
    xtion = DepthNoiseParams.asus_xtion()
    assert axial_sigma(1.0, 0.0, xtion) == pytest.approx(0.0012 + 0.0019 * 0.36)
    assert axial_sigma(1.0, math.pi / 4, xtion) == pytest.approx(0.0012 + 0.0019 * 0.36)
    t = math.radians(70.0)
    expected = 0.0012 + 0.0019 * 1.6**2 + 0.0001 / math.sqrt(2.0) * t**2 / (math.pi / 2 - t) ** 2
    assert axial_sigma(2.0, t, xtion) == pytest.approx(expected)
    assert lateral_sigma_px(0.0, xtion) == pytest.approx(0.8)
    assert lateral_sigma_px(math.pi / 4, xtion) == pytest.approx(0.835)
    # Pico Flexx: 1 % of distance.
    assert axial_sigma(1.0, 0.0, DepthNoiseParams.pico_flexx()) == pytest.approx(0.01)
    assert axial_sigma(3.0, 1.0, DepthNoiseParams.pico_flexx()) == pytest.approx(0.03)


@pytest.mark.parametrize("params", [DepthNoiseParams.kinect_v2(), DepthNoiseParams.pico_flexx()])
def test_fronto_parallel_plane_has_the_model_std_and_no_bias(params: DepthNoiseParams) -> None:
    out = noise(np.full((120, 160), 1.0, np.float32), params)
    values = out[np.isfinite(out)]
    assert values.size > 0.99 * out.size
    expected = float(axial_sigma(1.0, 0.0, params))  # 1.3 mm (Kinect v2), 10 mm (Pico)
    assert values.std() == pytest.approx(expected, rel=0.2)
    assert abs(values.mean() - 1.0) < 0.5e-3


def test_std_grows_with_distance() -> None:
    params = DepthNoiseParams.kinect_v2()
    std = {}
    for z in (1.0, 2.0):
        out = noise(np.full((120, 160), z, np.float32), params)
        std[z] = np.nanstd(out)
        assert std[z] == pytest.approx(float(axial_sigma(z, 0.0, params)), rel=0.2)
    assert std[2.0] > 1.15 * std[1.0]  # 1.7 mm vs 1.3 mm


def test_step_quantisation_gives_multiples_of_one_millimetre() -> None:
    out = noise(np.full((60, 80), 1.2345, np.float32), DepthNoiseParams.kinect_v2())
    mm = out[np.isfinite(out)].astype(np.float64) * 1e3
    np.testing.assert_allclose(mm, np.rint(mm), atol=1e-3)
    assert np.unique(np.rint(mm)).size > 3  # noise survives quantisation


def test_disparity_quantisation_gives_multiples_of_the_subpixel_step() -> None:
    params = DepthNoiseParams.asus_xtion()
    out = noise(np.full((60, 80), 1.5, np.float32), params)
    fb = params.disparity_focal_px * params.disparity_baseline_m
    steps = fb / out[np.isfinite(out)].astype(np.float64) / params.disparity_subpixel_px
    np.testing.assert_allclose(steps, np.rint(steps), atol=1e-3)
    levels = np.unique(out[np.isfinite(out)])
    # Δz ≈ z² q_d / (f b) = 6.6 mm at 1.5 m.
    assert np.diff(levels).min() == pytest.approx(1.5**2 / 8 / fb, rel=0.05)


def test_grazing_plane_is_mostly_dropped_and_facing_plane_is_not() -> None:
    k = intrinsics(64, 48)
    grazing = tilted_plane(k, 85.0)
    theta = incidence_angles(grazing, k.fx, k.fy, k.cx, k.cy)
    assert np.nanmin(theta) > math.radians(81.0)
    assert np.isnan(noise(grazing, DepthNoiseParams())).mean() > 0.9
    assert np.isnan(noise(tilted_plane(k, 60.0), DepthNoiseParams())).mean() < 0.02
    assert np.isnan(noise(tilted_plane(k, 0.0), DepthNoiseParams())).mean() < 0.02


def test_depth_step_drops_pixels_along_the_edge() -> None:
    depth = np.full((60, 80), 1.0, np.float32)
    depth[:, 40:] = 1.5
    # Only the flying-pixel filter on (the normals straddling the step are grazing, so the
    # angle limit and the angle noise term would drop these pixels too).
    crisp = dataclasses.replace(
        DepthNoiseParams(),
        lateral_c0_px=0.0,
        random_dropout_fraction=0.0,
        max_incidence_rad=math.pi / 2,
        axial_angle_coeff=0.0,
    )
    dropped = np.isnan(noise(depth, crisp))
    assert dropped[:, 39:41].all()
    assert not dropped[:, :39].any() and not dropped[:, 41:].any()
    # With lateral jitter the edge is ragged, but still where the drops are.
    dropped = np.isnan(noise(depth, DepthNoiseParams()))
    assert dropped[:, 37:43].mean() > 0.2
    assert dropped[:, :30].mean() < 0.01 and dropped[:, 50:].mean() < 0.01


def test_lateral_jitter_mixes_the_two_sides_of_an_edge_by_sigma_l() -> None:
    # Edge filter, angle limit and angle noise off, so the pixels left of the edge show which
    # neighbour they were re-sampled from: P(offset ≥ k) = 1 − Φ((k − ½) / σ_L).
    depth = np.full((1000, 80), 1.0, np.float32)
    depth[:, 40:] = 2.0
    params = dataclasses.replace(
        DepthNoiseParams(),
        discontinuity_rel_jump=0.99,
        max_incidence_rad=math.pi / 2,
        axial_angle_coeff=0.0,
        random_dropout_fraction=0.0,
    )
    far_side = noise(depth, params) > 1.5
    sigma = params.lateral_c0_px
    for k in (1, 2, 3):
        expected = 0.5 * math.erfc((k - 0.5) / sigma / math.sqrt(2.0))
        assert far_side[:, 40 - k].mean() == pytest.approx(expected, abs=0.05)
    assert not far_side[:, :30].any()


def test_random_dropout_fraction() -> None:
    depth = np.full((100, 100), 1.0, np.float32)
    for fraction in (0.0, 0.2):
        params = dataclasses.replace(DepthNoiseParams(), random_dropout_fraction=fraction)
        assert np.isnan(noise(depth, params)).mean() == pytest.approx(fraction, abs=0.015)


def test_out_of_range_pixels_are_nan() -> None:
    depth = np.full((80, 110), 1.0, np.float32)
    depth[5:35, 5:35] = 0.3  # too close for the Kinect v2 and Xtion, fine for the Pico
    depth[5:35, 40:70] = 5.0  # too far for all three
    depth[45:75, 5:35] = 0.65  # too close for the Xtion only
    # Block interiors, 8 px (5 σ_L) clear of the lateral jitter at their borders.
    near, far, mid, ok = (
        np.s_[13:27, 13:27],
        np.s_[13:27, 48:62],
        np.s_[53:67, 13:27],
        np.s_[53:67, 83:97],
    )
    kv2, xtion, pico = (
        noise(depth, DepthNoiseParams.for_sensor(s)) for s in DepthNoiseParams.SENSORS
    )
    assert np.isnan(kv2[near]).all() and np.isnan(kv2[far]).all()
    assert np.isfinite(kv2[mid]).mean() > 0.95 and np.isfinite(kv2[ok]).mean() > 0.95
    assert np.isnan(xtion[near]).all() and np.isnan(xtion[far]).all()
    assert np.isnan(xtion[mid]).all() and np.isfinite(xtion[ok]).mean() > 0.95
    assert np.isfinite(pico[near]).mean() > 0.95 and np.isnan(pico[far]).all()


def test_disabled_returns_the_input_bit_exactly() -> None:
    depth = np.random.default_rng(3).uniform(0.2, 6.0, (30, 40)).astype(np.float32)
    depth[0, :5] = [0.0, np.inf, np.nan, -1.0, 1e-9]
    out = noise(depth, DepthNoiseParams.asus_xtion(enabled=False))
    assert out is not depth
    assert out.dtype == np.float32 and out.tobytes() == depth.tobytes()


def test_invalid_input_pixels_come_out_nan_without_warnings() -> None:
    depth = np.full((40, 50), 1.0, np.float32)
    bad = [(5, 5), (5, 6), (20, 20), (30, 0), (0, 49), (39, 49)]
    for (v, u), value in zip(bad, [np.nan, 0.0, np.inf, -np.inf, -1.0, np.nan], strict=True):
        depth[v, u] = value
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in DepthNoiseParams.SENSORS:
            out = noise(depth, DepthNoiseParams.for_sensor(name))
            assert all(np.isnan(out[v, u]) for v, u in bad)


def test_normals_and_incidence_angles_of_a_tilted_plane() -> None:
    k = intrinsics(40, 30)
    n = np.array([0.3, -0.4, -1.0])
    n /= np.linalg.norm(n)
    depth = plane(k, n, np.array([0.1, 0.0, 1.2]))
    normals = surface_normals_from_depth(depth, k.fx, k.fy, k.cx, k.cy)
    assert normals.shape == (30, 40, 3)
    np.testing.assert_allclose(normals, np.broadcast_to(n, normals.shape), atol=1e-4)
    v, u = np.indices(depth.shape)
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones(depth.shape)], axis=-1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    expected = np.arccos(np.abs(rays @ n))
    np.testing.assert_allclose(incidence_angles(depth, k.fx, k.fy, k.cx, k.cy), expected, atol=1e-3)
    # An isolated pixel has no normal.
    lonely = np.full((5, 5), np.nan, np.float32)
    lonely[2, 2] = 1.0
    assert np.isnan(surface_normals_from_depth(lonely, F, F, 2.0, 2.0)).all()
    assert np.isnan(incidence_angles(lonely, F, F, 2.0, 2.0)).all()


def test_invalid_arguments_raise_value_errors_naming_them() -> None:
    k = intrinsics(8, 6)
    rng = np.random.default_rng(0)
    good = np.ones((6, 8), np.float32)
    with pytest.raises(ValueError, match=r"depth must have dtype float32.*float64"):
        apply_depth_noise(good.astype(np.float64), k, DepthNoiseParams(), rng)
    with pytest.raises(ValueError, match=r"depth must be .*2-D.*\(6, 8, 1\)"):
        apply_depth_noise(good[:, :, None], k, DepthNoiseParams(), rng)
    with pytest.raises(ValueError, match=r"depth has shape \(8, 6\)"):
        apply_depth_noise(good.T.copy(), k, DepthNoiseParams(), rng)
    with pytest.raises(ValueError, match=r"fx must be a positive .*0\.0"):
        CameraIntrinsics(8, 6, 0.0, F, 3.5, 2.5)
    with pytest.raises(ValueError, match=r"fy must be a positive .*-1"):
        surface_normals_from_depth(good, F, -1.0, 3.5, 2.5)
    with pytest.raises(ValueError, match=r"width must be a positive integer.*0"):
        DepthNoiseSystem(0, 6, F, F, 3.5, 2.5)
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer.*-3"):
        DepthNoiseSystem(8, 6, F, F, 3.5, 2.5, seed=-3)
    with pytest.raises(ValueError, match=r"min_range_m must be below max_range_m"):
        DepthNoiseParams(min_range_m=5.0)
    with pytest.raises(ValueError, match=r"quantization must be one of .*'bogus'"):
        DepthNoiseParams(quantization="bogus")
    with pytest.raises(ValueError, match=r"name must be one of .*'kinect'"):
        DepthNoiseParams.for_sensor("kinect")


def test_intrinsics_from_camera_info() -> None:
    info = CameraInfo(
        width=64, height=48, focal_x=500.0, focal_y=510.0, center_x=31.0, center_y=24.5
    )
    assert intrinsics_from_camera_info(info) == CameraIntrinsics(64, 48, 500.0, 510.0, 31.0, 24.5)


def _build(depth: np.ndarray, seed: int, params: DepthNoiseParams | None = None):
    height, width = depth.shape
    image = ImageDepth32F(width, height)
    image.mutable_data[:, :, 0] = depth
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(image)))
    k = intrinsics(width, height)
    system = builder.AddSystem(
        DepthNoiseSystem(width, height, k.fx, k.fy, k.cx, k.cy, params, seed)
    )
    builder.Connect(source.get_output_port(), system.GetInputPort("depth_image"))
    builder.ExportOutput(system.GetOutputPort("depth_image"), "depth_image")
    diagram = builder.Build()
    return diagram, diagram.CreateDefaultContext()


def _frame(diagram, context, time: float) -> np.ndarray:
    context.SetTime(time)
    return diagram.GetOutputPort("depth_image").Eval(context).data.copy()


def test_system_output_is_deterministic_per_seed_and_time() -> None:
    depth = tilted_plane(intrinsics(40, 30), 30.0)
    diagram, context = _build(depth, seed=7)
    frame = _frame(diagram, context, 0.1)
    assert frame.shape == (30, 40, 1) and frame.dtype == np.float32
    assert np.isfinite(frame).mean() > 0.9
    expected = apply_depth_noise(depth, intrinsics(40, 30), DepthNoiseParams(), frame_rng(7, 0.1))
    np.testing.assert_array_equal(frame[:, :, 0], expected)
    # A second, identical simulation gives the identical image.
    other_diagram, other_context = _build(depth, seed=7)
    np.testing.assert_array_equal(_frame(other_diagram, other_context, 0.1), frame)
    # Another time (cache invalidated by time) or another seed gives another image.
    assert not np.array_equal(_frame(diagram, context, 0.2), frame, equal_nan=True)
    np.testing.assert_array_equal(_frame(diagram, context, 0.1), frame)
    seeded_diagram, seeded_context = _build(depth, seed=8)
    assert not np.array_equal(_frame(seeded_diagram, seeded_context, 0.1), frame, equal_nan=True)


def test_system_output_depends_on_time_with_a_fixed_input() -> None:
    # A fixed input value carries no time dependence, so this checks the time prerequisite.
    k = intrinsics(20, 10)
    system = DepthNoiseSystem(k.width, k.height, k.fx, k.fy, k.cx, k.cy, seed=1)
    context = system.CreateDefaultContext()
    image = ImageDepth32F(k.width, k.height)
    image.mutable_data[:] = 1.0
    system.get_input_port().FixValue(context, AbstractValue.Make(image))
    context.SetTime(0.5)
    first = system.get_output_port().Eval(context).data.copy()
    context.SetTime(0.6)
    assert not np.array_equal(system.get_output_port().Eval(context).data, first, equal_nan=True)


def test_system_rejects_an_input_of_the_wrong_size() -> None:
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(ImageDepth32F(10, 10))))
    system = builder.AddSystem(DepthNoiseSystem(8, 6, F, F, 3.5, 2.5))
    builder.Connect(source.get_output_port(), system.get_input_port())
    diagram = builder.Build()
    context = system.GetMyContextFromRoot(diagram.CreateDefaultContext())
    with pytest.raises(ValueError, match=r"'depth_image' has size 10×10, expected 8×6"):
        system.get_output_port().Eval(context)


_PIXELS = st.one_of(
    st.sampled_from([0.0, np.inf, -np.inf, np.nan, -1.0]),
    st.floats(0.0625, 6.0, width=32),
)


@settings(max_examples=60, deadline=None)
@given(
    depth=arrays(np.float32, st.tuples(st.integers(1, 9), st.integers(1, 9)), elements=_PIXELS),
    sensor=st.sampled_from(DepthNoiseParams.SENSORS),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_images_never_raise(depth: np.ndarray, sensor: str, seed: int) -> None:
    params = DepthNoiseParams.for_sensor(sensor)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = noise(depth, params, seed)
    assert out.shape == depth.shape and out.dtype == np.float32
    finite = out[np.isfinite(out)]
    assert np.all((finite >= params.min_range_m) & (finite <= params.max_range_m))
    assert not np.isinf(out).any()
    if depth.size and not np.isfinite(depth[depth > 0]).any():
        assert np.isnan(out).all()

"""Depth-camera noise model: lateral jitter, axial noise, quantisation and dropouts.

Drake renders ideal depth images (``ImageDepth32F``: float32 metres, H×W, the z coordinate of
the camera frame; 0 = closer than the camera's near limit, +inf = beyond its far limit).
:func:`apply_depth_noise` turns such an image into what a real sensor would return, with NaN
for "no return"; :class:`DepthNoiseSystem` is the thin Drake wrapper around it.

Per pixel, in this order:

1. lateral jitter: the value is re-sampled from a neighbour offset by ``round(N(0, σ_L))`` px
   in u and in v;
2. axial noise: ``z + N(0, σ_z(z, θ))``;
3. quantisation: a fixed depth step (ToF, 16-bit millimetre output) or the disparity step of a
   structured-light sensor;
4. dropouts (NaN): grazing incidence ``θ > θ_max``, depth discontinuities ("flying pixel"
   filter), outside the sensor's ``[min_range, max_range]``, and a small random fraction.

θ is the incidence angle between the viewing ray and the surface normal, estimated from the
noise-free image (:func:`incidence_angles`). The geometric dropout mask is computed on the
noise-free image and travels with the lateral jitter, so edges come out ragged. Input pixels
without a return (0, ±inf, NaN) stay without one.
"""

import math
from dataclasses import dataclass
from typing import ClassVar, Self

import numpy as np
from numpy.typing import NDArray
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem
from pydrake.systems.sensors import CameraInfo, ImageDepth32F

from systems.camera import CameraIntrinsics

FloatImage = NDArray[np.floating]

_QUANTIZATION_MODES = ("none", "step", "disparity")


@dataclass(frozen=True)
class DepthNoiseParams:
    """Noise parameters of one depth sensor; the defaults are the Kinect v2.

    Axial noise (standard deviation, metres), one form covering all three presets::

        σ_z(z, θ) = c0 + c1 (z − z0) + c2 (z − z0)² + [θ > θ_a] · cθ z^p θ² / (π/2 − θ)²

    Lateral noise (standard deviation, pixels)::

        σ_L(θ) = l0 + lθ θ / (π/2 − θ)

    Sources:

    * Kinect v2 (defaults, :meth:`kinect_v2`): P. Fankhauser, M. Bloesch, D. Rodriguez,
      R. Kaestner, M. Hutter, R. Siegwart, "Kinect v2 for Mobile Robot Navigation: Evaluation
      and Modeling", ICAR 2015, indoor axial model
      ``σ_z = 1.5 − 0.5 z + 0.3 z² + 0.1 z^{3/2} θ²/(π/2 − θ)²`` [mm, z in m], i.e.
      c0 = 1.5 mm, c1 = −0.5 mm/m, c2 = 0.3 mm/m², cθ = 0.1 mm, p = 3/2, θ_a = 0.
      Lateral σ_L = 1.6 px is taken as given by the project brief: we could not check the paper
      text here, and at least one public re-implementation applies the same 1.6 in millimetres,
      so its unit is unverified. Quantisation 1 mm (the sensor streams 16-bit millimetres).
    * Asus Xtion / Kinect v1 (:meth:`asus_xtion`): C. V. Nguyen, S. Izadi, D. Lovell,
      "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012:
      ``σ_z = 0.0012 + 0.0019 (z − 0.4)²`` [m], plus ``0.0001/√z · θ²/(π/2 − θ)²`` for
      θ > 60° (the 60° switch as public re-implementations of the paper apply it, e.g. v4r's
      ``axial_noise_kinect``; not checked against the paper text here);
      ``σ_L = 0.8 + 0.035 θ/(π/2 − θ)`` [px] (in metres, σ_L · z / f).
      Disparity quantisation ``Δz ≈ z² q_d / (f b)`` with subpixel step q_d = 1/8 px,
      baseline b = 0.075 m, f ≈ 570 px (the sensor's own IR camera at 640×480, independent of
      the rendered image's intrinsics).
    * pmd Pico Flexx (:meth:`pico_flexx`): datasheet depth noise "< 1 % of distance" (quoted
      at 1 m); modelled as σ_z = 0.01 z at every distance (c1 = 0.01, an upper bound), no
      angle term and no lateral jitter (the datasheet gives neither); 1 mm quantisation as
      specified in the project brief.
    * Working ranges: Kinect v2 0.5–4.5 m, Xtion 0.8–3.5 m, Pico Flexx 0.1–4 m, as given in the
      project brief (not re-checked against the datasheets here).
    * Not from a source, chosen: θ_max = 80° (the brief's 75–80° band; beyond it the angle
      terms above diverge and real sensors return little), the relative jump 5 % of the
      flying-pixel filter (ToF/structured-light drivers apply such a filter; the threshold is
      ours), and a random dropout fraction of 0.1 %.
    """

    name: str = "kinect_v2"
    enabled: bool = True
    # Axial σ_z [m]; symbols as in the class docstring.
    axial_c0_m: float = 1.5e-3  # c0: "1.5" mm, Fankhauser 2015
    axial_c1: float = -0.5e-3  # c1 [m/m]: "−0.5 z"
    axial_c2_per_m: float = 0.3e-3  # c2 [1/m]: "0.3 z²"
    axial_z0_m: float = 0.0  # z0 (0.4 m in Nguyen 2012)
    axial_angle_coeff: float = 0.1e-3  # cθ [m^(1−p)]: "0.1 z^{3/2}"
    axial_angle_exponent: float = 1.5  # p
    axial_angle_min_rad: float = 0.0  # θ_a: angle term only above this (π/3 in Nguyen 2012)
    # Lateral σ_L [px].
    lateral_c0_px: float = 1.6  # l0: 1.6 px (brief; unit unverified, see above)
    lateral_angle_coeff_px: float = 0.0  # lθ (0.035 px in Nguyen 2012)
    # Quantisation: "none", "step" (a fixed depth step) or "disparity" (structured light).
    quantization: str = "step"
    quantization_step_m: float = 1e-3  # 16-bit millimetre output
    disparity_subpixel_px: float = 1.0 / 8.0  # q_d (Nguyen 2012 / Kinect v1)
    disparity_baseline_m: float = 0.075  # b
    disparity_focal_px: float = 570.0  # f of the sensor's IR camera
    # Dropouts.
    min_range_m: float = 0.5
    max_range_m: float = 4.5
    max_incidence_rad: float = math.radians(80.0)  # θ_max (chosen)
    discontinuity_rel_jump: float = 0.05  # |z − z_neighbour| > this · z → dropped (chosen)
    random_dropout_fraction: float = 0.001  # (chosen)

    SENSORS: ClassVar[tuple[str, ...]] = ("kinect_v2", "asus_xtion", "pico_flexx")

    def __post_init__(self) -> None:
        if self.quantization not in _QUANTIZATION_MODES:
            raise ValueError(
                f"quantization must be one of {_QUANTIZATION_MODES}, got {self.quantization!r}"
            )
        positive = ["disparity_subpixel_px", "disparity_baseline_m", "disparity_focal_px"]
        positive += ["quantization_step_m", "max_range_m"]
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        for name in ("min_range_m", "lateral_c0_px", "lateral_angle_coeff_px"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be non-negative, got {getattr(self, name)!r}")
        if not self.min_range_m < self.max_range_m:
            raise ValueError(
                f"min_range_m must be below max_range_m, got {self.min_range_m!r} >= "
                f"{self.max_range_m!r}"
            )
        if not 0 < self.max_incidence_rad <= math.pi / 2:
            raise ValueError(
                f"max_incidence_rad must be in (0, π/2], got {self.max_incidence_rad!r}"
            )
        if not 0 < self.discontinuity_rel_jump < 1:
            raise ValueError(
                f"discontinuity_rel_jump must be in (0, 1), got {self.discontinuity_rel_jump!r}"
            )
        if not 0 <= self.random_dropout_fraction <= 1:
            raise ValueError(
                f"random_dropout_fraction must be in [0, 1], got {self.random_dropout_fraction!r}"
            )

    @classmethod
    def kinect_v2(cls, *, enabled: bool = True) -> Self:
        """Microsoft Kinect v2 (ToF), Fankhauser et al. ICAR 2015; the defaults."""
        return cls(enabled=enabled)

    @classmethod
    def asus_xtion(cls, *, enabled: bool = True) -> Self:
        """Asus Xtion / Kinect v1 (structured light), Nguyen, Izadi, Lovell 3DIMPVT 2012."""
        return cls(
            name="asus_xtion",
            enabled=enabled,
            axial_c0_m=0.0012,
            axial_c1=0.0,
            axial_c2_per_m=0.0019,
            axial_z0_m=0.4,
            axial_angle_coeff=0.0001,
            axial_angle_exponent=-0.5,
            axial_angle_min_rad=math.pi / 3,
            lateral_c0_px=0.8,
            lateral_angle_coeff_px=0.035,
            quantization="disparity",
            min_range_m=0.8,
            max_range_m=3.5,
        )

    @classmethod
    def pico_flexx(cls, *, enabled: bool = True) -> Self:
        """pmd Pico Flexx (ToF), datasheet "< 1 % of distance", 1 mm quantisation."""
        return cls(
            name="pico_flexx",
            enabled=enabled,
            axial_c0_m=0.0,
            axial_c1=0.01,
            axial_c2_per_m=0.0,
            axial_angle_coeff=0.0,
            lateral_c0_px=0.0,
            min_range_m=0.1,
            max_range_m=4.0,
        )

    @classmethod
    def for_sensor(cls, name: str, *, enabled: bool = True) -> Self:
        """The preset called ``name`` (one of :attr:`SENSORS`)."""
        if name not in cls.SENSORS:
            raise ValueError(f"name must be one of {cls.SENSORS}, got {name!r}")
        factory = getattr(cls, name)
        return factory(enabled=enabled)


def axial_sigma(z: FloatImage, theta: FloatImage, params: DepthNoiseParams) -> NDArray[np.float64]:
    """σ_z(z, θ) [m] of :class:`DepthNoiseParams` (z [m], θ [rad] broadcastable; θ < π/2)."""
    z = np.asarray(z, dtype=np.float64)
    theta = np.asarray(theta, dtype=np.float64)
    dz = z - params.axial_z0_m
    sigma = params.axial_c0_m + params.axial_c1 * dz + params.axial_c2_per_m * dz**2
    if params.axial_angle_coeff != 0.0:
        with np.errstate(divide="ignore", invalid="ignore"):
            term = params.axial_angle_coeff * z**params.axial_angle_exponent
            term = term * theta**2 / (np.pi / 2 - theta) ** 2
        sigma = sigma + np.where(theta > params.axial_angle_min_rad, term, 0.0)
    return np.maximum(sigma, 0.0)


def lateral_sigma_px(theta: FloatImage, params: DepthNoiseParams) -> NDArray[np.float64]:
    """σ_L(θ) [px] of :class:`DepthNoiseParams` (θ [rad], θ < π/2)."""
    theta = np.asarray(theta, dtype=np.float64)
    return params.lateral_c0_px + params.lateral_angle_coeff_px * theta / (np.pi / 2 - theta)


def quantize_depth(z: FloatImage, params: DepthNoiseParams) -> NDArray[np.float64]:
    """Rounds depths [m] to the sensor's resolution (``params.quantization``).

    ``"step"`` rounds to multiples of ``quantization_step_m``; ``"disparity"`` rounds the
    disparity ``d = f b / z`` to multiples of ``q_d`` and converts back, so the depth step is
    ``Δz ≈ z² q_d / (f b)`` (Nguyen et al. 2012). NaN stays NaN; a disparity that rounds to 0
    gives +inf (beyond range).
    """
    z = np.asarray(z, dtype=np.float64)
    if params.quantization == "step":
        step = params.quantization_step_m
        return np.rint(z / step) * step
    if params.quantization == "disparity":
        fb = params.disparity_focal_px * params.disparity_baseline_m
        q = params.disparity_subpixel_px
        with np.errstate(divide="ignore", invalid="ignore"):
            return fb / (np.rint(fb / z / q) * q)
    return z.copy()


def surface_normals_from_depth(
    depth: FloatImage, fx: float, fy: float, cx: float, cy: float
) -> NDArray[np.float64]:
    """Unit surface normals (H, W, 3) in the camera frame, facing the camera.

    Back-projects ``P = ((u − cx) z / fx, (v − cy) z / fy, z)``, differentiates along u and v
    (central differences where both neighbours are valid, else the valid one-sided
    difference) and takes ``∂P/∂u × ∂P/∂v``. NaN where the depth or both differences along an
    axis are invalid (0, ±inf, NaN, negative). Exact for planes.
    """
    _check_depth(depth, float32_only=False)
    _check_focal(fx, fy)
    points = _back_project(depth, fx, fy, cx, cy)
    with np.errstate(invalid="ignore"):
        normals = np.cross(_derivative(points, axis=1), _derivative(points, axis=0))
        norm = np.linalg.norm(normals, axis=-1, keepdims=True)
        normals = np.where(norm > 0, normals / norm, np.nan)
        facing_away = np.sum(normals * points, axis=-1, keepdims=True) > 0
    return np.where(facing_away, -normals, normals)


def incidence_angles(
    depth: FloatImage, fx: float, fy: float, cx: float, cy: float
) -> NDArray[np.float64]:
    """Angle θ [rad] in [0, π/2] between each pixel's viewing ray and the surface normal.

    NaN where :func:`surface_normals_from_depth` is NaN.
    """
    normals = surface_normals_from_depth(depth, fx, fy, cx, cy)
    points = _back_project(depth, fx, fy, cx, cy)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.abs(np.sum(normals * points, axis=-1)) / np.linalg.norm(points, axis=-1)
    return np.arccos(np.clip(cos, 0.0, 1.0))


def apply_depth_noise(
    depth: NDArray[np.float32],
    intrinsics: CameraIntrinsics,
    params: DepthNoiseParams,
    rng: np.random.Generator,
) -> NDArray[np.float32]:
    """A noisy float32 copy of ``depth`` [m], NaN for "no return" (see the module docstring).

    Input pixels that are 0, ±inf, NaN or negative come out NaN (the lateral jitter never
    fills them from a neighbour, though it may carry a hole into a valid pixel). With
    ``params.enabled``
    False the result is an exact copy of ``depth``. Random draws, in order: lateral offsets
    (v, u), axial noise, random dropouts, each an (H, W) array from ``rng``.

    Raises:
        ValueError: ``depth`` is not a 2-D float32 array matching ``intrinsics``.
    """
    _check_depth(depth, float32_only=True)
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"depth has shape {depth.shape}, but intrinsics are {intrinsics.height}×"
            f"{intrinsics.width} (height×width)"
        )
    if not params.enabled:
        return depth.copy()

    shape = depth.shape
    raw = np.where(depth < 0, np.nan, depth.astype(np.float64))  # keeps 0 and +inf
    z = np.where(np.isfinite(raw) & (raw > 0), raw, np.nan)
    k = intrinsics
    theta = incidence_angles(z, k.fx, k.fy, k.cx, k.cy)
    with np.errstate(invalid="ignore"):
        dropped = (theta > params.max_incidence_rad) | _discontinuities(
            raw, z, params.discontinuity_rel_jump
        )
    # Unknown angle → 0; above θ_max the pixel is dropped, so clip to keep σ finite.
    theta_max = min(params.max_incidence_rad, np.pi / 2 - 1e-3)
    theta = np.clip(np.nan_to_num(theta, nan=0.0), 0.0, theta_max)

    # 1. Lateral jitter: re-sample depth, angle and dropout mask from a neighbour.
    sigma_l = lateral_sigma_px(theta, params)
    rows = np.arange(shape[0])[:, None] + np.rint(sigma_l * rng.standard_normal(shape))
    cols = np.arange(shape[1])[None, :] + np.rint(sigma_l * rng.standard_normal(shape))
    rows = np.clip(rows, 0, shape[0] - 1).astype(np.intp)
    cols = np.clip(cols, 0, shape[1] - 1).astype(np.intp)
    # A pixel without a return in the input gets none in the output either.
    dropped = dropped[rows, cols] | np.isnan(z)
    z, theta = z[rows, cols], theta[rows, cols]
    # 2. Axial noise.
    z = z + axial_sigma(z, theta, params) * rng.standard_normal(shape)
    # 3. Quantisation.
    z = quantize_depth(z, params)
    # 4. Dropouts.
    dropped |= rng.random(shape) < params.random_dropout_fraction
    with np.errstate(invalid="ignore"):
        dropped |= ~((z >= params.min_range_m) & (z <= params.max_range_m))
    return np.where(dropped, np.nan, z).astype(np.float32)


def frame_rng(seed: int, time_s: float) -> np.random.Generator:
    """The generator of the frame at ``time_s``: ``default_rng([seed, round(time_s · 1e6)])``."""
    if time_s < 0:
        raise ValueError(f"time_s must be non-negative, got {time_s!r}")
    return np.random.default_rng([seed, round(float(time_s) * 1e6)])


def intrinsics_from_camera_info(info: CameraInfo) -> CameraIntrinsics:
    """The :class:`CameraIntrinsics` of a ``pydrake.systems.sensors.CameraInfo``."""
    return CameraIntrinsics(
        width=int(info.width()),
        height=int(info.height()),
        fx=float(info.focal_x()),
        fy=float(info.focal_y()),
        cx=float(info.center_x()),
        cy=float(info.center_y()),
    )


class DepthNoiseSystem(LeafSystem):
    """Applies :func:`apply_depth_noise` to a depth image.

    .. pydrake_system::

        name: DepthNoiseSystem
        input_ports:
        - depth_image
        output_ports:
        - depth_image

    Both ports carry ``ImageDepth32F`` (metres) of the given size; the output marks "no
    return" with NaN. The output is computed lazily and cached on the input and the time. The
    noise of a frame is drawn from :func:`frame_rng` ``(seed, context time)``, so identical
    simulations give identical images and successive frames differ.
    """

    def __init__(
        self,
        width: int,
        height: int,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        params: DepthNoiseParams | None = None,
        seed: int = 0,
    ) -> None:
        super().__init__()
        self._intrinsics = CameraIntrinsics(width, height, fx, fy, cx, cy)
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        self._params = params if params is not None else DepthNoiseParams()
        self._seed = int(seed)
        self._input = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(width, height))
        )
        self.DeclareAbstractOutputPort(
            "depth_image",
            alloc=lambda: AbstractValue.Make(ImageDepth32F(width, height)),
            calc=self._calc_depth_image,
            prerequisites_of_calc={self.time_ticket(), self._input.ticket()},
        )

    @property
    def params(self) -> DepthNoiseParams:
        return self._params

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def _calc_depth_image(self, context: Context, output: AbstractValue) -> None:
        image = self._input.Eval(context)
        k = self._intrinsics
        if (image.width(), image.height()) != (k.width, k.height):
            raise ValueError(
                f"input port 'depth_image' has size {image.width()}×{image.height()}, "
                f"expected {k.width}×{k.height} (width×height)"
            )
        rng = frame_rng(self._seed, context.get_time())
        noisy = apply_depth_noise(image.data[:, :, 0], k, self._params, rng)
        output.get_mutable_value().mutable_data[:, :, 0] = noisy


def _check_depth(depth: object, *, float32_only: bool) -> None:
    if not isinstance(depth, np.ndarray):
        raise ValueError(f"depth must be a numpy array, got {type(depth).__name__}")
    if depth.ndim != 2 or depth.size == 0:
        raise ValueError(f"depth must be a non-empty 2-D (H, W) image, got shape {depth.shape}")
    if float32_only and depth.dtype != np.float32:
        raise ValueError(f"depth must have dtype float32 (metres), got {depth.dtype}")
    if not np.issubdtype(depth.dtype, np.floating):
        raise ValueError(f"depth must have a floating dtype (metres), got {depth.dtype}")


def _check_focal(fx: float, fy: float) -> None:
    for name, value in (("fx", fx), ("fy", fy)):
        if not (isinstance(value, int | float | np.number) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive finite focal length [px], got {value!r}")


def _back_project(
    depth: FloatImage, fx: float, fy: float, cx: float, cy: float
) -> NDArray[np.float64]:
    """(H, W, 3) camera-frame points; NaN where the depth is not a finite positive value."""
    with np.errstate(invalid="ignore"):
        z = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan).astype(np.float64)
    v, u = np.indices(z.shape, dtype=np.float64)
    return np.stack([(u - cx) * z / fx, (v - cy) * z / fy, z], axis=-1)


def _derivative(points: NDArray[np.float64], axis: int) -> NDArray[np.float64]:
    """∂P along ``axis``: central where both neighbours are valid, else one-sided, else NaN."""
    pad_shape = list(points.shape)
    pad_shape[axis] = 1
    pad = np.full(pad_shape, np.nan)
    diff = np.diff(points, axis=axis)
    ahead = np.concatenate([diff, pad], axis=axis)  # P[i+1] − P[i]
    behind = np.concatenate([pad, diff], axis=axis)  # P[i] − P[i−1]
    ahead_ok = np.isfinite(ahead).all(axis=-1, keepdims=True)
    behind_ok = np.isfinite(behind).all(axis=-1, keepdims=True)
    one_sided = np.where(ahead_ok, ahead, behind)
    return np.where(ahead_ok & behind_ok, 0.5 * (ahead + behind), one_sided)


def _discontinuities(
    raw: NDArray[np.float64], z: NDArray[np.float64], rel_jump: float
) -> NDArray[np.bool_]:
    """Pixels whose 8-neighbourhood holds a depth differing by more than ``rel_jump · z``.

    ``raw`` keeps 0 (too close) and +inf (too far) as neighbours, so a surface next to them
    counts as an edge; NaN neighbours (and the image border) do not.
    """
    height, width = z.shape
    padded = np.pad(raw, 1, constant_values=np.nan)
    edge = np.zeros(z.shape, dtype=bool)
    for dv in (-1, 0, 1):
        for du in (-1, 0, 1):
            if dv or du:
                neighbour = padded[1 + dv : 1 + dv + height, 1 + du : 1 + du + width]
                edge |= np.abs(z - neighbour) > rel_jump * z
    return edge

"""The "graspability" layer of Ramisa et al. 2012 §II-D (``../shared/papers/
ramisa2012_collar_bof_wrinkledness.md``): wrinkledness, the entropy of the distribution of
the surface normal's orientation in a local window, on a depth image.

Per pixel, the normal (from its neighbours) in spherical coordinates (eq. 5–6)::

    (φ, θ) = (arccos(z / r), arctan(y / x)),   r = √(x² + y² + z²)

φ the inclination, θ the azimuth; then the 2-D histogram of (φ, θ) over a 31-pixel window
and its entropy (eq. 7) ``H(X) = −Σ_{i=1}^{n} p(x_i) log p(x_i)``, n = 64 bins.

:func:`wrinkledness_map` is the reusable layer (a collar detector's third stage picks
:func:`highest_wrinkledness_point` inside its best window); :func:`select_grasps_wrinkledness`
turns its peaks into grasp candidates (``method="wrinkledness"``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from systems.grasp import kernels
from systems.grasp.cloud import (
    CameraIntrinsics,
    FloatArray,
    as_transform,
    depth_to_points,
    up_in_frame,
)
from systems.grasp.surface import angle_bin_labels, mls_smooth
from systems.grasp.types import (
    STATUS_EMPTY_INPUT,
    STATUS_FLAT,
    STATUS_OK,
    GraspCandidate,
    GraspMaps,
    GraspResult,
    grasp_rotation,
)

METHOD = "wrinkledness"


@dataclass(frozen=True)
class WrinklednessParams:
    """Ramisa §II-D: the window (31 px) and n = 64 histogram bins are the paper's; the paper
    says "a bi-dimensional histogram ... n = 64", read here as 64 bins in all, 8 (φ) × 8 (θ).
    The normal estimate's window and the peak selection are ours."""

    window_px: int = 31  # "31 pixel side" local region
    bins: tuple[int, int] = (8, 8)  # n = 64 bins: inclination φ × azimuth θ
    normal_window_px: int = 5  # pixel window of the local-plane normal
    flat_entropy: float = 0.05  # max entropy [nats] below this → flat, no candidate
    max_candidates: int = 5
    peak_separation_px: int = 31  # non-maximum suppression distance between candidates

    def __post_init__(self) -> None:
        for name in ("window_px", "normal_window_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or value < 3 or value % 2 == 0:
                raise ValueError(f"WrinklednessParams.{name} must be odd and ≥ 3, got {value!r}")
        if len(self.bins) != 2 or min(self.bins) < 1:
            raise ValueError(f"WrinklednessParams.bins must be two positive ints, got {self.bins}")
        if self.max_candidates < 1 or self.peak_separation_px < 1:
            raise ValueError("WrinklednessParams.max_candidates/peak_separation_px must be ≥ 1")


def normal_spherical_angles(normals: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Eq. 5: inclination ``φ = arccos(z/r)`` ∈ [0, π] and azimuth ``θ = arctan(y/x)``,
    evaluated with ``atan2`` so that θ ∈ (−π, π]."""
    x, y, z = normals[..., 0], normals[..., 1], normals[..., 2]
    r = np.sqrt(x * x + y * y + z * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        phi = np.arccos(np.clip(z / r, -1.0, 1.0))
    return phi, np.arctan2(y, x)


def wrinkledness_from_points(
    points: FloatArray,
    params: WrinklednessParams | None = None,
    mask: NDArray[np.bool_] | None = None,
) -> FloatArray:
    """Wrinkledness (eq. 7, nats) of an organized cloud (H, W, 3) in the camera frame; NaN
    where there is no point (or outside ``mask``). Only points in ``mask`` enter the
    histograms (the paper assumes the cloth is segmented).

    Raises:
        ValueError: malformed ``points`` or ``mask``.
    """
    params = params or WrinklednessParams()
    if points.ndim != 3 or points.shape[2] != 3:
        raise ValueError(f"points must be an organized (H, W, 3) cloud, got {points.shape}")
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != points.shape[:2]:
            raise ValueError(f"mask has shape {mask.shape}, points {points.shape[:2]}")
        points = np.where(mask[..., None], points, np.nan)
    toward_camera = np.array([0.0, 0.0, -1.0])
    surf = mls_smooth(points, toward_camera, radius_m=10.0, order=1,
                      window_px=params.normal_window_px)
    phi, theta = normal_spherical_angles(surf.normals)
    labels = angle_bin_labels(
        phi, theta, params.bins, ((0.0, math.pi), (-math.pi, math.pi)), offset_half_bin=False
    )
    ent = kernels.window_entropy(
        labels, labels >= 0, params.window_px // 2, params.bins[0] * params.bins[1]
    )
    return ent


def wrinkledness_map(
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    params: WrinklednessParams | None = None,
    mask: NDArray[np.bool_] | None = None,
) -> FloatArray:
    """Wrinkledness (eq. 5–7) of every pixel of a depth image [m] (NaN where there is no
    depth or outside ``mask``); see :func:`wrinkledness_from_points`."""
    return wrinkledness_from_points(depth_to_points(depth, intrinsics), params, mask)


@dataclass(frozen=True)
class WrinklednessPeak:
    """The most wrinkled pixel of a window: [row, col] in the full image and its value."""

    row: int
    col: int
    value: float


def highest_wrinkledness_point(
    wrinkledness: FloatArray, window: tuple[int, int, int, int] | None = None
) -> WrinklednessPeak | None:
    """The pixel of highest wrinkledness inside ``window`` = (row0, row1, col0, col1)
    (half-open; default the whole map): the third layer of Ramisa's detector, which refines a
    detected collar window to its most graspable point. None if the window holds no finite
    value.

    Raises:
        ValueError: a window outside the map or empty.
    """
    w = np.asarray(wrinkledness, dtype=float)
    if w.ndim != 2:
        raise ValueError(f"wrinkledness must be a 2-D map, got shape {w.shape}")
    r0, r1, c0, c1 = window if window is not None else (0, w.shape[0], 0, w.shape[1])
    if not (0 <= r0 < r1 <= w.shape[0] and 0 <= c0 < c1 <= w.shape[1]):
        raise ValueError(f"window {window!r} must be a non-empty (row0, row1, col0, col1) in "
                         f"{w.shape}")
    sub = w[r0:r1, c0:c1]
    if not np.isfinite(sub).any():
        return None
    k = int(np.nanargmax(sub))
    r, c = divmod(k, sub.shape[1])
    return WrinklednessPeak(r + r0, c + c0, float(sub[r, c]))


def select_grasps_wrinkledness(
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    *,
    X_WC: object | None = None,
    mask: NDArray[np.bool_] | None = None,
    params: WrinklednessParams | None = None,
) -> GraspResult:
    """Grasp points at the wrinkledness peaks (non-maximum suppressed), highest first; the
    approach is vertical (z = −up). ``score`` = wrinkledness / log n (∈ [0, 1]). Empty when
    there is no valid depth or the map is flat (max below ``flat_entropy``).

    Raises:
        ValueError: malformed inputs.
    """
    params = params or WrinklednessParams()
    t0 = time.perf_counter()
    points = depth_to_points(depth, intrinsics)
    H, W = points.shape[:2]
    valid = np.all(np.isfinite(points), axis=-1)
    if mask is not None:
        valid &= np.asarray(mask, dtype=bool)
    if not valid.any():
        maps = GraspMaps(np.full((H, W), np.nan, np.float32), np.zeros((H, W), bool),
                         np.zeros((H, W), bool), np.zeros((H, W), np.int16))
        return GraspResult.empty(METHOD, STATUS_EMPTY_INPUT,
                                 "no valid depth (inside the mask)", maps,
                                 {"total": time.perf_counter() - t0})
    ent = wrinkledness_from_points(points, params, valid)
    n = params.bins[0] * params.bins[1]
    score = (ent / math.log(n)).astype(np.float32)
    peak = float(np.nanmax(ent)) if np.isfinite(ent).any() else 0.0
    if peak < params.flat_entropy:
        maps = GraspMaps(score, np.zeros((H, W), bool), np.zeros((H, W), bool),
                         np.zeros((H, W), np.int16))
        return GraspResult.empty(METHOD, STATUS_FLAT,
                                 f"flat: wrinkledness at most {peak:.3f} nats", maps,
                                 {"total": time.perf_counter() - t0})
    filled = np.where(np.isfinite(ent), ent, -np.inf)
    local_max = ndimage.maximum_filter(filled, size=params.peak_separation_px, mode="nearest")
    peaks = np.argwhere((filled == local_max) & np.isfinite(ent) & (ent >= params.flat_entropy))
    peaks = peaks[np.argsort(-ent[peaks[:, 0], peaks[:, 1]])][: params.max_candidates]
    X = as_transform(X_WC)
    up = up_in_frame(X) if X_WC is not None else np.array([0.0, 0.0, -1.0])
    R = X[:3, :3] @ grasp_rotation(
        np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0]), up
    )
    labels = np.zeros((H, W), np.int16)
    candidates = []
    for k, (r, c) in enumerate(peaks):
        labels[max(0, r - 2) : r + 3, max(0, c - 2) : c + 3] = k + 1
        p = X[:3, :3] @ points[r, c] + X[:3, 3]
        candidates.append(GraspCandidate(p, R, float(score[r, c]), METHOD, (int(r), int(c))))
    maps = GraspMaps(score, np.zeros((H, W), bool), valid, labels)
    return GraspResult(tuple(candidates), METHOD, STATUS_OK, "", maps,
                       {"total": time.perf_counter() - t0})

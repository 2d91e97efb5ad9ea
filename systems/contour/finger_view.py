"""A back-lit finger-camera image of a flat cloth piece (Osawa, Kanou & Yamada 2014, §3.3).

The sensor model that stands in for rendering: a pinhole camera (Drake camera frame C: +x_C
image columns, +y_C image rows, +z_C optical axis) looks at a flat piece of cloth lying in a
plane in front of it, back-lit by the uniform panel: cloth pixels are dark (light transmitted
through the thread is weak, §3.3), panel pixels bright, plus Gaussian sensor noise. The
piece is a polygon in its own plane frame P (x_P, y_P in the plane, z_P its normal); a
straight side stays straight under a pinhole projection, so projecting the vertices and
filling the polygon is exact for a plane in front of the camera.

Used by the contour-tracing diagram (the cloth held flat in the hanging hand, seen from the
station's finger-camera pose) and by the contour benchmark; the tracer itself only ever
sees the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

PANEL_GRAY = 225  # the lit panel through the finger's glass (grey level)
CLOTH_GRAY = 40  # back-lit cloth


@dataclass(frozen=True)
class PinholeIntrinsics:
    """Pinhole intrinsics of the finger camera (pixels)."""

    width_px: int
    height_px: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width_px < 8 or self.height_px < 8:
            raise ValueError(f"PinholeIntrinsics: image {self.width_px}×{self.height_px} px "
                             "is too small")
        for name in ("fx", "fy"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"PinholeIntrinsics.{name} must be positive, got {v}")

    @classmethod
    def from_fov(cls, width_px: int, height_px: int, fov_x_rad: float, fov_y_rad: float
                 ) -> PinholeIntrinsics:
        """Drake's ``CameraConfig`` convention: focal = (size / 2) / tan(fov / 2), principal
        point at the image centre."""
        return cls(int(width_px), int(height_px),
                   0.5 * width_px / np.tan(0.5 * fov_x_rad),
                   0.5 * height_px / np.tan(0.5 * fov_y_rad),
                   0.5 * width_px - 0.5, 0.5 * height_px - 0.5)

    @classmethod
    def paper(cls) -> PinholeIntrinsics:
        """640 × 480 px imaging 97 × 47 mm at the 55 mm working distance (§3.1)."""
        return cls.from_fov(640, 480, 2 * np.arctan(0.0485 / 0.055),
                            2 * np.arctan(0.0235 / 0.055))


def render_flat_cloth(outline_P: NDArray, X_CP: NDArray, intrinsics: PinholeIntrinsics,
                      rng: np.random.Generator | None = None, noise_gray: float = 4.0
                      ) -> NDArray[np.uint8]:
    """The grey finger image (H × W uint8) of the cloth polygon ``outline_P`` ((n, 2) m, in
    the plane frame P) whose plane has pose ``X_CP`` (4 × 4) in the camera frame C.

    Raises ValueError when the polygon is malformed or any vertex is not in front of the
    camera (z_C ≤ 1 mm): the cloth cannot be behind the finger.
    """
    poly = np.asarray(outline_P, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
        raise ValueError(f"outline_P must be a finite (n ≥ 3, 2) polygon, got shape "
                         f"{poly.shape}")
    X = np.asarray(X_CP, dtype=float)
    if X.shape != (4, 4) or not np.all(np.isfinite(X)):
        raise ValueError(f"X_CP must be a finite 4×4 pose, got shape {X.shape}")
    p_C = poly @ X[:3, :2].T + X[:3, 3]
    if np.any(p_C[:, 2] <= 1e-3):
        raise ValueError("render_flat_cloth: part of the cloth is behind the camera")
    k = intrinsics
    u = k.fx * p_C[:, 0] / p_C[:, 2] + k.cx
    v = k.fy * p_C[:, 1] / p_C[:, 2] + k.cy
    # Keep the fixed-point coordinates of far vertices inside int32 (clip the polygon to a
    # generous box around the image first: a clipped polygon is the same inside the image).
    pix = _clip_polygon(np.stack([u, v], axis=1),
                        np.array([-4.0 * k.width_px, -4.0 * k.height_px]),
                        np.array([5.0 * k.width_px, 5.0 * k.height_px]))
    img = np.full((k.height_px, k.width_px), float(PANEL_GRAY))
    if len(pix) >= 3:
        mask = np.zeros(img.shape, np.uint8)
        cv2.fillPoly(mask, [np.round((pix + 0.5) * 16).astype(np.int32)], 1, shift=4)
        img[mask > 0] = CLOTH_GRAY
    if noise_gray > 0:
        rng = np.random.default_rng(0) if rng is None else rng
        img += rng.normal(0.0, noise_gray, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def _clip_polygon(p: NDArray, lo: NDArray, hi: NDArray) -> NDArray:
    """Sutherland–Hodgman clipping of polygon ``p`` to the box [lo, hi]."""
    out = p
    for axis in (0, 1):
        for bound, keep in ((lo[axis], lambda a, b: a >= b), (hi[axis], lambda a, b: a <= b)):
            if len(out) == 0:
                return out
            res = []
            for i in range(len(out)):
                a, b = out[i - 1], out[i]
                ina, inb = keep(a[axis], bound), keep(b[axis], bound)
                if inb:
                    if not ina:
                        res.append(a + (b - a) * (bound - a[axis]) / (b[axis] - a[axis]))
                    res.append(b)
                elif ina:
                    res.append(a + (b - a) * (bound - a[axis]) / (b[axis] - a[axis]))
            out = np.array(res).reshape(-1, 2)
    return out


def gray_to_rgba(gray: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """H × W grey → H × W × 4 RGBA (as ``ImageRgba8U.data``)."""
    return np.dstack([gray, gray, gray, np.full_like(gray, 255)])

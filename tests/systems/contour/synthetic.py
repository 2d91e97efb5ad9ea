"""Synthetic finger-camera images and traced outlines, built with OpenCV (test helpers)."""

from __future__ import annotations

import cv2
import numpy as np

from systems.contour.local_image import FingerCameraGeometry

BRIGHT, DARK = 225, 35  # lit panel, back-lit cloth (grey levels)


def rot(beta: float) -> np.ndarray:
    c, s = np.cos(beta), np.sin(beta)
    return np.array([[c, -s], [s, c]])


def world_to_c(poly_w: np.ndarray, origin: np.ndarray, beta: float) -> np.ndarray:
    """Points of a plane frame W (= Σ_c of the camera at the origin with β = 0) seen by a
    camera at ``origin`` turned by ``beta`` about z_c: R(β)^T (w − o)."""
    return (np.asarray(poly_w) - origin) @ rot(beta)


def render(cloth_c: np.ndarray, camera: FingerCameraGeometry, rng: np.random.Generator,
           noise: float = 6.0, rgba: bool = False) -> np.ndarray:
    """A finger image of the cloth polygon ``cloth_c`` (Σ_c metres): dark cloth on the
    bright panel, Gaussian noise of ``noise`` grey levels."""
    px = camera.c_to_px(np.asarray(cloth_c, float))  # [row, col]
    img = np.full((camera.height_px, camera.width_px), BRIGHT, np.float64)
    mask = np.zeros(img.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(px[:, ::-1] * 16).astype(np.int32)], 1, shift=4)
    img[mask > 0] = DARK
    img = np.clip(img + rng.normal(0.0, noise, img.shape), 0, 255).astype(np.uint8)
    if rgba:
        return np.dstack([img, img, img, np.full_like(img, 255)])
    return img


def render_rows(edge_row_of_col, camera: FingerCameraGeometry, rng: np.random.Generator,
                noise: float = 6.0) -> np.ndarray:
    """A finger image whose cloth fills every column from ``edge_row_of_col(col)`` (float,
    the edge's row at pixel centres) down to the bottom (fingertip) border."""
    H, W = camera.height_px, camera.width_px
    rows = np.arange(H)[:, None]
    edge = np.asarray(edge_row_of_col(np.arange(W, dtype=float)))[None, :]
    img = np.where(rows >= np.ceil(edge - 1e-9), DARK, BRIGHT).astype(np.float64)
    return np.clip(img + rng.normal(0.0, noise, img.shape), 0, 255).astype(np.uint8)


def half_plane_c(point_c, tilt_rad: float, size_m: float = 1.0) -> np.ndarray:
    """Cloth below (toward the fingertips, −x_c) the line through ``point_c`` whose
    direction is turned by ``tilt_rad`` from y_c toward x_c."""
    d = np.array([np.sin(tilt_rad), np.cos(tilt_rad)])
    n = np.array([np.cos(tilt_rad), -np.sin(tilt_rad)])  # toward the palm side
    p = np.asarray(point_c, float)
    return np.array([p - size_m * d, p + size_m * d, p + size_m * d - size_m * n,
                     p - size_m * d - size_m * n])


def traced_outline(vertices_m: np.ndarray, m_per_px: float, rotation_deg: float = 0.0,
                   pad_px: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Rasterise a polygon at ``m_per_px``, trace its border clockwise with OpenCV and
    return (contour points, vertices), both in pixels in the frame D (x right, y up)."""
    a = np.radians(rotation_deg)
    p = np.asarray(vertices_m, float) @ rot(a).T / m_per_px
    p = p - p.min(axis=0) + pad_px
    W, H = (p.max(axis=0) + pad_px).astype(int)
    img = np.zeros((H, W), np.uint8)
    cv2.fillPoly(img, [np.round(p * 16).astype(np.int32)], 255, shift=4)
    contours, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = max(contours, key=len)[::-1, 0, :].astype(float)  # clockwise on screen, (col, row)
    # Image (col, row) → D (x = col, y = −row); the polygon's vertices likewise.
    return np.stack([c[:, 0], -c[:, 1]], 1), np.stack([p[:, 0], -p[:, 1]], 1)


def triangle_460_330_330() -> np.ndarray:
    h = np.sqrt(0.33**2 - 0.23**2)
    return np.array([[0.0, 0.0], [0.23, h], [0.46, 0.0]])  # clockwise (y up)


def rectangle(w: float = 0.23, h: float = 0.215) -> np.ndarray:
    return np.array([[0.0, 0.0], [0.0, h], [w, h], [w, 0.0]])  # clockwise (y up)


def circle(d: float = 0.18, n: int = 720) -> np.ndarray:
    a = -np.linspace(0, 2 * np.pi, n, endpoint=False)  # clockwise
    return 0.5 * d * np.stack([np.cos(a), np.sin(a)], 1)

"""Synthetic scenes whose answers are known by construction: height fields seen from above
(orthographic organized grids, or pinhole depth images), a box bin, ridges ("wrinkles").

World frame: +z up, ground (table top) at z = 0. The camera sits at (0, 0, D) looking
straight down: ``X_WC`` = rotation of π about x, so x_C = x_W, y_C = −y_W, z_C = −z_W.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from systems.grasp.cloud import CameraIntrinsics

HeightFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

# The bin-picking scenario's Pico Flexx: 224 × 171, 62° × 45°.
PICO = CameraIntrinsics.from_fov(224, 171, 62.0, 45.0)


def X_WC(distance_m: float) -> np.ndarray:
    """Camera at height ``distance_m`` above the ground, looking down."""
    X = np.eye(4)
    X[:3, :3] = np.diag([1.0, -1.0, -1.0])
    X[2, 3] = distance_m
    return X


def world_to_camera(p_W: np.ndarray, distance_m: float) -> np.ndarray:
    X = X_WC(distance_m)
    return (p_W - X[:3, 3]) @ X[:3, :3]


@dataclass(frozen=True)
class Box:
    """An open box bin centred at the origin on the ground: outer size (x, y), wall
    thickness, height, bottom thickness. Its rim centreline corners are at
    ±(size/2 − wall/2)."""

    size_x: float = 0.55
    size_y: float = 0.40
    wall: float = 0.012
    height: float = 0.30
    bottom: float = 0.012
    yaw_rad: float = 0.0
    centre: tuple[float, float] = (0.0, 0.0)

    def local(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx, dy = x - self.centre[0], y - self.centre[1]
        return c * dx + s * dy, -s * dx + c * dy

    def inside(self, x, y, margin: float = 0.0):
        u, v = self.local(x, y)
        return (np.abs(u) < self.size_x / 2 - self.wall - margin) & (
            np.abs(v) < self.size_y / 2 - self.wall - margin
        )

    def height_fn(self, cloth: HeightFn | None = None) -> HeightFn:
        def h(x, y):
            u, v = self.local(x, y)
            outer = (np.abs(u) <= self.size_x / 2) & (np.abs(v) <= self.size_y / 2)
            inner = self.inside(x, y)
            out = np.where(outer, self.height, 0.0)
            floor = self.bottom + (cloth(x, y) if cloth is not None else 0.0)
            return np.where(inner, floor, out)

        return h

    def rim_corners_W(self) -> np.ndarray:
        a, b = self.size_x / 2 - self.wall / 2, self.size_y / 2 - self.wall / 2
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        local = np.array([[a, b], [-a, b], [-a, -b], [a, -b]])
        xy = local @ np.array([[c, s], [-s, c]]) + np.array(self.centre)
        return np.column_stack([xy, np.full(4, self.height)])


def ridge_fn(
    height: float, sigma: float, angle_rad: float, through=(0.0, 0.0), length: float | None = None
) -> HeightFn:
    """A Gaussian ridge ``height · exp(−d²/2σ²)``, d the distance from the line through
    ``through`` at ``angle_rad``; with ``length``, it fades out (smoothly) beyond ±length/2."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)

    def h(x, y):
        dx, dy = x - through[0], y - through[1]
        across = -s * dx + c * dy
        along = c * dx + s * dy
        out = height * np.exp(-0.5 * (across / sigma) ** 2)
        if length is not None:
            excess = np.maximum(np.abs(along) - length / 2, 0.0)
            out = out * np.exp(-0.5 * (excess / sigma) ** 2)
        return out

    return h


def grid_from_heights(
    h: HeightFn, *, half_x: float, half_y: float, spacing: float, distance_m: float,
    noise_m: float = 0.0, seed: int = 0,
) -> np.ndarray:
    """Orthographic organized grid (rows along −y_W, columns along x_W) in the camera frame."""
    xs = np.arange(-half_x, half_x + 1e-9, spacing)
    ys = np.arange(half_y, -half_y - 1e-9, -spacing)
    X, Y = np.meshgrid(xs, ys)
    Z = h(X, Y)
    if noise_m:
        Z = Z + np.random.default_rng(seed).normal(0.0, noise_m, Z.shape)
    p_W = np.stack([X, Y, Z], axis=-1)
    return world_to_camera(p_W, distance_m)


def render_depth(
    h: HeightFn, intrinsics: CameraIntrinsics, distance_m: float, *, z_min: float | None = None,
    z_max: float | None = None, step: float = 0.001,
) -> np.ndarray:
    """Pinhole depth image [m] (float32) of a height field by ray marching: the first depth
    along each pixel's ray where the ray is at or below the surface. NaN if none."""
    k = intrinsics
    v, u = np.mgrid[0 : k.height, 0 : k.width]
    rx = ((u - k.cx) / k.fx).ravel()
    ry = ((v - k.cy) / k.fy).ravel()
    z_min = z_min if z_min is not None else 0.05
    z_max = z_max if z_max is not None else distance_m + 0.05
    depth = np.full(rx.shape, np.nan)
    todo = np.arange(rx.size)
    for z in np.arange(z_min, z_max, step):
        if todo.size == 0:
            break
        xw, yw = z * rx[todo], -z * ry[todo]
        hit = distance_m - z <= h(xw, yw)
        depth[todo[hit]] = z
        todo = todo[~hit]
    return depth.reshape(k.height, k.width).astype(np.float32)

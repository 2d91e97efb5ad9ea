"""Synthetic clouds for the ironing tests: a floor, a board and a garment with ridges."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Ridge:
    """A wrinkle on the garment: a bump of ``height_m`` over the segment from ``start`` to
    ``end`` (garment-plane x, y in metres, relative to the garment centre), with a cross
    profile of ``width_m`` (Gaussian: σ = width / 4; tent: base width)."""

    start: tuple[float, float]
    end: tuple[float, float]
    height_m: float = 0.015
    width_m: float = 0.06
    kind: str = "gauss"

    def height(self, xy: np.ndarray) -> np.ndarray:
        a = np.asarray(self.start, float)
        b = np.asarray(self.end, float)
        ab = b - a
        t = np.clip(((xy - a) @ ab) / max(ab @ ab, 1e-12), 0.0, 1.0)
        s = np.linalg.norm(xy - (a + t[:, None] * ab), axis=1)
        if self.kind == "gauss":
            sigma = self.width_m / 4
            return self.height_m * np.exp(-0.5 * (s / sigma) ** 2)
        if self.kind == "tent":
            return self.height_m * np.clip(1.0 - 2.0 * s / self.width_m, 0.0, None)
        raise ValueError(self.kind)


@dataclass(frozen=True)
class Scene:
    points: np.ndarray
    colors: np.ndarray
    is_garment: np.ndarray
    board_z: float
    garment_center: np.ndarray


def grid_xy(size: tuple[float, float], spacing: float, center=(0.0, 0.0)) -> np.ndarray:
    nx = max(round(size[0] / spacing), 1)
    ny = max(round(size[1] / spacing), 1)
    x = (np.arange(nx) + 0.5) * spacing - size[0] / 2 + center[0]
    y = (np.arange(ny) + 0.5) * spacing - size[1] / 2 + center[1]
    gx, gy = np.meshgrid(x, y, indexing="xy")
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def garment_scene(
    *,
    ridges: tuple[Ridge, ...] = (),
    spacing: float = 0.004,
    board_size: tuple[float, float] = (0.9, 0.5),
    garment_size: tuple[float, float] | None = (0.5, 0.32),
    garment_center: tuple[float, float] = (0.05, 0.0),
    board_z: float = 0.85,
    thickness_m: float = 0.003,
    board_rgb: tuple[float, float, float] = (0.92, 0.92, 0.90),
    garment_rgb: tuple[float, float, float] = (0.12, 0.20, 0.60),
    floor: bool = True,
    noise_m: float = 0.0,
    color_noise: float = 0.02,
    seed: int = 0,
) -> Scene:
    """A floor (z = 0), a board (z = ``board_z``) and optionally a garment on it, seen from
    above: the board under the garment is hidden."""
    rng = np.random.default_rng(seed)
    parts, cols, garm = [], [], []
    board_xy = grid_xy(board_size, spacing)
    if garment_size is not None:
        g_xy = grid_xy(garment_size, spacing, garment_center)
        rel = g_xy - np.asarray(garment_center)
        z = board_z + thickness_m + sum((r.height(rel) for r in ridges), np.zeros(len(g_xy)))
        parts.append(np.c_[g_xy, z])
        cols.append(np.tile(garment_rgb, (len(g_xy), 1)))
        garm.append(np.ones(len(g_xy), bool))
        inside = np.all(np.abs(board_xy - np.asarray(garment_center))
                        < np.asarray(garment_size) / 2, axis=1)
        board_xy = board_xy[~inside]
    parts.append(np.c_[board_xy, np.full(len(board_xy), board_z)])
    cols.append(np.tile(board_rgb, (len(board_xy), 1)))
    garm.append(np.zeros(len(board_xy), bool))
    if floor:
        f_xy = grid_xy((2.0, 1.6), 0.012)
        parts.append(np.c_[f_xy, np.zeros(len(f_xy))])
        cols.append(np.tile((0.45, 0.35, 0.30), (len(f_xy), 1)))
        garm.append(np.zeros(len(f_xy), bool))
    pts = np.concatenate(parts)
    colors = np.concatenate(cols)
    if noise_m > 0:
        pts = pts + rng.normal(0.0, noise_m, pts.shape)
    if color_noise > 0:
        colors = np.clip(colors + rng.normal(0.0, color_noise, colors.shape), 0.0, 1.0)
    return Scene(pts, colors, np.concatenate(garm), board_z, np.asarray(garment_center))


def scene_height(xy: np.ndarray, *, ridges: tuple[Ridge, ...] = (),
                 board_size=(0.9, 0.5), garment_size=(0.5, 0.32), garment_center=(0.05, 0.0),
                 board_z: float = 0.85, thickness_m: float = 0.003
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Height z(x, y) of the scene of ``garment_scene`` seen from above, and a label per
    point (0 floor, 1 board, 2 garment)."""
    z = np.zeros(len(xy))
    label = np.zeros(len(xy), np.int64)
    on_board = np.all(np.abs(xy) < np.asarray(board_size) / 2, axis=1)
    z[on_board] = board_z
    label[on_board] = 1
    if garment_size is not None:
        rel = xy - np.asarray(garment_center)
        on_g = np.all(np.abs(rel) < np.asarray(garment_size) / 2, axis=1)
        z[on_g] = board_z + thickness_m + sum((r.height(rel[on_g]) for r in ridges),
                                              np.zeros(on_g.sum()))
        label[on_g] = 2
    return z, label


def render_top_down(height, *, width=320, height_px=240, f=300.0, camera_z=1.6,
                    iterations=40):
    """Depth image (metres) of a height field z = height(xy)[0] from a camera at
    (0, 0, camera_z) looking straight down, the labels of the hit points, X_WC and
    (width, height, f, cx, cy)."""
    cx, cy = (width - 1) / 2, (height_px - 1) / 2
    v, u = np.mgrid[0:height_px, 0:width]
    X_WC = np.eye(4)
    X_WC[:3, :3] = np.diag([1.0, -1.0, -1.0])
    X_WC[2, 3] = camera_z
    ray = np.stack([(u - cx) / f, -(v - cy) / f], axis=-1).reshape(-1, 2)  # xy per unit z
    depth = np.full(len(ray), camera_z - 0.85)
    for _ in range(iterations):
        z, label = height(ray * depth[:, None])
        depth = camera_z - z
    return depth.reshape(height_px, width), label.reshape(height_px, width), X_WC, (
        width, height_px, f, cx, cy)

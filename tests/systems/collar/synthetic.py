"""Procedural RGB-D scenes for the collar-detector tests: a cloth lying on a table, cluttered
with coloured, striped and noisy blobs and with smooth bumps and ridge-like folds in depth,
and one "collar": a patch with a fine high-contrast check texture on a raised ridge, at a
random place, in one of two orientations. The collar's box is known by construction.
"""

from __future__ import annotations

import math

import numpy as np

HW = (120, 160)
TABLE_M = 1.0  # camera to table [m]
COLLAR_SHAPES = ((26, 44), (44, 26))  # (h, w) px: lying across / along the image


def _stripes(hw, rng, k):
    yy, xx = np.mgrid[0 : hw[0], 0 : hw[1]]
    a = rng.uniform(0, np.pi)
    period = rng.uniform(6, 14) * k
    return 0.5 + 0.5 * np.sin(2 * np.pi * (xx * np.cos(a) + yy * np.sin(a)) / period)


def _ellipse(hw, rng, k):
    yy, xx = np.mgrid[0 : hw[0], 0 : hw[1]]
    cy, cx = rng.uniform(0, hw[0]), rng.uniform(0, hw[1])
    ry, rx = rng.uniform(6, 22) * k, rng.uniform(6, 22) * k
    return ((yy - cy) / ry) ** 2 + ((xx - cx) / rx) ** 2 <= 1.0


def make_scene(rng: np.random.Generator, with_collar: bool = True, holes: float = 0.01,
               hw: tuple[int, int] = HW):
    """(rgb uint8 (H, W, 3), depth float (H, W) m with NaN holes, boxes list); sizes scale
    with ``hw[0] / 120``."""
    H, W = hw
    k = H / HW[0]
    yy, xx = np.mgrid[0:H, 0:W]
    base = rng.uniform(40, 120, size=3)
    img = np.ones((H, W, 3)) * base + rng.normal(0, 6, (H, W, 3))
    height = np.zeros((H, W))  # above the table [m]
    # cloth: the whole view, 5 mm thick, with smooth bumps
    height += 0.005
    for _ in range(rng.integers(3, 6)):
        cy, cx, s = rng.uniform(0, H), rng.uniform(0, W), rng.uniform(10, 30) * k
        height += rng.uniform(0.003, 0.015) * np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2)
                                                      / (2 * s * s))
    # clutter: blobs of colour, stripes or noise
    for _ in range(rng.integers(4, 8)):
        m = _ellipse(hw, rng, k)
        kind = rng.integers(3)
        col = rng.uniform(0, 255, size=3)
        if kind == 0:
            img[m] = col
        elif kind == 1:
            img[m] = (_stripes(hw, rng, k)[..., None] * col)[m]
        else:
            img[m] = rng.uniform(0, 255, size=(int(m.sum()), 3))
    # folds without the collar's texture: straight ridges
    for _ in range(rng.integers(1, 3)):
        a = rng.uniform(0, np.pi)
        d = (xx - rng.uniform(0, W)) * np.sin(a) - (yy - rng.uniform(0, H)) * np.cos(a)
        height += rng.uniform(0.008, 0.02) * np.exp(-d * d / (2 * (rng.uniform(2, 4) * k) ** 2))
    boxes = []
    if with_collar:
        h, w = COLLAR_SHAPES[rng.integers(2)]
        h = math.floor(h * k * rng.uniform(0.9, 1.1) + 0.5)
        w = math.floor(w * k * rng.uniform(0.9, 1.1) + 0.5)
        r0 = int(rng.integers(4, H - h - 4))
        c0 = int(rng.integers(4, W - w - 4))
        sl = (slice(r0, r0 + h), slice(c0, c0 + w))
        cell = max(1, round(3 * k))
        check = ((yy // cell + xx // cell) % 2).astype(float)
        dark, light = rng.uniform(10, 40, 3), rng.uniform(200, 250, 3)
        img[sl] = (dark + check[..., None] * (light - dark))[sl]
        # a raised double layer with a ridge along its long axis
        ly, lx = yy - (r0 + h / 2), xx - (c0 + w / 2)
        across = ly if w > h else lx
        inside = np.zeros((H, W), bool)
        inside[sl] = True
        height[inside] += 0.008 + 0.015 * np.exp(-across[inside] ** 2 / (2 * (3.0 * k) ** 2))
        boxes.append((r0, r0 + h, c0, c0 + w))
    depth = TABLE_M - height + rng.normal(0, 0.0008, (H, W))
    depth[rng.random((H, W)) < holes] = np.nan
    rgb = np.clip(img, 0, 255).astype(np.uint8)
    return rgb, depth, boxes


def make_set(seed: int, n: int, hw: tuple[int, int] = HW):
    rng = np.random.default_rng(seed)
    return [make_scene(rng, hw=hw) for _ in range(n)]

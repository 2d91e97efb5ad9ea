"""Checks of the detector's image inputs: an RGB image, a depth image in metres of the same
size (NaN where the sensor gave no return), and an optional cloth mask (the paper assumes the
cloth is segmented, §II)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def check_rgb(rgb: ArrayLike, name: str = "rgb") -> NDArray[np.uint8]:
    """An (H, W, 3) uint8 image, H, W ≥ 1.

    Raises:
        ValueError: another shape or dtype, or an empty image (the message names ``name``).
    """
    arr = np.asarray(rgb)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"{name} must be an (H, W, 3) colour image, got shape {arr.shape}")
    if arr.dtype != np.uint8:
        raise ValueError(f"{name} must be uint8, got {arr.dtype}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name} is empty: shape {arr.shape}")
    return arr


def check_depth(depth: ArrayLike, shape_hw: tuple[int, int],
                name: str = "depth") -> NDArray[np.float64]:
    """A float (H, W) depth image [m] of the RGB image's size, as float64 with every
    non-finite or non-positive value set to NaN ("no return").

    Raises:
        ValueError: another shape, or a non-float dtype (an integer image is most likely in
            millimetres; convert it: ``depth_mm / 1000.0``).
    """
    arr = np.asarray(depth)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if arr.ndim != 2:
        raise ValueError(f"{name} must be an (H, W) image, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.floating):
        raise ValueError(f"{name} must be float metres, got {arr.dtype} (integer depth is "
                         "usually millimetres: pass depth_mm / 1000.0)")
    if arr.shape != tuple(shape_hw):
        raise ValueError(f"{name} has shape {arr.shape}, the rgb image {tuple(shape_hw)}")
    z = arr.astype(np.float64)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(z) & (z > 0), z, np.nan)


def check_mask(mask: ArrayLike | None, shape_hw: tuple[int, int],
               name: str = "mask") -> NDArray[np.bool_] | None:
    """None, or an (H, W) boolean mask of the image's size.

    Raises:
        ValueError: another shape.
    """
    if mask is None:
        return None
    arr = np.asarray(mask)
    if arr.shape != tuple(shape_hw):
        raise ValueError(f"{name} has shape {arr.shape}, the rgb image {tuple(shape_hw)}")
    return arr.astype(bool)

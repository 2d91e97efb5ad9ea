"""PNG pictures of a station's camera ports (colour, depth and label images)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from pydrake.systems.framework import Context, Diagram


def depth_to_colormap(depth_m: np.ndarray) -> np.ndarray:
    """A BGR picture of a depth image: near = warm, far = cool, no return = black."""
    depth = np.asarray(depth_m, dtype=np.float32).squeeze(-1) if depth_m.ndim == 3 else depth_m
    valid = np.isfinite(depth) & (depth > 0)
    picture = np.zeros((*depth.shape, 3), dtype=np.uint8)
    if valid.any():
        lo, hi = np.percentile(depth[valid], [1, 99])
        scaled = np.clip(np.nan_to_num((depth - lo) / max(hi - lo, 1e-6), nan=1.0), 0, 1)
        gray = (255 * (1 - scaled)).astype(np.uint8)
        picture = cv2.applyColorMap(gray, cv2.COLORMAP_TURBO)
        picture[~valid] = 0
    return picture


def label_to_colors(labels: np.ndarray) -> np.ndarray:
    """A BGR picture of a label image: one hashed colour per label, black for none."""
    labels = np.asarray(labels).squeeze(-1) if labels.ndim == 3 else np.asarray(labels)
    value = labels.astype(np.int64)
    rng = np.random.default_rng(0)
    palette = rng.integers(40, 256, size=(1024, 3), dtype=np.uint8)
    picture = palette[np.mod(value, 1024)]
    picture[value >= 32765] = 0  # Drake's reserved labels (empty, do-not-render, unspecified)
    picture[value < 0] = 0
    return picture


def write_camera_pictures(station: Diagram, station_context: Context, out_dir: Path) -> list[Path]:
    """Writes ``{camera}_rgb.png``, ``_depth.png``, ``_label.png`` for each exported image."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for i in range(station.num_output_ports()):
        port = station.get_output_port(i)
        name = port.get_name()
        camera, _, signal = name.rpartition(".")
        if signal not in ("rgb_image", "depth_image", "label_image"):
            continue
        data = np.array(port.Eval(station_context).data, copy=True)
        if signal == "rgb_image":
            picture = cv2.cvtColor(data[..., :3], cv2.COLOR_RGB2BGR)
        elif signal == "depth_image":
            picture = depth_to_colormap(data)
        else:
            picture = label_to_colors(data)
        path = out_dir / f"{camera}_{signal.removesuffix('_image')}.png"
        cv2.imwrite(str(path), picture)
        written.append(path)
    return written

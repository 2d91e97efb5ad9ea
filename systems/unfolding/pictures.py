"""Diagnostic pictures of the unfolding planner, like the paper's Figs. 2–4, as BGR arrays.

They are drawn over the height map (the paper draws over the RGB image, which a depth-only
pipeline does not have), enlarged by an integer ``scale`` so that thin lines stay visible: a
map pixel ``[row, col]`` is drawn at picture (x, y) = ((col + 0.5) · scale, (row + 0.5) ·
scale).

* :func:`segmentation_picture` (Fig. 2): height map in grey, the segmentation mask with
  alpha 0.5, the approximated polygon (fold candidates) in red, its vertices as dots;
* :func:`clusters_picture` (Fig. 3): the clustered depth image D, high regions purple, low
  ones black (as in Fig. 3), watershed region borders in grey, the highest region in yellow;
* :func:`paths_picture` (Fig. 4): D with alpha 0.5, valid candidate paths green, invalid ones
  thin red, each valid path's bumpiness, the fold edge cyan and the unfolding direction as a
  blue arrow from the pick to the place point.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

PICTURE_NAMES = ("segmentation", "clusters", "paths")
PURPLE = np.array([200.0, 40.0, 160.0])  # BGR
GREEN, RED, BLUE, CYAN, YELLOW = (0, 200, 0), (0, 0, 230), (255, 80, 0), (230, 230, 0), (0, 230,
                                                                                        255)


def picture_scale(shape: tuple[int, int], target_px: int = 480) -> int:
    """The integer enlargement that brings the map's longer side to about ``target_px``."""
    return max(1, int(np.ceil(target_px / max(1, max(shape)))))


def _xy(rc, scale: int) -> tuple[int, int]:
    return (round((rc[1] + 0.5) * scale), round((rc[0] + 0.5) * scale))


def _enlarge(image: np.ndarray, scale: int) -> np.ndarray:
    return cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def _grey(height: np.ndarray, mask: np.ndarray) -> np.ndarray:
    finite = np.isfinite(height)
    out = np.zeros(height.shape, np.uint8)
    if finite.any():
        lo, hi = np.nanmin(height), np.nanmax(height)
        out[finite] = (60 + 195 * (height[finite] - lo) / max(hi - lo, 1e-9)).astype(np.uint8)
    out[~mask & ~finite] = 30
    return cv2.cvtColor(out, cv2.COLOR_GRAY2BGR)


def _polygon(picture: np.ndarray, polygon: np.ndarray, scale: int, colour=RED) -> None:
    if len(polygon) >= 2:
        pts = np.array([_xy(v, scale) for v in polygon], np.int32)
        cv2.polylines(picture, [pts], True, colour, 2, cv2.LINE_AA)
        for p in pts:
            cv2.circle(picture, tuple(int(v) for v in p), 4, colour, -1, cv2.LINE_AA)


def segmentation_picture(height: np.ndarray, mask: np.ndarray, polygon: np.ndarray
                         ) -> np.ndarray:
    """Fig. 2: the height map, the mask (alpha 0.5) and the approximated polygon."""
    scale = picture_scale(height.shape)
    base = _grey(height, mask).astype(np.float64)
    tint = np.zeros_like(base)
    tint[mask] = (255, 120, 0)
    base[mask] = 0.5 * base[mask] + 0.5 * tint[mask]
    picture = _enlarge(base.astype(np.uint8), scale)
    _polygon(picture, polygon, scale)
    return picture


def _clusters_base(D: np.ndarray, labels: np.ndarray) -> np.ndarray:
    finite = np.isfinite(D)
    out = np.full((*D.shape, 3), 40.0)
    if finite.any():
        lo, hi = np.nanmin(D), np.nanmax(D)
        t = (D[finite] - lo) / max(hi - lo, 1e-9)
        out[finite] = t[:, None] * PURPLE
    return out.astype(np.uint8)


def _region_borders(picture: np.ndarray, labels: np.ndarray, scale: int, label: int | None,
                    colour, thickness: int) -> None:
    ids = [label] if label is not None else [k for k in np.unique(labels) if k > 0]
    for k in ids:
        region = (labels == k).astype(np.uint8)
        contours, _ = cv2.findContours(region, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for c in contours:
            pts = ((c[:, 0, :].astype(np.float64) + 0.5) * scale).astype(np.int32)
            cv2.polylines(picture, [pts], True, colour, thickness, cv2.LINE_AA)


def clusters_picture(D: np.ndarray, labels: np.ndarray, top: int) -> np.ndarray:
    """Fig. 3: D (high = purple, low = black), region borders, the highest region."""
    scale = picture_scale(D.shape)
    picture = _enlarge(_clusters_base(D, labels), scale)
    _region_borders(picture, labels, scale, None, (110, 110, 110), 1)
    if top > 0:
        _region_borders(picture, labels, scale, top, YELLOW, 2)
    return picture


def paths_picture(D: np.ndarray, labels: np.ndarray, polygon: np.ndarray, paths: list,
                  chosen: int | None, pick: np.ndarray | None, place: np.ndarray | None
                  ) -> np.ndarray:
    """Fig. 4: D (alpha 0.5), candidate paths (valid green, invalid red) with their
    bumpiness, the fold edge (cyan) and the pick → place arrow (blue). The map is padded
    (and everything shifted) so that a place point beyond it stays in the picture."""
    if place is not None and np.all(np.isfinite(place)):
        pad_lo = np.maximum(0, np.ceil(4 - place)).astype(int)
        pad_hi = np.maximum(0, np.ceil(place + 5 - np.array(D.shape))).astype(int)
        if pad_lo.any() or pad_hi.any():
            widths = ((pad_lo[0], pad_hi[0]), (pad_lo[1], pad_hi[1]))
            D = np.pad(D, widths, constant_values=np.nan)
            labels = np.pad(labels, widths)
            shift = pad_lo.astype(np.float64)
            polygon = polygon + shift
            paths = [replace(q, start=q.start + shift, end=q.end + shift) for q in paths]
            pick, place = pick + shift, place + shift
    scale = picture_scale(D.shape)
    base = _clusters_base(D, labels).astype(np.float64)
    picture = _enlarge((0.5 * base + 0.5 * 255).astype(np.uint8), scale)
    _polygon(picture, polygon, scale, (90, 90, 90))
    for p in paths:
        if p.valid:
            cv2.line(picture, _xy(p.start, scale), _xy(p.end, scale), GREEN, 2, cv2.LINE_AA)
            cv2.putText(picture, f"B={1000 * p.B:.0f}mm", _xy(p.end, scale),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 90, 0), 1, cv2.LINE_AA)
        else:
            cv2.line(picture, _xy(p.start, scale), _xy(p.end, scale), RED, 1, cv2.LINE_AA)
    if chosen is not None:
        k = paths[chosen].edge
        a, b = polygon[k], polygon[(k + 1) % len(polygon)]
        cv2.line(picture, _xy(a, scale), _xy(b, scale), CYAN, 4, cv2.LINE_AA)
    if pick is not None and place is not None:
        cv2.arrowedLine(picture, _xy(pick, scale), _xy(place, scale), BLUE, 3, cv2.LINE_AA,
                        tipLength=0.08)
        cv2.circle(picture, _xy(pick, scale), 6, BLUE, -1, cv2.LINE_AA)
    if paths:
        cv2.circle(picture, _xy(paths[0].start, scale), 5, (0, 0, 0), -1, cv2.LINE_AA)
    return picture


def write_pictures(plan, out_dir: str | Path, prefix: str = "") -> list[Path]:
    """Writes the plan's pictures that exist as ``{prefix}{name}.png`` (names in
    ``PICTURE_NAMES``) into ``out_dir``; returns the paths written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in PICTURE_NAMES:
        image = getattr(plan, f"{name}_image")
        if image is None or image.size == 0:
            continue
        path = out / f"{prefix}{name}.png"
        if not cv2.imwrite(str(path), image):
            raise OSError(f"could not write {path}")
        written.append(path)
    return written

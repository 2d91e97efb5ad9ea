"""Projection of per-point values onto the garment plane and the 2-D mask stages (§4.1).

* ``project_to_plane``: z-buffer projection (the paper's z-buffering) of the garment points
  onto the garment plane, in square cells (5 mm): each cell keeps the point highest above the
  plane, so a per-point descriptor becomes an image and occupancy becomes the segmentation
  mask.
* ``close_garment_mask``: closing of the mask with an erosion larger than the dilation
  (structuring element 11), which fills the gaps of the discretisation and drops the
  garment's outer border (always curved over the board's edge).
* ``wrinkle_band``: eq. 8, wrinkle(x) = 1 if L_t < WiLD(x) < H_t, else 0, inside the mask.
* ``largest_region`` and ``contour_distance``: the candidate region of largest area, and the
  distance of every pixel to the garment's outer contour.

Pixel convention: ``[row, col]``; columns grow along the plane axis u, rows grow against the
plane axis v, so an image drawn with row 0 at the top is a view from above (``normal`` up)
with u to the right and v up.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class ProjectionParams:
    """Parameters of the projection and mask stages (§4.1, §5.2)."""

    cell_m: float = 0.005  # z-buffer cell of the projection onto the garment plane (5 mm)
    dilation_px: int = 5  # ours: dilation of the closing (paper: smaller than the erosion)
    erosion_px: int = 11  # erosion structuring element size of the closing (§5.2)
    wild_low: float = 0.4  # L_t in eq. 8
    wild_high: float = 0.95  # H_t in eq. 8
    min_region_px: int = 1  # ours: candidate regions smaller than this are ignored

    def __post_init__(self) -> None:
        if not self.cell_m > 0:
            raise ValueError(f"cell_m must be positive, got {self.cell_m}")
        if self.dilation_px < 1 or self.erosion_px < 1:
            raise ValueError("structuring element sizes must be ≥ 1 pixel")
        if not self.wild_low < self.wild_high:
            raise ValueError(f"eq. 8 needs L_t < H_t, got {self.wild_low}, {self.wild_high}")
        if self.min_region_px < 1:
            raise ValueError("min_region_px must be ≥ 1")


@dataclass(frozen=True)
class PlaneProjection:
    """A z-buffer projection of N points onto a plane.

    The plane is ``origin + a·u + b·v`` with unit normal ``normal`` (u, v, normal
    right-handed); cell (row, col) covers a ∈ [a0 + col·h, a0 + (col+1)·h) and b ∈
    (b0 − (row+1)·h, b0 − row·h] with h = ``cell_m``, (a0, b0) = ``corner_ab``. ``winner``
    (H, W) holds the index of the point kept in each cell (the highest above the plane), −1
    where no point fell; ``height`` (H, W) its height above the plane (NaN where empty);
    ``point_pixel`` (N, 2) the [row, col] of every point.
    """

    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    normal: np.ndarray
    corner_ab: np.ndarray
    cell_m: float
    winner: np.ndarray
    height: np.ndarray
    point_pixel: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.winner.shape

    @property
    def occupancy(self) -> np.ndarray:
        """The segmentation mask: True where a point fell in the cell."""
        return self.winner >= 0

    def image_of(self, values: np.ndarray, fill: float = np.nan) -> np.ndarray:
        """A per-point value (N,) as an image: the z-buffer winner's value per cell."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (len(self.point_pixel),):
            raise ValueError(f"values must have shape ({len(self.point_pixel)},), "
                             f"got {values.shape}")
        img = np.full(self.shape, fill, dtype=np.float64)
        occ = self.winner >= 0
        img[occ] = values[self.winner[occ]]
        return img

    def world_to_pixel(self, p_W: np.ndarray) -> np.ndarray:
        """[row, col] (float, cell units, cell centres at integers) of world points (K, 3)."""
        d = np.asarray(p_W, dtype=np.float64).reshape(-1, 3) - self.origin
        col = (d @ self.u - self.corner_ab[0]) / self.cell_m - 0.5
        row = (self.corner_ab[1] - d @ self.v) / self.cell_m - 0.5
        return np.stack([row, col], axis=1)

    def pixel_to_world(self, pixels: np.ndarray, heights: np.ndarray | None = None
                       ) -> np.ndarray:
        """World points (K, 3) at the centres of cells [row, col] (K, 2), ``heights`` (K,)
        above the plane (0 when None)."""
        px = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        a = self.corner_ab[0] + (px[:, 1] + 0.5) * self.cell_m
        b = self.corner_ab[1] - (px[:, 0] + 0.5) * self.cell_m
        h = np.zeros(len(px)) if heights is None else np.asarray(heights, float).reshape(-1)
        return self.origin + np.outer(a, self.u) + np.outer(b, self.v) + np.outer(h,
                                                                                  self.normal)


def plane_axes(normal: np.ndarray, u_hint: np.ndarray = (1.0, 0.0, 0.0)
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A right-handed frame (u, v, n) of the plane with unit normal n: u is ``u_hint``
    projected onto the plane (world Y if the hint is parallel to n), v = n × u."""
    n = np.asarray(normal, dtype=np.float64).reshape(3)
    if not np.linalg.norm(n) > 0:
        raise ValueError("plane normal must be non-zero")
    n = n / np.linalg.norm(n)
    u = np.asarray(u_hint, dtype=np.float64).reshape(3)
    u = u - (u @ n) * n
    if np.linalg.norm(u) < 1e-6:
        u = np.array([0.0, 1.0, 0.0]) - n[1] * n
    u = u / np.linalg.norm(u)
    return u, np.cross(n, u), n


def project_to_plane(points: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                     cell_m: float = 0.005, margin_px: int = 0,
                     u_hint: np.ndarray = (1.0, 0.0, 0.0)) -> PlaneProjection:
    """Z-buffer projection of finite (N ≥ 1, 3) ``points`` onto the plane through
    ``origin`` with normal ``normal``, in cells of ``cell_m``; ``margin_px`` empty cells
    are added around the points' bounding box."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
        raise ValueError(f"project_to_plane needs (N ≥ 1, 3) points, got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points contain NaN or inf; drop them first")
    if not cell_m > 0:
        raise ValueError(f"cell_m must be positive, got {cell_m}")
    origin = np.asarray(origin, dtype=np.float64).reshape(3)
    u, v, n = plane_axes(normal, u_hint)
    d = pts - origin
    a, b, h = d @ u, d @ v, d @ n
    a0 = a.min() - margin_px * cell_m
    b0 = b.max() + margin_px * cell_m
    col = np.floor((a - a0) / cell_m).astype(np.int64)
    row = np.floor((b0 - b) / cell_m).astype(np.int64)
    n_rows = int(row.max()) + 1 + margin_px
    n_cols = int(col.max()) + 1 + margin_px
    if n_rows * n_cols > 50_000_000:
        raise ValueError(f"projection of {n_rows}×{n_cols} cells is too large: is the "
                         f"cloud segmented, and cell_m ({cell_m} m) right?")
    flat = row * n_cols + col
    # z-buffer: in each cell the point highest above the plane wins.
    order = np.lexsort((-h, flat))
    first = np.ones(len(order), dtype=bool)
    first[1:] = flat[order][1:] != flat[order][:-1]
    winners = order[first]
    winner = np.full(n_rows * n_cols, -1, dtype=np.int64)
    winner[flat[winners]] = winners
    winner = winner.reshape(n_rows, n_cols)
    height = np.full((n_rows, n_cols), np.nan)
    occ = winner >= 0
    height[occ] = h[winner[occ]]
    return PlaneProjection(origin, u, v, n, np.array([a0, b0]), float(cell_m), winner,
                           height, np.stack([row, col], axis=1))


def _disk(size_px: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size_px, size_px))


def close_garment_mask(mask: np.ndarray, dilation_px: int = 5, erosion_px: int = 11
                       ) -> np.ndarray:
    """Dilation by a disk of ``dilation_px`` then erosion by a disk of ``erosion_px``
    (§4.1: a closing whose erosion is larger than its dilation, removing the outer border of
    the garment as well as the gaps). Pixels outside the image count as background."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"mask must be 2-D, got shape {m.shape}")
    pad = dilation_px + erosion_px
    img = np.pad(m, pad).astype(np.uint8)
    img = cv2.dilate(img, _disk(dilation_px))
    img = cv2.erode(img, _disk(erosion_px), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return img[pad:-pad, pad:-pad].astype(bool)


def wrinkle_band(descriptor: np.ndarray, mask: np.ndarray, low: float = 0.4,
                 high: float = 0.95) -> np.ndarray:
    """Eq. 8 inside ``mask``: True where low < descriptor < high (NaN → False)."""
    d = np.asarray(descriptor, dtype=np.float64)
    m = np.asarray(mask, dtype=bool)
    if d.shape != m.shape:
        raise ValueError(f"descriptor {d.shape} and mask {m.shape} differ in shape")
    with np.errstate(invalid="ignore"):
        return m & (d > low) & (d < high)


_EIGHT = np.ones((3, 3), dtype=bool)


def label_regions(mask: np.ndarray, min_region_px: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """8-connected regions of ``mask`` with at least ``min_region_px`` pixels: a label
    image (0 = none, regions numbered by decreasing area) and the areas (descending)."""
    labels, n = ndimage.label(np.asarray(mask, dtype=bool), structure=_EIGHT)
    if n == 0:
        return labels, np.zeros(0, np.int64)
    areas = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    order = np.argsort(-areas, kind="stable")
    keep = order[areas[order] >= min_region_px]
    relabel = np.zeros(n + 1, dtype=np.int64)
    relabel[keep + 1] = np.arange(1, len(keep) + 1)
    return relabel[labels], areas[keep]


def largest_region(mask: np.ndarray, min_region_px: int = 1) -> np.ndarray:
    """The 8-connected region of largest area (ties: the first in raster order), or an
    all-False mask when none has ``min_region_px`` pixels."""
    labels, areas = label_regions(mask, min_region_px)
    return labels == 1 if len(areas) else np.zeros_like(labels, dtype=bool)


def contour_distance(garment_mask: np.ndarray) -> np.ndarray:
    """Distance in pixels from every pixel to the garment's outer contour: the Euclidean
    distance to the nearest pixel outside the hole-filled mask (0 outside it)."""
    filled = ndimage.binary_fill_holes(np.asarray(garment_mask, dtype=bool))
    return ndimage.distance_transform_edt(np.pad(filled, 1))[1:-1, 1:-1]

"""Local contour image processing: Osawa, Kanou & Yamada 2014, §3.3 (and Fig. 3).

The finger camera looks through the tracing hand's moving finger at the cloth edge, which is
back-lit by the uniformly lit panel on the fixed finger: cloth is dark, the panel bright.
From one image this module computes

1. the Otsu ("discriminant analysis") threshold and the binary image, cloth = dark;
2. the labelled regions, keeping the largest (noise removal, §3.3);
3. the clockwise border of that region between cloth and panel, as the pixel row
   p_1 … p_m and its 8-direction Freeman chain code;
4. P_k and P_m, where the contour meets the two ends of the y_c axis (eq. 2, Fig. 3);
5. the grip depth g_h, the distance from the contour on the hand's Z_h axis to the
   fingertips (§3.2, eq. 1).

Image and frame conventions (the station's ``tracing_gripper::finger_camera``; Drake camera
frame C: +x_C along image columns, +y_C along image rows, +z_C the optical axis):

* The fingertips lie beyond the **bottom** border of the image (+y_C, larger row); the palm is
  toward the top. Cloth pinched by the hand therefore enters the image from the bottom and
  its edge runs across the image from left to right; the lit panel is above it.
* The paper's camera frame Σ_c has x_c along the grip depth (from the fingertips toward the
  palm) and y_c along the tracing direction: (x_c, y_c, z_c) = (−y_C, +x_C, +z_C), a
  right-handed frame rotated −90° about the optical axis from C. A pixel (row, col) lies at
  ^c x = (c_row − row)·s_row, ^c y = (col − c_col)·s_col, with (c_row, c_col) the image centre.
* Clockwise border following (as the image is displayed) walks the top of a cloth region
  from left to right, so P_k is at the left end of the y_c axis and P_m at the right end:
  tracing moves the hand along +y_c = +x_C.
* The y_c axis ends are inset by ``axis_margin_px`` from the image's left and right borders,
  so that P_k and P_m lie on the cloth–panel border rather than on the image frame, and so
  that p_m^{j−1} = p_k^j holds pixel-exactly after a motion 2 (see ``tracing_law``).
* The grip depth is measured on the image column of the hand's Z_h axis (default the centre
  column): g_h = ^c x + fingertip_offset_m, the fingertip line lying at ^c x = −offset.
* The contour pixel row p_1 … p_m is the longest run of the region's border that does not
  touch the image frame.
* Freeman codes: code c steps (dx, dy) = (cos 45°c, sin 45°c) rounded, with x to the right
  (+col) and y up (−row), i.e. 0 = east, 2 = up (toward the palm), 4 = west, 6 = down.

Inputs that are normal rather than errors (an image with no cloth, cloth filling the whole
view, NaN pixels, an empty array) give ``LocalContour.lost(reason)``; malformed arguments
(wrong rank, channel count, dtype, size) raise ``ValueError`` naming the argument.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

Edge = Literal["left", "right", "top", "bottom", "none"]

#: Freeman code → step (dx, dy): x to the right (+col), y up (−row).
FREEMAN_STEPS_XY: NDArray[np.int64] = np.array(
    [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]], dtype=np.int64
)
FREEMAN_STEPS_XY.setflags(write=False)

# (drow + 1) * 3 + (dcol + 1) → Freeman code; 255 marks a non-neighbour step.
_CODE_LUT = np.full(9, 255, dtype=np.uint8)
for _code, (_dx, _dy) in enumerate(FREEMAN_STEPS_XY):
    _CODE_LUT[(-_dy + 1) * 3 + (_dx + 1)] = _code
_CODE_LUT.setflags(write=False)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class FingerCameraGeometry:
    """Finger camera and hand geometry (§3.1), for pixel → metre conversion.

    The paper's numbers disagree with each other: a 97 × 47 mm field on 640 × 480 px is
    0.152 × 0.098 mm/px, not the stated 0.075 mm resolution. The defaults use the stated
    0.075 mm/px on both axes; ``from_field_of_view()`` gives the scale of a camera that
    images the 97 × 47 mm field (what the station's finger camera renders).
    """

    width_px: int = 640  # §3.1: 640 × 480 px CMOS sensor
    height_px: int = 480  # §3.1
    field_x_m: float = 0.097  # §3.1: 97 mm shooting range along the image columns (y_c)
    field_y_m: float = 0.047  # §3.1: 47 mm shooting range along the image rows (x_c)
    working_distance_m: float = 0.055  # WD, §3.1 and eq. 10 (hand closed)
    m_per_px_col: float = 0.075e-3  # §3.1 "resolution 0.075 mm", along y_c (columns)
    m_per_px_row: float = 0.075e-3  # §3.1 "resolution 0.075 mm", along x_c (rows)
    # Ours (the paper gives no figure): the fingertip line lies this far from the optical
    # axis toward +y_C (image bottom), at ^c x = −fingertip_offset_m, so that the paper's
    # g_h^ref = 25 mm puts the edge on the optical axis. (The station's tracing_gripper has
    # its fingertips 40.5 mm from the axis.)
    fingertip_offset_m: float = 0.025
    # Column where the hand's Z_h axis crosses the image (g_h is measured there, §3.2);
    # None = the centre column (the station's pinch point is on the optical axis).
    grip_axis_col_px: float | None = None

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            if int(getattr(self, name)) < 8:
                raise ValueError(f"FingerCameraGeometry.{name} must be ≥ 8, got "
                                 f"{getattr(self, name)}")
        for name in ("field_x_m", "field_y_m", "working_distance_m", "m_per_px_col",
                     "m_per_px_row"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"FingerCameraGeometry.{name} must be positive, got {v}")
        if not np.isfinite(self.fingertip_offset_m):
            raise ValueError("FingerCameraGeometry.fingertip_offset_m must be finite")
        if self.grip_axis_col_px is not None and not (
            0 <= self.grip_axis_col_px <= self.width_px - 1
        ):
            raise ValueError(f"FingerCameraGeometry.grip_axis_col_px = "
                             f"{self.grip_axis_col_px} is outside the image width")

    @classmethod
    def from_field_of_view(cls, **fields: float) -> FingerCameraGeometry:
        """The geometry whose scale is field / pixels (0.152 × 0.098 mm/px with the paper's
        field), as the station's finger camera renders it; ``fields`` override the other
        defaults (the scale is always derived)."""
        g = cls(**fields)  # type: ignore[arg-type]
        return replace(g, m_per_px_col=g.field_x_m / g.width_px,
                       m_per_px_row=g.field_y_m / g.height_px)

    @property
    def centre_rc(self) -> tuple[float, float]:
        """Image centre (row, col) = where the optical axis pierces the image."""
        return (self.height_px - 1) / 2.0, (self.width_px - 1) / 2.0

    @property
    def grip_axis_col(self) -> int:
        """Integer column of the Z_h axis."""
        c = self.centre_rc[1] if self.grip_axis_col_px is None else self.grip_axis_col_px
        return round(c)

    def px_to_c(self, rc: NDArray) -> NDArray[np.float64]:
        """Pixels [row, col] (…, 2) → Σ_c coordinates [^c x, ^c y] (m)."""
        rc = np.asarray(rc, dtype=np.float64)
        r0, c0 = self.centre_rc
        return np.stack([(r0 - rc[..., 0]) * self.m_per_px_row,
                         (rc[..., 1] - c0) * self.m_per_px_col], axis=-1)

    def c_to_px(self, xy_c: NDArray) -> NDArray[np.float64]:
        """Σ_c coordinates [^c x, ^c y] (m) → pixels [row, col] (float)."""
        xy_c = np.asarray(xy_c, dtype=np.float64)
        r0, c0 = self.centre_rc
        return np.stack([r0 - xy_c[..., 0] / self.m_per_px_row,
                         c0 + xy_c[..., 1] / self.m_per_px_col], axis=-1)

    def grip_depth_of_row(self, row: float) -> float:
        """g_h (m) of a contour pixel in ``row``: its distance to the fingertip line (§3.2)."""
        return float((self.centre_rc[0] - row) * self.m_per_px_row + self.fingertip_offset_m)


@dataclass(frozen=True)
class LocalImageParams:
    """Parameters of the local contour image processing (§3.3)."""

    camera: FingerCameraGeometry = field(default_factory=FingerCameraGeometry)
    # Ours: the Otsu classes' mean grey levels must differ by this much, otherwise the image
    # is uniform (no cloth, or cloth over the whole view) and Otsu would split noise.
    min_contrast_gray: float = 40.0
    # Ours: a uniform image brighter than this mean is "no cloth", darker is "cloth fills".
    uniform_bright_gray: float = 128.0
    # Ours: the largest dark region must cover at least this many pixels to be cloth.
    min_region_area_px: int = 400
    # Ours: the y_c axis ends (P_k, P_m) are this far in from the left and right borders.
    # Larger values shorten motion 2's step (a wide field on a tight curve needs that).
    axis_margin_px: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.camera, FingerCameraGeometry):
            raise ValueError("LocalImageParams.camera must be a FingerCameraGeometry")
        if not (self.min_contrast_gray >= 0):
            raise ValueError(f"LocalImageParams.min_contrast_gray must be ≥ 0, got "
                             f"{self.min_contrast_gray}")
        if self.min_region_area_px < 1:
            raise ValueError(f"LocalImageParams.min_region_area_px must be ≥ 1, got "
                             f"{self.min_region_area_px}")
        if not (2 <= self.axis_margin_px <= self.camera.width_px // 2 - 16):
            raise ValueError(f"LocalImageParams.axis_margin_px must be in [2, width/2 − 16], "
                             f"got {self.axis_margin_px}")


@dataclass(frozen=True, eq=False)
class LocalContour:
    """The local contour of one finger-camera image (§3.3, Fig. 3), or why there is none.

    ``points_px`` is the contour pixel row p_1 … p_m as [row, col] (int), traced clockwise
    along the cloth–panel border; ``chain`` its Freeman codes (``len(points_px) − 1``).
    ``k_index`` and ``m_index`` locate P_k and P_m in ``points_px``; the chain of the part
    that tracing adds to the contour is ``segment_chain`` = ``chain[k_index:m_index]``.
    """

    ok: bool
    reason: str
    points_px: NDArray[np.int32]
    chain: NDArray[np.uint8]
    k_index: int
    m_index: int
    P_k_c: NDArray[np.float64]  # [^c x_k, ^c y_k] (m), eq. 2
    P_m_c: NDArray[np.float64]  # [^c x_m, ^c y_m] (m), eq. 2
    grip_index: int | None  # contour pixel on the Z_h axis (None: the contour misses it)
    # [^c x, ^c y] (m) of the contour on the Z_h axis ([NaN, ^c y of the axis] if it misses)
    grip_point_c: NDArray[np.float64]
    grip_depth_m: float | None  # g_h (§3.2, eq. 1)
    fingertip_offset_m: float  # the camera geometry's: g_h = ^c x + fingertip_offset_m
    # Turn of the contour's direction from P_k to P_m (rad, toward +x_c positive), from a
    # least-squares parabola through the pixels between them (n = a·s² + …: 2·a·|P_m − P_k|).
    chord_turn_rad: float
    entry_edge: Edge  # image border where the contour comes in (before p_1)
    exit_edge: Edge  # image border where it leaves (after p_m)
    m_at_axis_end: bool  # P_m is on the y_c axis' end; False: the contour leaves the view
    # before it (e.g. a corner is in view and the edge turns toward the fingertips)
    threshold_gray: float  # the Otsu threshold
    region_area_px: int  # area of the largest dark region
    image_shape: tuple[int, int]

    @classmethod
    def lost(cls, reason: str, image_shape: tuple[int, ...] = (0, 0),
             threshold_gray: float = float("nan"), region_area_px: int = 0) -> LocalContour:
        """An explicit "lost contour" result."""
        return cls(ok=False, reason=reason,
                   points_px=_frozen(np.zeros((0, 2), np.int32)),
                   chain=_frozen(np.zeros(0, np.uint8)), k_index=0, m_index=0,
                   P_k_c=_frozen(np.full(2, np.nan)), P_m_c=_frozen(np.full(2, np.nan)),
                   grip_index=None, grip_point_c=_frozen(np.full(2, np.nan)),
                   grip_depth_m=None, fingertip_offset_m=float("nan"),
                   chord_turn_rad=float("nan"),
                   entry_edge="none", exit_edge="none", m_at_axis_end=False,
                   threshold_gray=float(threshold_gray), region_area_px=int(region_area_px),
                   image_shape=(int(image_shape[0]), int(image_shape[1]))
                   if len(image_shape) >= 2 else (0, 0))

    @property
    def P_k_px(self) -> NDArray[np.int32]:
        """P_k as [row, col]."""
        return self.points_px[self.k_index]

    @property
    def P_m_px(self) -> NDArray[np.int32]:
        """P_m as [row, col]."""
        return self.points_px[self.m_index]

    @property
    def segment_chain(self) -> NDArray[np.uint8]:
        """Freeman codes from P_k to P_m: what this image adds to the traced contour."""
        return self.chain[self.k_index:self.m_index]


def to_gray(image: NDArray) -> NDArray[np.uint8] | str:
    """A grey uint8 image from grey, RGB or RGBA input, or a reason it cannot be used.

    Float images are read on the 0–255 scale (clipped). Raises ValueError for an input that
    is not an image at all (rank, channels, dtype); returns a reason string for an empty
    image or non-finite pixels, which are "lost contour" cases, not errors.
    """
    if not isinstance(image, np.ndarray):
        raise ValueError(f"image must be a numpy array, got {type(image).__name__}")
    if image.ndim not in (2, 3):
        raise ValueError(f"image must be H×W, H×W×3 or H×W×4, got shape {image.shape}")
    if image.ndim == 3 and image.shape[2] not in (1, 3, 4):
        raise ValueError(f"image must have 1, 3 or 4 channels, got shape {image.shape}")
    if not (np.issubdtype(image.dtype, np.integer) or np.issubdtype(image.dtype, np.floating)
            or image.dtype == np.bool_):
        raise ValueError(f"image has unsupported dtype {image.dtype}")
    if image.size == 0:
        return "empty image"
    if image.dtype != np.uint8:
        if np.issubdtype(image.dtype, np.floating):
            bad = int(np.count_nonzero(~np.isfinite(image)))
            if bad:
                return f"image has {bad} non-finite (NaN/inf) pixels"
        image = np.clip(image, 0, 255).astype(np.uint8)
    if image.ndim == 3:
        if image.shape[2] == 4:
            return cv2.cvtColor(image, cv2.COLOR_RGBA2GRAY)
        if image.shape[2] == 3:
            return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        image = image[:, :, 0]
    return np.ascontiguousarray(image)


def freeman_chain(points_rc: NDArray) -> NDArray[np.uint8]:
    """Freeman codes of consecutive 8-neighbour pixels [row, col] (ValueError otherwise)."""
    p = np.asarray(points_rc, dtype=np.int64).reshape(-1, 2)
    d = np.diff(p, axis=0)
    if d.size and np.abs(d).max() > 1:
        raise ValueError("points_rc are not consecutive 8-neighbours")
    codes = _CODE_LUT[(d[:, 0] + 1) * 3 + (d[:, 1] + 1)]
    if np.any(codes == 255):
        raise ValueError("points_rc repeat a pixel (zero step)")
    return codes


def _edge_of(rc: NDArray, shape: tuple[int, int]) -> Edge:
    r, c = int(rc[0]), int(rc[1])
    if c == 0:
        return "left"
    if c == shape[1] - 1:
        return "right"
    if r == shape[0] - 1:
        return "bottom"
    if r == 0:
        return "top"
    return "none"


def extract_local_contour(image: NDArray,
                          params: LocalImageParams | None = None) -> LocalContour:
    """The local contour of a finger-camera image (§3.3): Otsu binarisation, largest region,
    clockwise border following, P_k / P_m (eq. 2) and the grip depth g_h (eq. 1).

    ``image`` is H × W grey, RGB or RGBA (Drake ``ImageRgba8U.data``), H × W as in
    ``params.camera``. Returns ``LocalContour.lost(reason)`` when there is no usable edge.
    """
    params = LocalImageParams() if params is None else params
    if not isinstance(params, LocalImageParams):
        raise ValueError("params must be a LocalImageParams")
    cam = params.camera
    gray = to_gray(image)
    if isinstance(gray, str):
        return LocalContour.lost(gray, getattr(image, "shape", (0, 0)))
    H, W = gray.shape
    if (cam.height_px, cam.width_px) != (H, W):
        raise ValueError(f"image is {H}×{W} px but params.camera expects "
                         f"{cam.height_px}×{cam.width_px}")

    # 1. Discriminant analysis (Otsu) threshold; cloth = dark = 255 in the binary image.
    threshold, binary = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
    hist = np.bincount(gray.ravel(), minlength=256).astype(np.float64)
    levels = np.arange(256, dtype=np.float64)
    t = int(threshold)
    n_dark, n_bright = hist[: t + 1].sum(), hist[t + 1:].sum()
    if n_dark == 0 or n_bright == 0:
        contrast = 0.0
    else:
        contrast = (levels[t + 1:] @ hist[t + 1:]) / n_bright \
            - (levels[: t + 1] @ hist[: t + 1]) / n_dark
    if contrast < params.min_contrast_gray:
        mean = float(levels @ hist / hist.sum())
        what = ("no cloth in view (uniformly bright image)" if mean >= params.uniform_bright_gray
                else "cloth fills the whole view (uniformly dark image)")
        return LocalContour.lost(f"{what}: Otsu class contrast {contrast:.1f} < "
                                 f"{params.min_contrast_gray}", (H, W), threshold)

    # 2. Labelling; the largest dark region is the cloth.
    n_labels, labels, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
    if n_labels <= 1:
        return LocalContour.lost("no cloth in view (no dark region)", (H, W), threshold)
    areas = stats[1:, cv2.CC_STAT_AREA]
    best = 1 + int(np.argmax(areas))
    area = int(areas[best - 1])
    if area < params.min_region_area_px:
        return LocalContour.lost(f"no cloth in view: largest dark region {area} px < "
                                 f"{params.min_region_area_px} px", (H, W), threshold, area)
    if area == H * W:
        return LocalContour.lost("cloth fills the whole view", (H, W), threshold, area)
    mask = (labels == best).view(np.uint8)

    # 3. Border following; OpenCV's outer borders run counter-clockwise on screen.
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    ring = max(contours, key=len)[::-1, 0, ::-1].astype(np.int32)  # clockwise, [row, col]
    on_frame = ((ring[:, 0] == 0) | (ring[:, 0] == H - 1) | (ring[:, 1] == 0)
                | (ring[:, 1] == W - 1))
    if not on_frame.any():
        return LocalContour.lost("cloth region does not reach the image border (no edge "
                                 "entering from the fingertips)", (H, W), threshold, area)
    if on_frame.all():
        return LocalContour.lost("cloth fills the whole view: its border lies on the image "
                                 "frame", (H, W), threshold, area)
    first = int(np.argmax(on_frame))
    ring = np.roll(ring, -first, axis=0)
    on_frame = np.roll(on_frame, -first)
    # Runs of cloth–panel border pixels between image-frame pixels; the longest is p_1 … p_m.
    inner = np.concatenate([[0], (~on_frame).view(np.int8), [0]])
    starts = np.flatnonzero(np.diff(inner) == 1)
    ends = np.flatnonzero(np.diff(inner) == -1)
    j = int(np.argmax(ends - starts))
    s, e = int(starts[j]), int(ends[j])
    pts = ring[s:e]
    entry, exit_ = _edge_of(ring[s - 1], (H, W)), _edge_of(ring[e % len(ring)], (H, W))
    if len(pts) < 2:
        return LocalContour.lost("contour too short", (H, W), threshold, area)
    chain = freeman_chain(pts)

    # 4. P_k, P_m: first arrivals at the y_c axis ends (or the run's ends if it leaves the
    # view through another border first).
    margin = params.axis_margin_px
    cols = pts[:, 1]
    reach_k = cols >= margin
    k = int(np.argmax(reach_k)) if reach_k.any() else 0
    reach_m = cols[k:] >= W - 1 - margin
    m = k + int(np.argmax(reach_m)) if reach_m.any() else len(pts) - 1
    if m <= k:
        return LocalContour.lost("contour does not advance along the y_c axis", (H, W),
                                 threshold, area)

    # 5. Grip depth on the Z_h axis column: first arrival between P_k and P_m.
    hit = np.flatnonzero(cols[k:m + 1] == cam.grip_axis_col)
    grip_index = k + int(hit[0]) if hit.size else None
    g_h = cam.grip_depth_of_row(float(pts[grip_index, 0])) if grip_index is not None else None

    # Bend of the contour between P_k and P_m: parabola in chord coordinates (s along the
    # chord, n across it toward +x_c when the chord runs along +y_c).
    seg = cam.px_to_c(pts[k:m + 1])
    rel = seg - seg[0]
    length = float(np.hypot(*rel[-1]))
    if length == 0.0:
        return LocalContour.lost("P_k and P_m coincide (the contour folds back on itself)",
                                 (H, W), threshold, area)
    u = rel[-1] / length
    s_along, n_across = rel @ u, rel @ np.array([u[1], -u[0]])
    turn = 2.0 * float(np.polyfit(s_along, n_across, 2)[0]) * length if len(seg) >= 5 else 0.0

    pc = cam.px_to_c(pts[[k, m]])
    grip_c = (cam.px_to_c(pts[grip_index]) if grip_index is not None
              else np.array([np.nan, cam.px_to_c(np.array([0, cam.grip_axis_col]))[1]]))
    return LocalContour(ok=True, reason="", points_px=_frozen(pts), chain=_frozen(chain),
                        k_index=k, m_index=m, P_k_c=_frozen(pc[0]), P_m_c=_frozen(pc[1]),
                        grip_index=grip_index, grip_point_c=_frozen(grip_c),
                        grip_depth_m=g_h, fingertip_offset_m=cam.fingertip_offset_m,
                        chord_turn_rad=turn, entry_edge=entry,
                        exit_edge=exit_, m_at_axis_end=bool(reach_m.any()),
                        threshold_gray=float(threshold),
                        region_area_px=area, image_shape=(H, W))

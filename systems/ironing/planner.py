"""The ironing path planner of Estévez et al. §4.1, end to end, as one pure function.

``plan_ironing(cloud_W)``: segmentation of the garment on the board (eqs. 5–6) → WiLD
(eq. 7) or the RSD baseline per garment point → z-buffer projection onto the garment plane →
closing with a larger erosion → eq. 8 band threshold → largest region → Zhang–Suen skeleton
path → waypoints in the world frame; wrinkleness (eq. 11) on the way.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from scipy import ndimage

from systems.ironing.clouds import CloudArrays, cloud_arrays
from systems.ironing.path import skeleton_path
from systems.ironing.projection import (
    PlaneProjection,
    ProjectionParams,
    close_garment_mask,
    contour_distance,
    label_regions,
    project_to_plane,
    wrinkle_band,
)
from systems.ironing.rsd import RsdParams, rsd_descriptor
from systems.ironing.segmentation import SegmentationParams, segment_garment
from systems.ironing.wild import WildParams, wild_descriptor
from systems.ironing.wrinkleness import wrinkleness

DESCRIPTORS = ("wild", "rsd")


@dataclass(frozen=True)
class PlannerParams:
    """All parameters of the §4.1 planner; each part carries the paper's values."""

    segmentation: SegmentationParams = field(default_factory=SegmentationParams)
    wild: WildParams = field(default_factory=WildParams)
    rsd: RsdParams = field(default_factory=RsdParams)
    projection: ProjectionParams = field(default_factory=ProjectionParams)
    descriptor: str = "wild"  # "wild" (eq. 7) or "rsd" (the RSD baseline of §5.2)

    def __post_init__(self) -> None:
        if self.descriptor not in DESCRIPTORS:
            raise ValueError(f"descriptor must be one of {DESCRIPTORS}, got "
                             f"{self.descriptor!r}")

    @property
    def band(self) -> tuple[float, float]:
        """The (low, high) band of eq. 8 for the chosen descriptor."""
        if self.descriptor == "wild":
            return self.projection.wild_low, self.projection.wild_high
        return self.rsd.low_m, self.rsd.high_m


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class IroningPlan:
    """The result of the §4.1 planner.

    * ``path_W`` (K, 3): ironing waypoints in the world frame, start → end (on the garment
      surface: the highest point of each path cell);
    * ``path_px`` (K, 2): the same waypoints as [row, col] of the projection images;
    * ``path_input_index`` (K,): index into the input cloud of the point under each
      waypoint (for an organized cloud, its pixel is ``divmod(index, width)``);
    * ``wrinkleness``: eq. 11 (0 when the garment has no wrinkle; NaN without a garment);
    * ``wrinkle_mask`` (H, W): eq. 8 inside the garment mask (regions below
      ``min_region_px`` dropped); ``region_mask``: the largest region, which the path irons;
      ``skeleton``: its Zhang–Suen skeleton;
    * ``wild_image`` (H, W): the descriptor projected on the garment plane (WiLD, or for
      ``descriptor == "rsd"`` the RSD minimum radius in metres), NaN in empty cells; the
      gaps that the closing fills inside the garment take the nearest occupied cell's value;
    * ``garment_mask`` (H, W): G, the projected garment after the closing;
    * ``projection``: the plane projection (maps pixels ↔ world), None without a garment;
    * ``reason``: why the plan is empty ("" otherwise);
    * ``n_input_points``, ``n_garment_points``: finite points of the input cloud, and of
      the garment segmented from it.
    """

    path_W: np.ndarray
    path_px: np.ndarray
    path_input_index: np.ndarray
    wrinkleness: float
    wrinkle_mask: np.ndarray
    wild_image: np.ndarray
    garment_mask: np.ndarray
    region_mask: np.ndarray
    skeleton: np.ndarray
    board_normal_W: np.ndarray
    board_point_W: np.ndarray
    projection: PlaneProjection | None
    descriptor: str = "wild"
    reason: str = ""
    n_garment_points: int = 0
    n_input_points: int = 0  # finite points of the input cloud
    segmentation_method: str = ""
    timings_s: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("path_W", "path_px", "path_input_index", "wrinkle_mask", "wild_image",
                     "garment_mask", "region_mask", "skeleton", "board_normal_W",
                     "board_point_W"):
            _readonly(getattr(self, name))

    @property
    def is_empty(self) -> bool:
        """True when there is nothing to iron (see ``reason``)."""
        return len(self.path_W) == 0

    @classmethod
    def empty(cls, reason: str, **fields) -> IroningPlan:
        """A plan with no path and the reason; images and figures that were computed before
        the planner stopped may be passed in ``fields``."""
        if not reason:
            raise ValueError("an empty plan needs a reason")
        no_img = np.zeros((0, 0), dtype=bool)
        base = dict(
            path_W=np.zeros((0, 3)), path_px=np.zeros((0, 2), np.int64),
            path_input_index=np.zeros(0, np.int64), wrinkleness=float("nan"),
            wrinkle_mask=no_img, wild_image=np.zeros((0, 0)), garment_mask=no_img,
            region_mask=no_img, skeleton=no_img, board_normal_W=np.full(3, np.nan),
            board_point_W=np.full(3, np.nan), projection=None)
        base.update(fields)
        return cls(reason=reason, **base)


def plan_ironing(cloud_W: o3d.geometry.PointCloud | np.ndarray | CloudArrays,
                 params: PlannerParams = PlannerParams()) -> IroningPlan:
    """The ironing path for the largest wrinkle of the garment in a world-frame cloud
    (Z up, the board below the garment), §4.1.

    NaN/inf points are dropped. An empty cloud, no board, no garment, a garment with no
    wrinkle (eq. 8) give an empty plan with the reason (``IroningPlan.empty``).
    """
    timings: dict[str, float] = {}
    t = time.perf_counter()
    arrays = cloud_W if isinstance(cloud_W, CloudArrays) else cloud_arrays(cloud_W)
    seg = segment_garment(arrays, params.segmentation)
    timings["segmentation"] = time.perf_counter() - t
    if seg.is_empty:
        return IroningPlan.empty(seg.reason, board_normal_W=seg.board_normal_W,
                                 board_point_W=seg.board_point_W, descriptor=params.descriptor,
                                 n_input_points=len(arrays.points), timings_s=timings)
    common = dict(board_normal_W=seg.board_normal_W, board_point_W=seg.board_point_W,
                  descriptor=params.descriptor, n_garment_points=len(seg.points_W),
                  n_input_points=len(arrays.points),
                  segmentation_method=seg.method, timings_s=timings)

    t = time.perf_counter()
    if params.descriptor == "wild":
        values = wild_descriptor(seg.points_W, params.wild, seg.board_normal_W).wild
    else:
        values = rsd_descriptor(seg.points_W, params.rsd, seg.board_normal_W).r_min
    timings["descriptor"] = time.perf_counter() - t

    t = time.perf_counter()
    pp = params.projection
    try:
        proj = project_to_plane(seg.points_W, seg.board_point_W, seg.board_normal_W,
                                pp.cell_m, margin_px=1)
    except ValueError as err:  # a "garment" too large to image: report, do not raise
        return IroningPlan.empty(f"cannot project the garment: {err}", **common)
    image = proj.image_of(values)
    garment = close_garment_mask(proj.occupancy, pp.dilation_px, pp.erosion_px)
    # Cells that the closing adds to the garment (gaps of the discretisation) have no
    # point: they take the value of the nearest occupied cell, so that they do not punch
    # holes in the wrinkle regions (and loops in their skeletons).
    _, (near_r, near_c) = ndimage.distance_transform_edt(~proj.occupancy,
                                                         return_indices=True)
    gaps = garment & ~proj.occupancy
    image[gaps] = image[near_r[gaps], near_c[gaps]]
    common.update(wild_image=image, garment_mask=garment, projection=proj)
    if not garment.any():
        return IroningPlan.empty(
            f"garment too small: nothing is left of its {int(proj.occupancy.sum())}-cell "
            f"mask after the closing's {pp.erosion_px}-px erosion", **common)
    low, high = params.band
    labels, _ = label_regions(wrinkle_band(image, garment, low, high), pp.min_region_px)
    wrinkle = labels > 0
    w = wrinkleness(wrinkle, garment)
    common.update(wrinkle_mask=wrinkle, wrinkleness=w)
    timings["projection"] = time.perf_counter() - t
    if not wrinkle.any():
        name = "WiLD" if params.descriptor == "wild" else "RSD R_min"
        return IroningPlan.empty(
            f"no wrinkle: no region of ≥ {pp.min_region_px} px with {low} < {name} < {high} "
            f"(eq. 8) on the garment", **common)

    t = time.perf_counter()
    region = labels == 1
    sp = skeleton_path(region, contour_distance(garment))
    common.update(region_mask=region, skeleton=sp.skeleton)
    timings["path"] = time.perf_counter() - t
    if sp.is_empty:
        return IroningPlan.empty(f"no path: {sp.reason}", **common)
    # Cells filled by the closing have no point: use the nearest occupied cell's.
    px = sp.pixels
    src_r, src_c = near_r[px[:, 0], px[:, 1]], near_c[px[:, 0], px[:, 1]]
    heights = proj.height[src_r, src_c]
    path_W = proj.pixel_to_world(px, heights)
    path_index = seg.garment_index[proj.winner[src_r, src_c]]
    return IroningPlan(path_W=path_W, path_px=px, path_input_index=path_index,
                       **common)

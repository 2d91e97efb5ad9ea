"""The model-less unfolding planner (Estévez et al. §3): segmentation → clustering → pick and
place, from one world-frame point cloud to an :class:`UnfoldPlan`.

Statuses:

* ``"ok"``: a pick point on the highest region and its place point, mirrored about the fold
  edge;
* ``"already unfolded"``: nothing lies on top of the garment. A fold lays (at least) one more
  layer over the garment, so the highest region of §3.2 must rise above the layer it lies
  on — its median height against the lowest median of the other regions (at least
  ``min_region_area_m2`` large; :func:`~systems.unfolding.clustering.layer_rise`) — by at
  least the layer threshold ``max(min_layer_m, noise_sigma_factor · σ_t)``, σ_t the depth
  noise measured on the table around the garment (``garment_points.plane_noise``): one thin
  layer with noise-free depth, more on a noisy frame; a garment whose clustering finds a
  single region is flat too, if its surface lies in a plane (``flat_relief_m``,
  :func:`~systems.unfolding.flatness.surface_relief`);
* ``"no garment"``: no cluster above the working plane (an empty or all-NaN cloud, no
  horizontal plane, nothing above it, or a mask smaller than ``min_garment_area_m2``);
* ``"failed"``: a stage found no answer on a folded garment (no polygon, no layer step on a
  garment that is not flat — a crumpled heap —, no valid candidate path, no contour
  crossing); the stage booleans say which.

Pixels ``*_px`` are ``[row, col]`` in the height map's grid (``plan.frame``, the grid of the
pictures; continuous, pixel centres at integers); ``*_W`` are world points [m]. The pick
point's height is the top layer's surface there: the median height above the plane of the
garment points of the highest region within ``step_band_m`` of the pick
(`height_map.local_step`; the height map's per-bucket maxima, whose medians the clustering
compares, lie above it by about the depth noise), and ``pick_depth_m`` is half the step
down to the layer beyond the region's border there; the place point and the fold edge lie
on the working plane.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import open3d as o3d

from systems.camera import CameraIntrinsics
from systems.grasp.cloud import depth_to_points, plane_basis
from systems.ironing.clouds import CloudArrays
from systems.unfolding.clustering import (
    clustered_depth,
    fill_from_nearest,
    highest_region,
    layer_rise,
    merge_layer_regions,
    normalise_to_8bit,
    watershed_regions,
)
from systems.unfolding.flatness import surface_relief
from systems.unfolding.garment_points import GarmentPoints, garment_points, plane_noise
from systems.unfolding.height_map import (
    HeightMap,
    MapFrame,
    bucket_height_map,
    local_step,
    map_frame,
    point_spacing,
    region_surface_height,
)
from systems.unfolding.outline import (
    approximate_polygon,
    close_mask,
    fit_fold_edge,
    fit_polygon_edges,
    largest_blob,
    offset_polygon,
    outer_contour,
    pixel_boundary_offsets,
    polygon_edges,
    rdp_tolerance,
)
from systems.unfolding.params import UnfoldParams
from systems.unfolding.pick_place import (
    CandidatePath,
    candidate_paths,
    edge_height,
    path_origin,
    pick_point,
    place_point,
    unfolding_direction,
)
from systems.unfolding.pictures import clusters_picture, paths_picture, segmentation_picture
from systems.unfolding.support import support_outline

OK = "ok"
ALREADY_UNFOLDED = "already unfolded"
NO_GARMENT = "no garment"
FAILED = "failed"
STATUSES = (OK, ALREADY_UNFOLDED, NO_GARMENT, FAILED)

_NAN2 = np.full(2, np.nan)
_NAN3 = np.full(3, np.nan)
_NO_IMAGE = np.zeros((0, 0, 3), np.uint8)


@dataclass(frozen=True)
class UnfoldPlan:
    """The result of :func:`plan_unfold` (see the module docstring for statuses and units).

    Fields: ``status``, ``reason`` ("" when ok); ``pick_W``, ``place_W`` (3,);
    ``pick_px``, ``place_px`` (2,); ``pick_depth_m``, how far below ``pick_W`` (the top
    layer's surface at the pick) the fingertips close: half the step there from the highest
    region to the layer beyond its border (`height_map.local_step`; where the region has no
    point that near, its median and the clustering's ``rise``), into the picked flap and
    clear of the layer beneath; ``fold_edge_px``
    (2, 2) and ``fold_edge_W`` (2, 3), the fold edge's two endpoints; the stage booleans
    ``segmentation`` (a garment polygon), ``clustering`` (a highest region) and
    ``pick_place`` (a pick and place point); the
    diagnostic pictures ``segmentation_image``, ``clusters_image``, ``paths_image`` (BGR
    uint8, (0, 0, 3) when the stage did not run); and for debugging and scoring the
    ``frame``, ``height_map`` (m, NaN off the mask), ``mask``, ``labels``, ``clustered``
    (D, m), ``polygon_px`` (P, 2), ``highest_label``, ``paths``, ``chosen_path``,
    ``plane_normal_W``, ``plane_point_W``, ``method`` and ``info`` (counts, heights and
    per-stage times in seconds); ``support_xy_W`` (K, 2), the working plane's visible
    extent (`systems.unfolding.support.support_outline`: the table top the garment lies
    on, (0, 2) when not measured), which bounds where a place may go.
    """

    status: str
    reason: str = ""
    pick_W: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    place_W: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    pick_px: np.ndarray = field(default_factory=lambda: _NAN2.copy())
    place_px: np.ndarray = field(default_factory=lambda: _NAN2.copy())
    pick_depth_m: float = 0.0
    fold_edge_px: np.ndarray = field(default_factory=lambda: np.full((2, 2), np.nan))
    fold_edge_W: np.ndarray = field(default_factory=lambda: np.full((2, 3), np.nan))
    segmentation: bool = False
    clustering: bool = False
    pick_place: bool = False
    segmentation_image: np.ndarray = field(default_factory=lambda: _NO_IMAGE.copy())
    clusters_image: np.ndarray = field(default_factory=lambda: _NO_IMAGE.copy())
    paths_image: np.ndarray = field(default_factory=lambda: _NO_IMAGE.copy())
    frame: MapFrame | None = None
    height_map: np.ndarray | None = None
    mask: np.ndarray | None = None
    labels: np.ndarray | None = None
    clustered: np.ndarray | None = None
    polygon_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    highest_label: int = 0
    paths: tuple[CandidatePath, ...] = ()
    chosen_path: int | None = None
    plane_normal_W: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    plane_point_W: np.ndarray = field(default_factory=lambda: _NAN3.copy())
    method: str = ""
    info: dict = field(default_factory=dict)
    support_xy_W: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"UnfoldPlan.status must be one of {STATUSES}, got "
                             f"{self.status!r}")

    @property
    def is_ok(self) -> bool:
        return self.status == OK

    @property
    def stages(self) -> dict[str, bool]:
        """The per-stage success of the paper's Tables 1–2."""
        return {"segmentation": self.segmentation, "clustering": self.clustering,
                "pick_place": self.pick_place}

    @classmethod
    def no_garment(cls, reason: str, **info) -> UnfoldPlan:
        return cls(NO_GARMENT, reason, info=dict(info))


def as_cloud_arrays(cloud, colors=None) -> CloudArrays:
    """The finite points of ``cloud`` — an Open3D cloud, an (N, 3) or organized (H, W, 3)
    array [m] — with their input indices (row-major for an organized grid), and colours:
    ``colors`` (same leading shape, uint8 0–255 or floats in [0, 1]) or the Open3D cloud's.

    Raises:
        ValueError: a wrong shape, non-numeric values, or colours that do not match.
    """
    if isinstance(cloud, CloudArrays):
        return cloud
    if isinstance(cloud, o3d.geometry.PointCloud):
        pts = np.asarray(cloud.points, dtype=np.float64)
        if colors is None and cloud.has_colors():
            colors = np.asarray(cloud.colors, dtype=np.float64)
    else:
        pts = np.asarray(cloud)
        if not (np.issubdtype(pts.dtype, np.number) or pts.dtype == bool) or np.iscomplexobj(
                pts):
            raise ValueError(f"cloud must hold real numbers, got dtype {pts.dtype}")
        pts = pts.astype(np.float64)
    if pts.size == 0 and pts.ndim <= 2:
        pts = pts.reshape(0, 3)
    if not ((pts.ndim == 2 and pts.shape[1] == 3) or (pts.ndim == 3 and pts.shape[2] == 3)):
        raise ValueError(f"cloud must have shape (N, 3) or (H, W, 3), got {pts.shape}")
    shape = pts.shape
    pts = pts.reshape(-1, 3)
    if colors is not None:
        c = np.asarray(colors)
        if c.shape != shape:
            raise ValueError(f"colors must have the cloud's shape {shape}, got {c.shape}")
        c = c.reshape(-1, 3)
        if c.dtype == np.uint8:
            c = c.astype(np.float64) / 255.0
        else:
            c = c.astype(np.float64)
            if c.size and (np.nanmax(c) > 1.0 or np.nanmin(c) < 0.0):
                raise ValueError("colors must be uint8 or floats in [0, 1]")
        colors = c
    ok = np.all(np.isfinite(pts), axis=1)
    index = np.flatnonzero(ok)
    return CloudArrays(np.ascontiguousarray(pts[ok]),
                       None if colors is None else np.nan_to_num(colors[ok]), index, len(pts))


def _segment(cloud: CloudArrays, params: UnfoldParams, info: dict
             ) -> tuple[HeightMap, np.ndarray, np.ndarray, np.ndarray, GarmentPoints] | str:
    """§3.1: (height map, filled mask, its outer contour, polygon, garment points) or the
    no-garment reason."""
    garment = garment_points(cloud, params)
    if isinstance(garment, str):
        return garment
    info.update(method=garment.method, n_garment_points=len(garment.index))
    uv = (garment.points_W - garment.plane.point_W) @ np.array(
        plane_basis(garment.plane.normal_W)).T
    spacing = point_spacing(uv, seed=params.seed)
    if not np.isfinite(spacing):
        return "no garment: the garment points coincide (no point spacing)"
    cell = max(params.bucket_spacing_factor * spacing, params.min_bucket_m)
    closing_px = max(1, round(params.closing_radius_m / cell))
    frame = map_frame(garment, cell, closing_px + 2, params.max_map_cells)
    hmap = bucket_height_map(garment, frame)
    mask = largest_blob(close_mask(hmap.occupancy, closing_px))
    area = float(mask.sum()) * cell**2
    sigma, n_table = plane_noise(cloud, garment, cell, params.noise_gap_m, params.noise_ring_m)
    info.update(point_spacing_m=spacing, cell_m=cell, mask_area_m2=area,
                plane_sigma_m=sigma, n_plane_noise_points=n_table,
                layer_threshold_m=params.layer_threshold(sigma))
    if area < params.min_garment_area_m2:
        return (f"no garment: the garment mask covers {area:.4f} m² (< min_garment_area_m2 = "
                f"{params.min_garment_area_m2})")
    contour = outer_contour(mask)
    polygon = approximate_polygon(contour, params.rdp_epsilon_frac)
    polygon = fit_polygon_edges(contour, polygon)
    polygon = offset_polygon(polygon, pixel_boundary_offsets(polygon))
    return hmap, mask, contour, polygon, garment


@dataclass(frozen=True)
class _Clusters:
    """One §3.2 clustering: ``labels``, ``n_basins`` (watershed basins before merging), D,
    the region ``medians``, the highest region ``top``, its ``rise`` over the lowest layer
    and the seeds' ``marker_factor``."""

    labels: np.ndarray
    n_basins: int
    D: np.ndarray
    medians: np.ndarray
    top: int
    rise: float
    marker_factor: float


def _cluster(H: np.ndarray, mask: np.ndarray, cell_m: float, threshold: float,
             marker_factor: float, params: UnfoldParams) -> _Clusters:
    """§3.2 with the seeds' flatness bound × ``marker_factor``: the watershed, the merging
    of regions of one layer, D and the highest region."""
    image, lo, hi = normalise_to_8bit(H, mask)
    if hi > lo:
        labels = watershed_regions(
            image, mask, 255.0 / (hi - lo), cell_m, params.tv_weight_m,
            params.gradient_radius_m, params.marker_radius_m,
            marker_factor * min(params.marker_max_step_m, params.marker_step_fraction * threshold),
            params.min_region_area_m2)
        n_basins = int(labels.max())
        labels = merge_layer_regions(H, labels, threshold, round(params.step_band_m / cell_m))
    else:
        labels, n_basins = mask.astype(np.int32), 1
    D, medians = clustered_depth(H, labels)
    top = highest_region(medians)
    rise = layer_rise(medians, labels, top, params.min_region_area_m2 / cell_m**2)
    return _Clusters(labels, n_basins, D, medians, top, rise, marker_factor)


def plan_unfold(cloud, params: UnfoldParams | None = None, *, colors=None) -> UnfoldPlan:
    """Plans one unfolding action (§3) on a world-frame cloud whose ``params.up_W`` is up.

    Args:
        cloud: an Open3D cloud, an (N, 3) array or an organized (H, W, 3) grid [m]; NaN or
            infinite points (no return) are ignored.
        params: the algorithm's parameters (default ``UnfoldParams()``: the paper's values
            where it gives them).
        colors: optional colours of the points (same leading shape; uint8 or [0, 1]); they
            drive the segmentation when ``params.segmentation`` is "auto" or "color".

    Returns:
        The plan; never raises for an empty, all-NaN, flat or garment-less cloud.

    Raises:
        ValueError: a cloud of the wrong shape or type, colours that do not match it, or a
            cloud so large in its units that it cannot be in metres.
    """
    t0 = time.perf_counter()
    params = UnfoldParams() if params is None else params
    arrays = as_cloud_arrays(cloud, colors)
    plan = _plan(arrays, params, t0)
    plan.info["time_total_s"] = time.perf_counter() - t0
    return plan


def plan_unfold_depth(depth: np.ndarray, intrinsics: CameraIntrinsics, X_WC: np.ndarray,
                      params: UnfoldParams | None = None, rgb: np.ndarray | None = None
                      ) -> UnfoldPlan:
    """:func:`plan_unfold` on a depth image (H, W) [m] of a camera at ``X_WC`` (4, 4): its
    organized grid back-projected (NaN, 0 and ±inf are no return) and taken to the world,
    with the registered ``rgb`` (H, W, 3) as the points' colours."""
    X = np.asarray(X_WC, dtype=np.float64)
    grid_W = depth_to_points(depth, intrinsics) @ X[:3, :3].T + X[:3, 3]
    return plan_unfold(grid_W, params, colors=None if rgb is None else np.ascontiguousarray(rgb))


def _plan(arrays: CloudArrays, params: UnfoldParams, t0: float) -> UnfoldPlan:
    info: dict = {"n_input": arrays.input_size, "n_finite": len(arrays.points)}
    seg = _segment(arrays, params, info)
    info["time_segmentation_s"] = time.perf_counter() - t0
    if isinstance(seg, str):
        return UnfoldPlan.no_garment(seg, **info)
    hmap, mask, contour, polygon, garment = seg
    frame = hmap.frame
    H = fill_from_nearest(hmap.height, mask)
    support = support_outline(arrays.points, garment.plane.heights(arrays.points),
                              params.plane_threshold_m, cell_m=max(0.01, 2.0 * frame.cell_m))
    common = dict(frame=frame, height_map=H, mask=mask, polygon_px=polygon,
                  plane_normal_W=garment.plane.normal_W, plane_point_W=garment.plane.point_W,
                  method=garment.method, info=info, support_xy_W=support)
    seg_image = segmentation_picture(H, mask, polygon)
    if len(polygon) < 3:
        return UnfoldPlan(FAILED, f"segmentation: the outline simplifies to {len(polygon)} "
                          "vertices, no polygon", segmentation_image=seg_image, **common)

    # §3.2 clustering, the seeds relaxed while nothing rises a layer (UnfoldParams)
    t1 = time.perf_counter()
    threshold = info["layer_threshold_m"]
    tries = [_cluster(H, mask, frame.cell_m, threshold, 1.0, params)]
    for factor in params.marker_relax_factors:
        if tries[-1].rise >= threshold:
            break
        tries.append(_cluster(H, mask, frame.cell_m, threshold, factor, params))
    found = tries[-1] if tries[-1].rise >= threshold else tries[0]
    labels, D, medians, top, rise = found.labels, found.D, found.medians, found.top, found.rise
    region = labels == top
    values = H[mask & np.isfinite(H)]
    info.update(height_range_m=(float(values.min()), float(values.max())),
                n_basins=found.n_basins, marker_step_factor=found.marker_factor,
                n_regions=int(np.isfinite(medians[1:]).sum()),
                highest_median_m=float(medians[top]) if top else float("nan"), rise_m=rise,
                time_clustering_s=time.perf_counter() - t1)
    common.update(labels=labels, clustered=D, highest_label=top)
    clusters_image = clusters_picture(D, labels, top)
    images = dict(segmentation_image=seg_image, clusters_image=clusters_image)
    if top == 0:
        return UnfoldPlan(FAILED, "clustering: no region", segmentation=True, **images,
                          **common)
    if rise < threshold:
        relief = surface_relief(H, mask)
        median_m = float(np.median(H[mask & np.isfinite(H)]))
        info.update(relief_m=relief, median_height_m=median_m)
        flat_limit = max(params.flat_relief_m, 3.0 * threshold)
        if relief > flat_limit:
            return UnfoldPlan(
                FAILED,
                f"clustering: no region rises a layer above another (the highest "
                f"{1000 * rise:.1f} mm < {1000 * threshold:.1f} mm), yet the garment is not "
                f"flat: its surface departs {1000 * relief:.1f} mm from a plane (95th "
                f"percentile; a flat garment stays within {1000 * flat_limit:.1f} mm): "
                "crumpled, no fold on top to undo",
                segmentation=True, **images, **common)
        return UnfoldPlan(
            ALREADY_UNFOLDED,
            f"the highest region rises {1000 * rise:.1f} mm above the lowest region "
            f"(< the layer threshold {1000 * threshold:.1f} mm = max(min_layer_m, "
            f"{params.noise_sigma_factor:g} × the table's depth noise "
            f"{1000 * info['plane_sigma_m']:.2f} mm)) and the surface lies within "
            f"{1000 * relief:.1f} mm of a plane (median height {1000 * median_m:.1f} mm): "
            "nothing lies folded on top",
            segmentation=True, clustering=True, **images, **common)

    # §3.3 pick and place
    t2 = time.perf_counter()
    centroid = path_origin(region)
    paths = candidate_paths(centroid, polygon, D, params.sample_spacing_m / frame.cell_m)
    edges = polygon_edges(polygon)
    band_px = params.step_band_m / frame.cell_m
    # The hinge runs along the whole fold edge: the tie-break weighs each edge's height by
    # its length, so that the short edges at the hinge's ends do not win it.
    heights = np.array([edge_height(H, mask, a, b, band_px) * float(np.linalg.norm(b - a))
                        for a, b in edges])
    chosen = unfolding_direction(paths, edge_heights=heights)
    pick = None if chosen is None else pick_point(paths[chosen], region,
                                                  params.pick_inset_m / frame.cell_m)
    info["time_pick_place_s"] = time.perf_counter() - t2
    if chosen is None or pick is None:
        why = ("every candidate path crosses another outline segment" if chosen is None
               else "the unfolding direction misses the highest region's contour")
        return UnfoldPlan(
            FAILED, f"pick and place: {why}", segmentation=True, clustering=True,
            paths_image=paths_picture(D, labels, polygon, paths, chosen, None, None),
            paths=tuple(paths), chosen_path=chosen, **images, **common)
    k = paths[chosen].edge
    # The fold line through every outline point RDP let the edge stand for: its tolerance.
    edge = fit_fold_edge(contour, polygon, k, rdp_tolerance(contour, params.rdp_epsilon_frac))
    place = place_point(pick, edge)
    # The pick's height and depth from the layers where it is: over the whole region the
    # top layer's median lies far above its free edge where the hinge bulges (a skirt's
    # rounded fold: 34 mm against 5 mm at the pick, and the fingers closed 13 mm over it).
    surface, below = local_step(garment, frame, region, mask, pick,
                                params.step_band_m / frame.cell_m)
    if not np.isfinite(surface):  # no point of the region that near: the whole region's
        whole = region_surface_height(garment, frame, region)
        surface = whole if np.isfinite(whole) else float(medians[top])
        below = surface - rise
    info.update(pick_surface_m=surface, pick_below_m=below)
    return UnfoldPlan(
        OK, "", pick_W=frame.to_world(pick, surface)[0], place_W=frame.to_world(place)[0],
        pick_depth_m=max(0.0, 0.5 * (surface - below)),
        pick_px=pick, place_px=place, fold_edge_px=edge, fold_edge_W=frame.to_world(edge),
        segmentation=True, clustering=True, pick_place=True,
        paths_image=paths_picture(D, labels, polygon, paths, chosen, pick, place),
        paths=tuple(paths), chosen_path=chosen, **images, **common)

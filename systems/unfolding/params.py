"""Parameters of the model-less unfolding algorithm (Estévez et al. §3).

The paper gives the method but few numbers: where it gives one, the default is the paper's;
every other default is ours, chosen for Kinect-class captures at about 1 m (the real
``textiles/`` captures) and noted as such.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SEGMENTATION_METHODS = ("auto", "geometry", "color")


@dataclass(frozen=True)
class UnfoldParams:
    """Parameters of §3.1 (segmentation), §3.2 (clustering) and §3.3 (pick and place)."""

    # --- §3.1 garment segmentation -------------------------------------------------------
    up_W: tuple[float, float, float] = (0.0, 0.0, 1.0)  # world up; the plane normal points so
    plane_threshold_m: float = 0.005  # RANSAC inlier distance of the working plane (ours:
    #   about the depth noise of a Kinect-class sensor at 1 m and one layer of a towel)
    ransac_iterations: int = 1000  # ours
    max_planes: int = 3  # ours: RANSAC planes tried until one is horizontal
    max_plane_tilt_deg: float = 20.0  # ours: the working plane's normal is this close to up
    # "geometry" (the paper: garment = points above the working plane), "color" (the
    # ironing segmentation's colour k-means, §4.1 eqs. 5–6, on the plane's candidates) or
    # "auto" (colour when the cloud has colours and they separate, else geometry).
    segmentation: str = "auto"
    max_garment_height_m: float = 0.15  # ours: points higher above the plane are not garment
    cluster_eps_m: float = 0.01  # ours: Euclidean clustering distance (§3.1, [27])
    cluster_voxel_m: float = 0.004  # ours: cluster on voxel centroids of this size (speed)
    min_garment_points: int = 200  # ours: fewer garment points → "no garment"
    min_garment_area_m2: float = 0.005  # ours: a smaller mask (≈ 7 × 7 cm) → "no garment"
    bucket_spacing_factor: float = 2.0  # ours: bucket side = this × the median point spacing
    min_bucket_m: float = 0.002  # ours: buckets no smaller than this
    max_map_cells: int = 1_000_000  # ours: a larger height map means the cloud is not in m
    closing_radius_m: float = 0.01  # ours: radius of the closing's structuring element
    rdp_epsilon_frac: float = 0.01  # ours (the authors' code): RDP tolerance ÷ perimeter
    # --- §3.2 depth-map clustering ---------------------------------------------------------
    tv_weight_m: float = 0.002  # ours: total-variation denoising weight before the watershed
    gradient_radius_m: float = 0.005  # ours: disk of the morphological gradient (the relief)
    marker_radius_m: float = 0.01  # ours: disk of the gradient that finds the flat seeds
    marker_max_step_m: float = 0.003  # ours: basins are seeded where that gradient is below
    # ours: ... and below this fraction of the layer threshold, so that no seed straddles a
    # layer's step (the gradient over a step is at least the step, ≥ the threshold; a
    # quarter of it is left for the noise: at 0.5 the averaged simulated towel's base layer,
    # never flat to 1 mm over the 1 cm disk, seeds no basin). On the real single frames
    # (threshold ≥ 6.2 mm) the 3 mm above rules; on averaged or noise-free depth
    # (threshold ≈ 2 mm) this does.
    marker_step_fraction: float = 0.75
    min_region_area_m2: float = 0.002  # ours: basins (and so regions) at least this large
    # ours: when the strict seeds above find no region rising a layer above the rest (one
    # basin, or basins merged into one layer), the clustering is run again with the seeds'
    # flatness bound relaxed by these factors in turn, and the first that does is kept. A
    # stack whose layers all slope (a double fold's flap draped over the hinge's roll) or a
    # narrow strip of the layer beneath seeds no second basin at the strict bound. On the
    # 100 benchmark first captures (benchmarks/unfolding_plans.py), 6 of the 8 folded
    # garments the strict seeds see as flat are planned with it, and none of their 100 flat
    # counterparts (--flat) is seen as folded (README, Figures).
    marker_relax_factors: tuple[float, ...] = (2.0, 4.0)
    # ours: the layer threshold. A fold lays one more layer on top: adjacent regions whose
    # border step is smaller than the threshold are one layer, and the highest region must
    # rise at least that much above the rest of the garment. It adapts to the depth noise
    # measured on the working plane next to the garment (``plane_noise``), σ_t:
    #     threshold = max(min_layer_m, noise_sigma_factor · σ_t)
    # noise_sigma_factor = k: ours, 2.5 (about the 99 % two-sided quantile of a normal,
    # 2.58). On the real single Kinect frames (textiles/) σ_t = 2.5–3.7 mm (towel02,
    # blanket01, towel01), so the threshold is 6.2–9.3 mm; those captures plan right for
    # any threshold in about 5.5–9.8 mm (towel02's flap rises 9.8 mm, towel01's 10.4 mm;
    # below 5.5 mm basins of one layer — the depth noise, a flap's hems — stay apart), i.e.
    # for k in about 2.2–2.8. The border steps are medians of many pixels, so k · σ_t is
    # conservative for white noise; the intra-layer steps of real frames are not white
    # noise (hems, the sensor's lateral smearing), hence k is not smaller.
    noise_sigma_factor: float = 2.5
    # min_layer_m: ours, the physical floor with noise-free depth: a step below it is a
    # seam or a wrinkle, not a layer. Half the thinnest layer spacing of the cloth model
    # (its folded layers lie ≥ 4 mm apart, ≈ 3.5 mm after settling; systems/cloth/scenes.py
    # ``fold_radius``) and about two thicknesses of a jersey knit (≈ 1 mm).
    min_layer_m: float = 0.002
    # ours: with no layer step found, the garment is "already unfolded" only if its surface
    # stays this close to a plane (``flatness.surface_relief``, the 95th percentile; at
    # least 3 × the layer threshold in noisy depth): else it is crumpled, not flat. The
    # benchmark's 100 flat captures have 1.2–1.5 mm; heaps left by wrong-way actions rise
    # centimetres.
    flat_relief_m: float = 0.01
    # ours: the table points whose heights give σ_t lie between noise_gap_m (off the
    # garment's ragged edge and flying pixels) and noise_gap_m + noise_ring_m (near enough
    # to share the garment's distance to the sensor) from the garment, in the plane.
    noise_gap_m: float = 0.01
    noise_ring_m: float = 0.05
    step_band_m: float = 0.015  # ours: width of the bands whose heights measure a border step
    # --- §3.3 pick and place ---------------------------------------------------------------
    sample_spacing_m: float = 0.005  # l of eq. 2 (the paper gives no value)
    # ours: the pick moves this far from the highest region's contour onto the flap, along
    # the unfolding direction: the contour runs through the boundary pixels' centres, whose
    # cloth is often the layer beneath or the flap's rounded free edge (on the benchmark
    # captures 12 of the 17 picks off the flap had it within 5 mm). Less than the 1.5 cm
    # that made the closing fingers pinch the layer beneath (pick_place.pick_point).
    pick_inset_m: float = 0.005
    seed: int = 0  # ours: RANSAC and k-means seed (deterministic plans)

    def layer_threshold(self, plane_sigma_m: float) -> float:
        """The layer threshold [m] for the working plane's measured noise σ_t [m]
        (``min_layer_m`` when σ_t is unknown, NaN)."""
        if not math.isfinite(plane_sigma_m):
            return self.min_layer_m
        return max(self.min_layer_m, self.noise_sigma_factor * plane_sigma_m)

    def __post_init__(self) -> None:
        positive = ("plane_threshold_m", "cluster_eps_m", "bucket_spacing_factor",
                    "min_bucket_m", "closing_radius_m", "rdp_epsilon_frac", "gradient_radius_m",
                    "marker_radius_m",
                    "marker_max_step_m", "min_region_area_m2", "min_layer_m", "step_band_m",
                    "flat_relief_m",
                    "marker_step_fraction",
                    "noise_ring_m", "noise_gap_m",
                    "sample_spacing_m", "max_garment_height_m", "min_garment_area_m2")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"UnfoldParams.{name} must be a positive number, got {value!r}")
        if not all(isinstance(f, int | float) and math.isfinite(f) and f > 1
                   for f in self.marker_relax_factors):
            raise ValueError("UnfoldParams.marker_relax_factors must be numbers > 1, got "
                             f"{self.marker_relax_factors!r}")
        for name in ("cluster_voxel_m", "tv_weight_m", "noise_sigma_factor", "pick_inset_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"UnfoldParams.{name} must be ≥ 0, got {value!r}")
        if self.segmentation not in SEGMENTATION_METHODS:
            raise ValueError(f"UnfoldParams.segmentation must be one of {SEGMENTATION_METHODS}"
                             f", got {self.segmentation!r}")
        if not 0 <= self.max_plane_tilt_deg < 90:
            raise ValueError("UnfoldParams.max_plane_tilt_deg must be in [0, 90)")
        if len(self.up_W) != 3 or not all(math.isfinite(v) for v in self.up_W) or not any(
                self.up_W):
            raise ValueError(f"UnfoldParams.up_W must be a finite non-zero 3-vector, got "
                             f"{self.up_W!r}")
        for name in ("ransac_iterations", "max_planes", "min_garment_points", "max_map_cells"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"UnfoldParams.{name} must be at least 1")

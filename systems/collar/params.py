"""Parameters of the collar detector (Ramisa et al. 2012, ``../shared/papers/
ramisa2012_collar_bof_wrinkledness.md``), with the paper's values as defaults where it gives
them (11 × 8 GDH bins, the Jaccard ≤ 0.5 negatives, vocabularies of 32 GDH / 128 SIFT words
as in Fig. 4's legend, the 31-px / 64-bin wrinkledness window). Where the paper is silent
(grid step, patch size, depth-bin width, negatives per image, peak selection, the refinement
windows' offsets) the value is ours and says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from systems.grasp.wrinkledness import WrinklednessParams

FEATURE_SETS = ("sift", "gdh", "both")
SIFT_DIM = 128  # 4 × 4 cells × 8 orientations (§II-A)


def _positive_int(owner: str, name: str, value: object, minimum: int = 1) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{owner}.{name} must be an int ≥ {minimum}, got {value!r}")


def _positive_float(owner: str, name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"{owner}.{name} must be a positive number, got {value!r}")


@dataclass(frozen=True)
class FeatureParams:
    """Dense local features, §II-A.

    The paper samples "every point of a grid that densely covers the image" without giving
    the step or the patch; ours: a grid step of 8 px and a 32-px patch (SIFT's 4 × 4 cells of
    8 px, the usual dense-SIFT bin size; the GDH patch is the 33 × 33 square centred on the
    grid point). ``focal_px`` turns depth into the surface metric of the geodesic distances
    (a pixel at depth z spans z / f metres); 525 px is the Kinect's at 640 × 480, the paper's
    camera. The GDH depth axis is the depth relative to the patch centre, d_i − d_p, in
    ``gdh_depth_bins`` bins of ``gdh_depth_bin_m`` with the centre bin on 0 (3 bins nearer
    than the centre, 4 farther; values beyond the end bins are clipped into them); the
    geodesic axis is 0 … √2 · patch radius (the corner of a flat patch) in pixels at the
    patch's depth, longer distances (across folds) clipped into the last bin. Both axis
    ranges are ours; the bin counts (11 × 8 → 88-d) are the paper's. The depth is smoothed
    (Gaussian, σ = ``gdh_depth_smoothing_px``, ours) before the GDH, so that sensor noise
    does not dominate the surface metric.
    """

    grid_step_px: int = 8  # ours
    patch_px: int = 32  # ours: SIFT 4 × 4 cells of 8 px; GDH patch 2·16 + 1 = 33 px
    focal_px: float = 525.0  # f [px] of the depth camera (Kinect, 640 × 480)
    gdh_geodesic_bins: int = 11  # paper: 11 × 8 discretization
    gdh_depth_bins: int = 8  # paper: 11 × 8 discretization
    gdh_depth_bin_m: float = 0.005  # ours: 5 mm per depth bin
    gdh_min_valid_fraction: float = 0.5  # ours: a GDH needs depth on half its patch
    gdh_depth_smoothing_px: float = 1.0  # ours: Gaussian σ on the depth before the GDH

    def __post_init__(self) -> None:
        _positive_int("FeatureParams", "grid_step_px", self.grid_step_px)
        _positive_int("FeatureParams", "patch_px", self.patch_px, 4)
        _positive_float("FeatureParams", "focal_px", self.focal_px)
        _positive_int("FeatureParams", "gdh_geodesic_bins", self.gdh_geodesic_bins)
        _positive_int("FeatureParams", "gdh_depth_bins", self.gdh_depth_bins)
        _positive_float("FeatureParams", "gdh_depth_bin_m", self.gdh_depth_bin_m)
        if isinstance(self.gdh_depth_smoothing_px, bool) or not (
            isinstance(self.gdh_depth_smoothing_px, int | float)
            and self.gdh_depth_smoothing_px >= 0
        ):
            raise ValueError("FeatureParams.gdh_depth_smoothing_px must be ≥ 0, got "
                             f"{self.gdh_depth_smoothing_px!r}")
        if not 0.0 < self.gdh_min_valid_fraction <= 1.0:
            raise ValueError("FeatureParams.gdh_min_valid_fraction must be in (0, 1], got "
                             f"{self.gdh_min_valid_fraction!r}")

    @property
    def patch_radius_px(self) -> int:
        """Half the patch side: grid points lie at least this far inside the image."""
        return self.patch_px // 2

    @property
    def gdh_dim(self) -> int:
        """11 × 8 = 88 with the paper's bins."""
        return self.gdh_geodesic_bins * self.gdh_depth_bins


@dataclass(frozen=True)
class TrainingParams:
    """Vocabularies (§II-A) and the two classifiers (§II-B, §II-C).

    ``feature_set`` is "sift", "gdh" or "both" (the two BoF histograms concatenated, as in
    Fig. 4). The paper's negatives are "random bounding boxes, sampled from the cloth area,
    that do not have more than 50 % overlap" with the annotation; how many per image is not
    said (ours: 20), nor their shapes (ours: the shapes of the training boxes). A fraction of
    them (ours: ¼) is drawn near an annotated box (a shifted and rescaled copy, still with
    Jaccard ≤ 0.5), so that the χ² SVM of the refinement learns to prefer the well-placed
    window over its neighbours. C of the logistic regression is chosen by cross-validation
    (eq. 2); so is the SVM's (ours: the paper does not say). Both classifiers weigh the two
    classes equally (ours: one positive per image against many negatives).
    """

    feature_set: str = "both"
    sift_vocabulary_size: int = 128  # Fig. 4: "SIFT k128"
    gdh_vocabulary_size: int = 32  # Fig. 4: "GDH k32"
    vocabulary_sample_size: int = 50_000  # ours: descriptors fed to k-means
    kmeans_n_init: int = 2  # ours
    negatives_per_image: int = 20  # ours
    near_negative_fraction: float = 0.25  # ours
    negative_max_jaccard: float = 0.5  # eq. 3: "not more than 50% overlap"
    logistic_Cs: tuple[float, ...] = (0.1, 1.0, 10.0, 100.0, 1000.0, 10000.0)  # C of eq. 2
    svm_Cs: tuple[float, ...] = (0.1, 1.0, 10.0, 100.0)  # ours
    cv_folds: int = 5  # ours
    n_window_shapes: int = 6  # ours: k-means of the training boxes' (log h, log w)
    balanced_classes: bool = True  # ours

    def __post_init__(self) -> None:
        if self.feature_set not in FEATURE_SETS:
            raise ValueError(f"TrainingParams.feature_set must be one of {FEATURE_SETS}, got "
                             f"{self.feature_set!r}")
        for name in ("sift_vocabulary_size", "gdh_vocabulary_size", "vocabulary_sample_size",
                     "kmeans_n_init", "negatives_per_image", "n_window_shapes"):
            _positive_int("TrainingParams", name, getattr(self, name))
        _positive_int("TrainingParams", "cv_folds", self.cv_folds, 2)
        if not 0.0 <= self.near_negative_fraction <= 1.0:
            raise ValueError("TrainingParams.near_negative_fraction must be in [0, 1], got "
                             f"{self.near_negative_fraction!r}")
        if not 0.0 <= self.negative_max_jaccard < 1.0:
            raise ValueError("TrainingParams.negative_max_jaccard must be in [0, 1), got "
                             f"{self.negative_max_jaccard!r}")
        for name in ("logistic_Cs", "svm_Cs"):
            values = getattr(self, name)
            if len(values) == 0 or not all(
                isinstance(c, int | float) and not isinstance(c, bool) and c > 0 for c in values
            ):
                raise ValueError(f"TrainingParams.{name} must be positive numbers, got {values!r}")


@dataclass(frozen=True)
class DetectionParams:
    """Sliding windows and probability map (§II-B), refinement (§II-C), grasp point (§II-D).

    The map value at a grid point is the highest probability (eq. 1) of the windows of the
    training shapes centred there ("the probabilities of all windows are combined in a
    probability map"; the combination is ours). Its local peaks (ours: at least
    ``peak_min_distance_px`` apart, at most ``max_peaks``, the paper's top-5 evaluation) each
    cast windows of every training shape at offsets of −¼, −⅛, 0, ⅛, ¼ of the window's size
    in each direction (ours: on synthetic scenes this grid localised better than ±¼ alone);
    the χ² SVM's best window per peak is the detection, and
    detections overlapping a better one by Jaccard > ``nms_jaccard`` are dropped (ours).
    ``min_probability`` (ours, default 0: "a window would still be selected, even if it had
    a low classifier score", §III) drops weaker peaks.
    """

    window_stride_cells: int = 1  # ours: windows centred on every grid point
    max_peaks: int = 5  # ours: the paper evaluates the top 5 windows
    peak_min_distance_px: int = 24  # ours
    min_probability: float = 0.0  # ours
    refine: bool = True  # §II-C on (False: the best logistic window per peak, Fig. 4d)
    refine_offset_fraction: float = 0.125  # ours
    refine_offset_steps: int = 2  # ours: offsets −2 … +2 × fraction × size
    nms_jaccard: float = 0.5  # ours
    wrinkledness: WrinklednessParams = field(default_factory=WrinklednessParams)  # §II-D

    def __post_init__(self) -> None:
        _positive_int("DetectionParams", "window_stride_cells", self.window_stride_cells)
        _positive_int("DetectionParams", "max_peaks", self.max_peaks)
        _positive_int("DetectionParams", "peak_min_distance_px", self.peak_min_distance_px, 0)
        _positive_int("DetectionParams", "refine_offset_steps", self.refine_offset_steps, 0)
        if not 0.0 <= self.min_probability <= 1.0:
            raise ValueError("DetectionParams.min_probability must be in [0, 1], got "
                             f"{self.min_probability!r}")
        if not 0.0 <= self.refine_offset_fraction < 1.0:
            raise ValueError("DetectionParams.refine_offset_fraction must be in [0, 1), got "
                             f"{self.refine_offset_fraction!r}")
        if not 0.0 < self.nms_jaccard <= 1.0:
            raise ValueError(f"DetectionParams.nms_jaccard must be in (0, 1], got "
                             f"{self.nms_jaccard!r}")
        if not isinstance(self.wrinkledness, WrinklednessParams):
            raise ValueError("DetectionParams.wrinkledness must be a WrinklednessParams")


@dataclass(frozen=True)
class CollarParams:
    """Everything :func:`systems.collar.train.train_collar_detector` needs; the model keeps
    the feature and detection parts so that detection computes the same features."""

    features: FeatureParams = field(default_factory=FeatureParams)
    training: TrainingParams = field(default_factory=TrainingParams)
    detection: DetectionParams = field(default_factory=DetectionParams)

    def __post_init__(self) -> None:
        for name, cls in (("features", FeatureParams), ("training", TrainingParams),
                          ("detection", DetectionParams)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"CollarParams.{name} must be a {cls.__name__}")

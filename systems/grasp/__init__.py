"""Grasp selection for cloth.

* ``method="entropy"`` — the point-cloud paper (``pointcloud_grasp_poses_entropy.md``):
  bin segmentation, MLS normals, convexity and depth maps, weighted entropy (eq. 2),
  Algorithm 1 wrinkle curves, one pose per wrinkle (:mod:`systems.grasp.entropy_method`);
* ``method="mgac"`` — the washer-loading paper §2.1 (``washing_machine_loading_mgac.md``):
  SW-filter, morphological geodesic active contours, cluster merging, weighted centroids
  (:mod:`systems.grasp.mgac`);
* ``method="wrinkledness"`` — Ramisa et al. 2012 §II-D: normal-orientation entropy on a depth
  image (:mod:`systems.grasp.wrinkledness`), also the graspability layer of a collar
  detector;
* :class:`GraspSelector` — the Drake system around all three.

Every method returns a :class:`GraspResult`: ranked :class:`GraspCandidate`\\ s, or the
explicit empty result with its ``status`` and ``reason``.
"""

from systems.grasp.bin_segmentation import BinParams, BinSegmentation, segment_bin, segment_scene
from systems.grasp.cloud import CameraIntrinsics, depth_to_points, read_organized_pcd
from systems.grasp.entropy_method import (
    EntropyGraspParams,
    EntropyPipeline,
    entropy_pipeline,
    select_grasps_entropy,
)
from systems.grasp.grasp_selector_system import GraspSelector
from systems.grasp.mgac import MgacParams, merge_clusters, select_grasps_mgac, sw_filter
from systems.grasp.types import METHODS, GraspCandidate, GraspMaps, GraspResult
from systems.grasp.wrinkledness import (
    WrinklednessParams,
    WrinklednessPeak,
    highest_wrinkledness_point,
    select_grasps_wrinkledness,
    wrinkledness_map,
)
from systems.grasp.wrinkles import CurveParams, PoseParams, fit_wrinkle_curves, wrinkle_pose

__all__ = [
    "METHODS",
    "BinParams",
    "BinSegmentation",
    "CameraIntrinsics",
    "CurveParams",
    "EntropyGraspParams",
    "EntropyPipeline",
    "GraspCandidate",
    "GraspMaps",
    "GraspResult",
    "GraspSelector",
    "MgacParams",
    "PoseParams",
    "WrinklednessParams",
    "WrinklednessPeak",
    "depth_to_points",
    "entropy_pipeline",
    "fit_wrinkle_curves",
    "highest_wrinkledness_point",
    "merge_clusters",
    "read_organized_pcd",
    "segment_bin",
    "segment_scene",
    "select_grasps_entropy",
    "select_grasps_mgac",
    "select_grasps_wrinkledness",
    "sw_filter",
    "wrinkle_pose",
    "wrinkledness_map",
]

"""Model-less ironing (Estévez et al., §4): WiLD path planning and hybrid force control.

Pure functions (numpy / Open3D in, small frozen dataclasses out):

* ``fusion``: ``depth_to_cloud``, ``fuse_depth_views`` / ``fuse_with_params`` (TSDF fusion
  of depth views, ``FusionParams``);
* ``segmentation``: ``segment_garment`` (board plane by RANSAC, colour k-means, Euclidean
  clustering; §4.1, eqs. 5–6);
* ``wild``: ``wild_descriptor`` / ``estimate_normals`` / ``compute_wild`` (eq. 7);
* ``rsd``: ``rsd_descriptor`` (the RSD baseline, minimum radius);
* ``projection``: z-buffer projection, closing, eq. 8 band, regions;
* ``path``: Zhang–Suen skeleton, skeleton graph, DFS path;
* ``wrinkleness``: ``wrinkleness`` (eq. 11) and ``jaccard_index`` (the JSI of eq. 10);
* ``planner``: ``plan_ironing(cloud_W, params) -> IroningPlan`` (all of §4.1);
* ``force_control``: ``force_control_step(state, measurement, params)`` (§4.2, eq. 9).

Drake systems (imported from their modules): ``fusion_system.TsdfFusion`` (N depth views →
one fused cloud), ``wild_system.WiLDPathPlanner``,
``hybrid_force_controller.HybridForceController``.
"""

from systems.ironing.force_control import (
    ForceControlCommand,
    ForceControlParams,
    ForceControlState,
    ForceMeasurement,
    Phase,
    force_control_step,
    iron_force_z,
)
from systems.ironing.fusion import (
    CameraIntrinsics,
    FusionParams,
    depth_to_cloud,
    fuse_depth_views,
    fuse_with_params,
)
from systems.ironing.planner import IroningPlan, PlannerParams, plan_ironing
from systems.ironing.rsd import RsdParams, rsd_descriptor
from systems.ironing.segmentation import SegmentationParams, segment_garment
from systems.ironing.wild import WildParams, wild_descriptor

__all__ = [
    "CameraIntrinsics",
    "ForceControlCommand",
    "ForceControlParams",
    "ForceControlState",
    "ForceMeasurement",
    "FusionParams",
    "IroningPlan",
    "Phase",
    "PlannerParams",
    "RsdParams",
    "SegmentationParams",
    "WildParams",
    "depth_to_cloud",
    "force_control_step",
    "fuse_depth_views",
    "fuse_with_params",
    "iron_force_z",
    "plan_ironing",
    "rsd_descriptor",
    "segment_garment",
    "wild_descriptor",
]

"""Contour tracing of flat, limp cloth with a finger camera (Osawa, Kanou & Yamada 2014).

Pure functions: ``local_image`` (§3.3), ``tracing_law`` (§3.2, chain joining), ``corners``
(eq. 4, §4.1), ``form`` (§3.4, eqs. 5–9 and 11), ``tracing_cycle`` (one cycle with corners and
regrasps), ``acquisition`` (closed trace → developed and converged shapes, figures),
``finger_view`` (the back-lit finger image of a flat piece), ``kinematic_trace`` (an exact
hand, for benchmarks), ``pose_ik`` (full-pose IK). Drake systems: ``contour_tracer``
(image-only tracer) and ``dual_arm`` (the two-arm task state machine).
"""

from systems.contour.acquisition import (
    AcquisitionParams,
    ShapeAcquisition,
    ShapeReport,
    acquire_shape,
    shape_report,
)
from systems.contour.corners import CornerParams, Corners, curvature, detect_corners
from systems.contour.form import (
    DevelopedShape,
    Discrepancy,
    DiscrepancyParams,
    FormCorrection,
    FormParams,
    correct_form,
    developed_shape_from_contour,
    end_point,
    end_point_jacobian,
    shape_discrepancy,
)
from systems.contour.local_image import (
    FingerCameraGeometry,
    LocalContour,
    LocalImageParams,
    extract_local_contour,
    freeman_chain,
)
from systems.contour.tracing_cycle import CycleDecision, CycleParams, plan_cycle
from systems.contour.tracing_law import (
    TracingCommand,
    TracingParams,
    chain_to_pixels,
    chain_to_points_m,
    join_chain_codes,
    segment_headings,
    tracing_command,
)

__all__ = [
    "AcquisitionParams",
    "CornerParams",
    "Corners",
    "CycleDecision",
    "CycleParams",
    "DevelopedShape",
    "Discrepancy",
    "DiscrepancyParams",
    "FingerCameraGeometry",
    "FormCorrection",
    "FormParams",
    "LocalContour",
    "LocalImageParams",
    "ShapeAcquisition",
    "ShapeReport",
    "TracingCommand",
    "TracingParams",
    "acquire_shape",
    "chain_to_pixels",
    "chain_to_points_m",
    "correct_form",
    "curvature",
    "detect_corners",
    "developed_shape_from_contour",
    "end_point",
    "end_point_jacobian",
    "extract_local_contour",
    "freeman_chain",
    "join_chain_codes",
    "plan_cycle",
    "segment_headings",
    "shape_discrepancy",
    "shape_report",
    "tracing_command",
]

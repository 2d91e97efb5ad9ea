"""Contour tracing of flat, limp cloth with a finger camera (Osawa, Kanou & Yamada 2014).

Pure functions: ``local_image`` (§3.3), ``tracing_law`` (§3.2, chain joining), ``corners``
(eq. 4, §4.1), ``form`` (§3.4, eqs. 5–9 and 11); the Drake wrapper: ``contour_tracer``.
"""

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
    "CornerParams",
    "Corners",
    "DevelopedShape",
    "Discrepancy",
    "DiscrepancyParams",
    "FingerCameraGeometry",
    "FormCorrection",
    "FormParams",
    "LocalContour",
    "LocalImageParams",
    "TracingCommand",
    "TracingParams",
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
    "segment_headings",
    "shape_discrepancy",
    "tracing_command",
]

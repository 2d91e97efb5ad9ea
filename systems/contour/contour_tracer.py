"""``ContourTracer``: the finger-camera contour tracing of Osawa, Kanou & Yamada 2014 as a
thin Drake system over ``local_image``, ``tracing_law``, ``corners`` and ``form``.

Every ``TracingParams.cycle_s`` it processes the current finger image (§3.3), appends the
image's P_k → P_m chain code to the traced contour (p_m^{j−1} = p_k^j), and holds the cycle's
tracing command (eqs. 1–3) until the next image. The traced contour, its corners (eq. 4) and
the developed shape (§3.4, uncorrected) are computed lazily from that state.

Assumptions the caller must meet (the lead's diagram / state machine):

* the arm executes each ``tracing_command`` over one cycle (the body twist it holds), so
  that consecutive images satisfy the paper's p_m^{j−1} = p_k^j; the camera's heading for
  each image is dead-reckoned from the commanded turns;
* the hand is not moved otherwise (no regrasp) while the trace accumulates; a new trace
  needs a new context (or state reset to ``TraceState.initial()``).

Correcting the developed shape (``form.correct_form``) and E_H are left to the caller: they
only make sense once the trace has returned to its start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State
from pydrake.systems.sensors import ImageRgba8U

from systems.contour.corners import CornerParams, Corners, detect_corners
from systems.contour.form import DevelopedShape, developed_shape_from_contour
from systems.contour.local_image import LocalContour, LocalImageParams, extract_local_contour
from systems.contour.tracing_law import (
    TracingCommand,
    TracingParams,
    chain_to_points_m,
    tracing_command,
)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class TraceState:
    """What the tracer remembers between images (its abstract state)."""

    chain: NDArray[np.uint8]  # joined Freeman codes from the first P_k
    headings_rad: NDArray[np.float64]  # camera turn about z_c (vs. image 1) per code
    heading_rad: float  # the camera's current turn (sum of the commanded turns)
    start_px: NDArray[np.int64] | None  # P_k of the first traced image, [row, col]
    images: int  # images processed
    images_lost: int  # of which lost contours
    last: LocalContour  # the latest image's local contour

    @classmethod
    def initial(cls) -> TraceState:
        return cls(_frozen(np.zeros(0, np.uint8)), _frozen(np.zeros(0)), 0.0, None, 0, 0,
                   LocalContour.lost("no image processed yet"))

    def points_m(self, local: LocalImageParams) -> NDArray[np.float64]:
        """The traced contour in metres, frame D of the first image, from its P_k."""
        if self.start_px is None:
            return np.zeros((0, 2))
        return chain_to_points_m(self.chain, local.camera, headings_rad=self.headings_rad)

    def advanced(self, lc: LocalContour, command: TracingCommand) -> TraceState:
        """The state after processing image ``lc`` whose command is ``command``."""
        if not lc.ok:
            return TraceState(self.chain, self.headings_rad, self.heading_rad, self.start_px,
                              self.images + 1, self.images_lost + 1, lc)
        seg = lc.segment_chain
        return TraceState(
            _frozen(np.concatenate([self.chain, seg]).astype(np.uint8)),
            _frozen(np.concatenate([self.headings_rad, np.full(len(seg), self.heading_rad)])),
            self.heading_rad + command.turn_rad,
            self.start_px if self.start_px is not None
            else _frozen(np.asarray(lc.P_k_px, np.int64).copy()),
            self.images + 1, self.images_lost, lc)


class ContourTracer(LeafSystem):
    """Traces a cloth edge with the finger camera (Osawa et al. 2014, §3.2–3.4).

    .. pydrake_system::

        name: ContourTracer
        input_ports:
        - finger_image
        output_ports:
        - tracing_command
        - trace
        - corners
        - developed_shape

    - ``finger_image``: ``ImageRgba8U`` of the finger camera (the station's
      ``finger_camera.rgb_image``), read once per cycle.
    - ``tracing_command``: 7-vector [ω_C (3), v_C (3), g_w]: the finger camera frame's
      spatial velocity expressed in that frame (rad/s, m/s; ``TracingCommand.V_C``) to hold
      over the cycle, and the grip width (m, eq. 3). Zero velocity when the contour is lost.
    - ``trace``: ``TraceState`` (joined chain, headings, the latest ``LocalContour`` with
      its lost-contour reason, counts).
    - ``corners``: ``Corners`` of the traced contour (eq. 4, §4.1), points in metres (D).
    - ``developed_shape``: ``DevelopedShape`` with nodes at the trace's start, its corners
      (θ_i from eq. 4) and its current end; not corrected.
    """

    def __init__(self, local: LocalImageParams | None = None,
                 tracing: TracingParams | None = None,
                 corners: CornerParams | None = None) -> None:
        super().__init__()
        self._local = LocalImageParams() if local is None else local
        self._tracing = TracingParams() if tracing is None else tracing
        self._corners = CornerParams() if corners is None else corners
        for name, value, kind in (("local", self._local, LocalImageParams),
                                  ("tracing", self._tracing, TracingParams),
                                  ("corners", self._corners, CornerParams)):
            if not isinstance(value, kind):
                raise ValueError(f"ContourTracer: {name} must be a {kind.__name__}")
        cam = self._local.camera
        self._image_port = self.DeclareAbstractInputPort(
            "finger_image", AbstractValue.Make(ImageRgba8U(cam.width_px, cam.height_px)))
        self._state_index = self.DeclareAbstractState(AbstractValue.Make(TraceState.initial()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._tracing.cycle_s, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort("tracing_command", 7, self._calc_command,
                                     prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "trace", lambda: AbstractValue.Make(TraceState.initial()), self._calc_trace,
            prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "corners", lambda: AbstractValue.Make(Corners.none("")), self._calc_corners,
            prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "developed_shape", lambda: AbstractValue.Make(DevelopedShape.empty("")),
            self._calc_shape, prerequisites_of_calc=ticket)

    def _trace(self, context: Context) -> TraceState:
        return context.get_abstract_state(self._state_index).get_value()

    def _update(self, context: Context, state: State) -> None:
        image = self._image_port.Eval(context)
        lc = extract_local_contour(image.data, self._local)
        new = self._trace(context).advanced(lc, tracing_command(lc, self._tracing))
        state.get_mutable_abstract_state(self._state_index).set_value(new)

    def _calc_command(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(tracing_command(self._trace(context).last, self._tracing)
                             .as_vector())

    def _calc_trace(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._trace(context))

    def _calc_corners(self, context: Context, output: AbstractValue) -> None:
        trace = self._trace(context)
        if trace.start_px is None:
            output.set_value(Corners.none("no contour traced yet"))
            return
        output.set_value(detect_corners(trace.points_m(self._local), self._corners))

    def _calc_shape(self, context: Context, output: AbstractValue) -> None:
        trace = self._trace(context)
        if trace.start_px is None or len(trace.chain) == 0:
            output.set_value(DevelopedShape.empty("no contour traced yet"))
            return
        pts = trace.points_m(self._local)
        corners = detect_corners(pts, self._corners)
        output.set_value(developed_shape_from_contour(pts, corners.indices, corners.theta_rad))

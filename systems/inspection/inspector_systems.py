"""``DrumInspector`` and ``FloorInspector``: the Drake systems around
:func:`~systems.inspection.drum.inspect_drum` (§2.2) and
:func:`~systems.inspection.floor.inspect_floor` (§2.3).

The reference image (I_od, I_of: "prior to the loading process, an image is captured ...
and used as a reference") is the only thing that changes over time, so it is the systems'
only state: an abstract state holding the latched RGB image (or nothing yet). It is latched
by a periodic unrestricted update (every ``update_period_s``, by default the webcams' 10 Hz):

* if the optional ``capture_reference`` input is connected, at every tick where it is
  > 0.5 (the task state machine raises it while the arm is clear and before loading, and
  can raise it again to re-take the reference);
* if it is not connected, once: at the first tick at or after ``reference_time_s`` (the
  station's first frames, before anything has moved);
* an all-black image (a camera that has not delivered a frame yet) is never latched.

A reference can also be given at construction (``reference_image=``, e.g. a stored capture on
hardware); the update then only replaces it on request. The report output is computed
lazily from the image, the camera pose and the reference (cached on exactly those).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    LeafSystem,
    State,
)
from pydrake.systems.sensors import CameraInfo, ImageRgba8U

from systems.camera import CameraIntrinsics
from systems.inspection.drum import DrumParams, inspect_drum
from systems.inspection.floor import FloorParams, inspect_floor
from systems.inspection.projection import as_rgb
from systems.inspection.types import STATUS_NO_REFERENCE, DrumReport, FloorReport


class _Reference:
    """The latched reference image (read-only RGB array) or None; abstract-state payload."""

    __slots__ = ("rgb",)

    def __init__(self, rgb=None) -> None:
        self.rgb = rgb

    def __deepcopy__(self, memo):  # the array is read-only: contexts can share it
        return _Reference(self.rgb)


class _ReferenceInspector(LeafSystem):
    """rgb_image + X_WC + a latched reference image → one report (shared machinery)."""

    def __init__(self, camera_info, *, X_WC, reference_image, reference_time_s,
                 update_period_s, empty_report, report_name) -> None:
        super().__init__()
        self._k = (camera_info if isinstance(camera_info, CameraIntrinsics)
                   else CameraIntrinsics.from_camera_info(camera_info))
        if X_WC is not None and not isinstance(X_WC, RigidTransform):
            raise ValueError(f"X_WC must be a RigidTransform, got {type(X_WC).__name__}")
        if not (np.isfinite(update_period_s) and update_period_s > 0):
            raise ValueError(f"update_period_s must be positive, got {update_period_s!r}")
        if not np.isfinite(reference_time_s) or reference_time_s < 0:
            raise ValueError(f"reference_time_s must be >= 0, got {reference_time_s!r}")
        initial = None
        if reference_image is not None:
            initial = as_rgb(reference_image, "reference_image", self._k).copy()
            initial.setflags(write=False)
        self._default_X_WC = X_WC
        self._reference_time_s = float(reference_time_s)
        w, h = self._k.width, self._k.height
        self._rgb = self.DeclareAbstractInputPort("rgb_image",
                                                  AbstractValue.Make(ImageRgba8U(w, h)))
        self._pose = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        self._capture = self.DeclareVectorInputPort("capture_reference", BasicVector(1))
        self._ref_index = self.DeclareAbstractState(AbstractValue.Make(_Reference(initial)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(update_period_s, 0.0, self._latch)
        self.DeclareAbstractOutputPort(
            report_name, lambda: AbstractValue.Make(empty_report), self._calc_report,
            prerequisites_of_calc={self.input_port_ticket(self._rgb.get_index()),
                                   self.input_port_ticket(self._pose.get_index()),
                                   self.abstract_state_ticket(self._ref_index)})

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._k

    def reference(self, context: Context):
        """The latched reference image (H × W × 3 RGB, read-only) or None."""
        return context.get_abstract_state(self._ref_index).get_value().rgb

    def set_reference(self, context: Context, image) -> None:
        """Latches ``image`` (H × W × 3/4 uint8, e.g. a stored capture of the empty scene)
        as the reference in ``context``, as if taken now.

        Raises:
            ValueError: an image of another shape or dtype than the camera's.
        """
        rgb = as_rgb(image, "reference image", self._k).copy()
        rgb.setflags(write=False)
        context.get_mutable_abstract_state(self._ref_index).set_value(_Reference(rgb))

    def _image(self, context: Context):
        return as_rgb(self._rgb.Eval(context).data, "rgb_image", self._k)

    def _X_WC(self, context: Context) -> RigidTransform:
        if self._pose.HasValue(context):
            return self._pose.Eval(context)
        if self._default_X_WC is None:
            raise ValueError(f"{type(self).__name__}: the X_WC input port is not connected "
                             "and no X_WC was given at construction")
        return self._default_X_WC

    def _latch(self, context: Context, state: State) -> EventStatus:
        if self._capture.HasValue(context):
            wanted = self._capture.Eval(context)[0] > 0.5
        else:
            wanted = (self.reference(context) is None
                      and context.get_time() >= self._reference_time_s - 1e-12)
        if not wanted:
            return EventStatus.DidNothing()
        rgb = self._image(context)
        if not rgb.any():  # no frame from the camera yet
            return EventStatus.DidNothing()
        rgb = rgb.copy()
        rgb.setflags(write=False)
        state.get_mutable_abstract_state(self._ref_index).set_value(_Reference(rgb))
        return EventStatus.Succeeded()

    def _calc_report(self, context: Context, value: AbstractValue) -> None:
        raise NotImplementedError


class DrumInspector(_ReferenceInspector):
    """Checks the drum opening for an item partly outside (``washing_machine_loading_mgac.md``
    §2.2), on the 2D camera facing the washer.

    .. pydrake_system::

        name: DrumInspector
        input_ports:
        - rgb_image
        - X_WC
        - capture_reference
        output_ports:
        - drum_report

    Inputs: ``rgb_image`` (``ImageRgba8U``), ``X_WC`` (``RigidTransform``, the camera's pose;
    if unconnected, the ``X_WC`` given at construction), ``capture_reference`` (1-vector,
    optional: > 0.5 latches the current image as the empty-drum reference I_od at the next
    update tick; unconnected: latched once at ``reference_time_s``).

    Output: ``drum_report`` (:class:`~systems.inspection.types.DrumReport`): whether an item
    is partly outside, where (image and 3D) and a grasp point on it; the drum's pose from the
    AprilTag; or the explicit empty result (``tag_not_found``: the tag is covered or out of
    view; ``no_reference``: located, but no reference latched yet). Diagnostic images ride
    along in ``report.images`` when ``keep_images``.

    State: the latched reference image (abstract).
    """

    def __init__(self, camera_info: CameraInfo | CameraIntrinsics,
                 params: DrumParams | None = None, *, X_WC: RigidTransform | None = None,
                 reference_image=None, reference_time_s: float = 0.1,
                 update_period_s: float = 0.1, keep_images: bool = True) -> None:
        """
        Args:
            camera_info: the camera's intrinsics.
            params: :class:`DrumParams` (default: the paper's values, the bundled washer).
            X_WC: the camera pose used while the ``X_WC`` port is unconnected.
            reference_image: an initial I_od (H × W × 3/4 uint8), or None.
            reference_time_s: with ``capture_reference`` unconnected, the time from which
                the first rendered image is latched as I_od.
            update_period_s: the latch's period.
            keep_images: attach the diagnostic images to each report.

        Raises:
            ValueError: bad intrinsics, parameters, pose or reference image.
        """
        params = params if params is not None else DrumParams()
        if not isinstance(params, DrumParams):
            raise ValueError(f"params must be DrumParams, got {type(params).__name__}")
        super().__init__(camera_info, X_WC=X_WC, reference_image=reference_image,
                         reference_time_s=reference_time_s, update_period_s=update_period_s,
                         empty_report=DrumReport.empty(STATUS_NO_REFERENCE, "not computed"),
                         report_name="drum_report")
        self._params = params
        self._keep_images = keep_images

    def _calc_report(self, context: Context, value: AbstractValue) -> None:
        value.set_value(inspect_drum(self._image(context), self.reference(context), self._k,
                                     self._X_WC(context), self._params,
                                     keep_images=self._keep_images))


class FloorInspector(_ReferenceInspector):
    """Checks the floor for a fallen item (``washing_machine_loading_mgac.md`` §2.3), on the
    2D camera looking at the floor in front of the washer.

    .. pydrake_system::

        name: FloorInspector
        input_ports:
        - rgb_image
        - X_WC
        - capture_reference
        output_ports:
        - floor_report

    Inputs as :class:`DrumInspector`'s (the reference is the empty floor I_of).

    Output: ``floor_report`` (:class:`~systems.inspection.types.FloorReport`): the fallen-item
    flag and a grasp point on the item (3D on the floor plane), or the explicit empty result
    (``no_reference``).

    State: the latched reference image (abstract).
    """

    def __init__(self, camera_info: CameraInfo | CameraIntrinsics,
                 params: FloorParams | None = None, *, X_WC: RigidTransform | None = None,
                 roi=None, reference_image=None, reference_time_s: float = 0.1,
                 update_period_s: float = 0.1, keep_images: bool = True) -> None:
        """
        Args:
            camera_info: the camera's intrinsics.
            params: :class:`FloorParams` (default: the paper's values).
            X_WC: the camera pose used while the ``X_WC`` port is unconnected.
            roi: optional H × W mask of the pixels to inspect (e.g. the floor area).
            reference_image, reference_time_s, update_period_s, keep_images: as
                :class:`DrumInspector`'s.

        Raises:
            ValueError: bad intrinsics, parameters, pose, ROI or reference image.
        """
        params = params if params is not None else FloorParams()
        if not isinstance(params, FloorParams):
            raise ValueError(f"params must be FloorParams, got {type(params).__name__}")
        super().__init__(camera_info, X_WC=X_WC, reference_image=reference_image,
                         reference_time_s=reference_time_s, update_period_s=update_period_s,
                         empty_report=FloorReport.empty(STATUS_NO_REFERENCE, "not computed"),
                         report_name="floor_report")
        self._params = params
        self._keep_images = keep_images
        if roi is not None:
            roi = np.asarray(roi)
            if roi.shape != (self._k.height, self._k.width):
                raise ValueError(f"roi must be {self._k.height}×{self._k.width}, got "
                                 f"{roi.shape}")
            roi = roi.astype(bool)
        self._roi = roi

    def _calc_report(self, context: Context, value: AbstractValue) -> None:
        reference = self.reference(context)
        if reference is None:
            value.set_value(FloorReport.empty(STATUS_NO_REFERENCE,
                                              "no empty-floor reference image yet"))
            return
        value.set_value(inspect_floor(self._image(context), reference, self._k,
                                      self._X_WC(context), self._params, roi=self._roi,
                                      keep_images=self._keep_images))

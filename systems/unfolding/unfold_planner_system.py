"""``UnfoldPlanner``: the §3 unfolding planner (``plan_unfold``) as a Drake system."""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, LeafSystem, ValueProducer
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.camera import CameraIntrinsics
from systems.unfolding.params import UnfoldParams
from systems.unfolding.planner import UnfoldPlan, plan_unfold_depth


class UnfoldPlanner(LeafSystem):
    """Plans one unfolding action (Estévez et al. §3: height-map segmentation, watershed
    clustering, bumpiness of candidate paths → pick and place points) from a depth image.

    .. pydrake_system::

        name: UnfoldPlanner
        input_ports:
        - depth_image
        - X_WC
        - rgb_image (optional)
        output_ports:
        - plan

    Inputs: ``depth_image`` (``ImageDepth32F``, metres; NaN, 0 and ±inf are "no return"),
    ``X_WC`` (``RigidTransform``, the camera's pose in a world whose ``params.up_W`` is up),
    and ``rgb_image`` (``ImageRgba8U`` registered with the depth image; when connected it
    drives the garment segmentation, see ``garment_points``). The intrinsics are given at
    construction.

    Output: ``plan`` (``UnfoldPlan``; ``status`` "ok", "already unfolded", "no garment" or
    "failed"; world pick and place points, the fold edge, the stage booleans and the
    diagnostic pictures), computed lazily in one cache entry whose prerequisites are the
    input ports. ``systems.unfolding.image_points.to_image_px`` maps its world points back
    onto the depth image. The system has no state.
    """

    def __init__(self, camera_info: CameraInfo | CameraIntrinsics,
                 params: UnfoldParams | None = None) -> None:
        super().__init__()
        self._intrinsics = (camera_info if isinstance(camera_info, CameraIntrinsics)
                            else CameraIntrinsics.from_camera_info(camera_info))
        self._params = UnfoldParams() if params is None else params
        if not isinstance(self._params, UnfoldParams):
            raise ValueError(f"params must be UnfoldParams, got {type(params).__name__}")
        w, h = self._intrinsics.width, self._intrinsics.height
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(w, h)))
        self._pose = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        self._rgb = self.DeclareAbstractInputPort(
            "rgb_image", AbstractValue.Make(ImageRgba8U(w, h)))
        empty = UnfoldPlan.no_garment("not computed")
        self._cache = self.DeclareCacheEntry(
            description="unfold plan",
            value_producer=ValueProducer(allocate=AbstractValue.Make(empty).Clone,
                                         calc=self._calc_plan),
            prerequisites_of_calc={self.input_port_ticket(p.get_index())
                                   for p in (self._depth, self._pose, self._rgb)})
        self.DeclareAbstractOutputPort(
            "plan", lambda: AbstractValue.Make(empty), self._output_plan,
            prerequisites_of_calc={self._cache.ticket()})

    @property
    def params(self) -> UnfoldParams:
        return self._params

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def _calc_plan(self, context: Context, value: AbstractValue) -> None:
        if not self._pose.HasValue(context):
            raise ValueError("UnfoldPlanner: the X_WC input port is not connected")
        if not self._depth.HasValue(context):
            raise ValueError("UnfoldPlanner: the depth_image input port is not connected")
        rgb = self._rgb.Eval(context).data[:, :, :3] if self._rgb.HasValue(context) else None
        value.set_value(plan_unfold_depth(self._depth.Eval(context).data[:, :, 0],
                                          self._intrinsics,
                                          self._pose.Eval(context).GetAsMatrix4(),
                                          self._params, rgb))

    def _output_plan(self, context: Context, value: AbstractValue) -> None:
        value.set_value(self._cache.Eval(context))

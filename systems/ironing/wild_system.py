"""``WiLDPathPlanner``: the §4.1 planner (``plan_ironing``) as a Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.perception import PointCloud
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.ironing.clouds import cloud_arrays, from_drake_point_cloud
from systems.ironing.fusion import CameraIntrinsics, depth_to_cloud
from systems.ironing.planner import IroningPlan, PlannerParams, plan_ironing


class WiLDPathPlanner(LeafSystem):
    """Plans the ironing path over the largest wrinkle of the garment on the board
    (Estévez et al. §4.1: segmentation, WiLD eq. 7, eq. 8 band, skeleton path; wrinkleness
    eq. 11), from a world-frame point cloud or from a depth image and its camera pose.

    .. pydrake_system::

        name: WiLDPathPlanner
        input_ports:
        - point_cloud (cloud mode)
        - depth_image (depth mode)
        - camera_pose (depth mode)
        - color_image (depth mode, optional)
        output_ports:
        - plan
        - ironing_path
        - wrinkleness
        - wrinkle_mask
        - wild_image

    Cloud mode (``camera_info=None``): ``point_cloud`` is a ``pydrake.perception.PointCloud``
    in the world frame (e.g. from ``DepthImageToPointCloud`` with its ``camera_pose`` input
    connected); its RGB, when present, drives the colour segmentation. Depth mode
    (``camera_info`` given, fixed intrinsics): ``depth_image`` is an ``ImageDepth32F`` in
    metres, ``camera_pose`` the ``RigidTransform`` X_WC, and the optional ``color_image`` an
    ``ImageRgba8U`` registered with the depth image (without it, the board-plane region
    stands in for the garment; see ``segmentation``).

    Outputs, computed lazily from one cached plan that depends only on the inputs:
    ``plan`` (``IroningPlan``), ``ironing_path`` (numpy (K, 3) world waypoints, K = 0 when
    there is nothing to iron), ``wrinkleness`` (1-vector, eq. 11; NaN without a garment),
    ``wrinkle_mask`` (numpy bool (H, W), eq. 8) and ``wild_image`` (numpy float (H, W)).
    In depth mode the plan's ``path_input_index`` are depth-image pixels: (row, col) =
    divmod(index, width).
    """

    def __init__(self, params: PlannerParams | None = None,
                 camera_info: CameraInfo | CameraIntrinsics | None = None):
        super().__init__()
        self._params = PlannerParams() if params is None else params
        inputs = []
        if camera_info is None:
            self._intrinsics = None
            self._cloud = self.DeclareAbstractInputPort("point_cloud",
                                                        AbstractValue.Make(PointCloud()))
            inputs = [self._cloud]
        else:
            self._intrinsics = (camera_info if isinstance(camera_info, CameraIntrinsics)
                                else CameraIntrinsics.from_camera_info(camera_info))
            w, h = self._intrinsics.width, self._intrinsics.height
            self._depth = self.DeclareAbstractInputPort(
                "depth_image", AbstractValue.Make(ImageDepth32F(w, h)))
            self._pose = self.DeclareAbstractInputPort(
                "camera_pose", AbstractValue.Make(RigidTransform()))
            self._color = self.DeclareAbstractInputPort(
                "color_image", AbstractValue.Make(ImageRgba8U(w, h)))
            inputs = [self._depth, self._pose, self._color]
        tickets = {self.input_port_ticket(port.get_index()) for port in inputs}
        self._plan_cache = self.DeclareCacheEntry(
            "ironing plan",
            ValueProducer(allocate=lambda: AbstractValue.Make(IroningPlan.empty("no input")),
                          calc=self._calc_plan_cache),
            prerequisites_of_calc=tickets)
        plan_ticket = {self._plan_cache.ticket()}
        self.DeclareAbstractOutputPort(
            "plan", lambda: AbstractValue.Make(IroningPlan.empty("no input")),
            self._calc_plan, prerequisites_of_calc=plan_ticket)
        self.DeclareAbstractOutputPort(
            "ironing_path", lambda: AbstractValue.Make(np.zeros((0, 3))),
            self._calc_path, prerequisites_of_calc=plan_ticket)
        self.DeclareVectorOutputPort("wrinkleness", 1, self._calc_wrinkleness,
                                     prerequisites_of_calc=plan_ticket)
        self.DeclareAbstractOutputPort(
            "wrinkle_mask", lambda: AbstractValue.Make(np.zeros((0, 0), dtype=bool)),
            self._calc_mask, prerequisites_of_calc=plan_ticket)
        self.DeclareAbstractOutputPort(
            "wild_image", lambda: AbstractValue.Make(np.zeros((0, 0))),
            self._calc_wild_image, prerequisites_of_calc=plan_ticket)

    @property
    def params(self) -> PlannerParams:
        return self._params

    def _calc_plan_cache(self, context, value: AbstractValue) -> None:
        if self._intrinsics is None:
            cloud = from_drake_point_cloud(self._cloud.Eval(context))
            arrays = cloud_arrays(cloud)
        else:
            depth = self._depth.Eval(context)
            X_WC = self._pose.Eval(context)
            colors = None
            if self._color.HasValue(context):
                colors = np.asarray(self._color.Eval(context).data)
            depth_px = np.asarray(depth.data)[:, :, 0]
            arrays = cloud_arrays(depth_to_cloud(depth_px, self._intrinsics, X_WC, colors,
                                                 organized=True))
        value.set_value(plan_ironing(arrays, self._params))

    def _plan(self, context) -> IroningPlan:
        return self._plan_cache.Eval(context)

    def _calc_plan(self, context, output: AbstractValue) -> None:
        output.set_value(self._plan(context))

    def _calc_path(self, context, output: AbstractValue) -> None:
        output.set_value(np.array(self._plan(context).path_W))

    def _calc_wrinkleness(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._plan(context).wrinkleness)

    def _calc_mask(self, context, output: AbstractValue) -> None:
        output.set_value(np.array(self._plan(context).wrinkle_mask))

    def _calc_wild_image(self, context, output: AbstractValue) -> None:
        output.set_value(np.array(self._plan(context).wild_image))

"""``TsdfFusion``: TSDF fusion of N depth views (``fusion.fuse_depth_views``) as a Drake
system, the reconstruction step of Estévez et al. §4.1 (their Kinect Fusion)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import CameraInfo, ImageDepth32F, ImageRgba8U

from systems.ironing.fusion import CameraIntrinsics, FusionParams, fuse_with_params


def to_drake_point_cloud(cloud) -> PointCloud:
    """A ``pydrake.perception.PointCloud`` of an Open3D cloud: XYZs, with RGBs (uint8) and
    normals when the cloud has them."""
    pts = np.asarray(cloud.points, dtype=np.float32)
    fields = BaseField.kXYZs
    if cloud.has_colors():
        fields |= BaseField.kRGBs
    if cloud.has_normals():
        fields |= BaseField.kNormals
    out = PointCloud(len(pts), Fields(fields))
    out.mutable_xyzs()[:] = pts.T
    if cloud.has_colors():
        out.mutable_rgbs()[:] = np.round(255 * np.clip(
            np.asarray(cloud.colors), 0.0, 1.0)).astype(np.uint8).T
    if cloud.has_normals():
        out.mutable_normals()[:] = np.asarray(cloud.normals, dtype=np.float32).T
    return out


class TsdfFusion(LeafSystem):
    """Fuses N ≥ 1 depth views of known pose into one world-frame cloud (TSDF integration
    and zero-level surface extraction, ``fusion.fuse_depth_views``).

    .. pydrake_system::

        name: TsdfFusion
        input_ports:
        - depth_image_0
        - camera_pose_0
        - color_image_0 (optional)
        - ...
        - depth_image_N-1
        - camera_pose_N-1
        - color_image_N-1 (optional)
        output_ports:
        - point_cloud

    View k: ``depth_image_k`` (``ImageDepth32F``, metres, the size of ``camera_infos[k]``),
    ``camera_pose_k`` (``RigidTransform`` X_WC of its camera) and the optional
    ``color_image_k`` (``ImageRgba8U`` registered with the depth). Colour is fused when
    every view's colour port is connected, and not at all when none is; a partial set is
    an error. ``point_cloud`` (``pydrake.perception.PointCloud``, world frame: XYZs,
    normals, and RGBs with colour) is computed lazily and cached on the inputs. Bad input
    (an image of the wrong size, a missing depth or pose) raises a ValueError naming the
    view. With one view the TSDF resamples that view alone.
    """

    def __init__(self, camera_infos: Sequence[CameraInfo | CameraIntrinsics],
                 params: FusionParams | None = None,
                 view_names: Sequence[str] | None = None):
        super().__init__()
        infos = list(camera_infos)
        if not infos:
            raise ValueError("TsdfFusion needs at least one view (camera_infos is empty)")
        self._intrinsics = [K if isinstance(K, CameraIntrinsics)
                            else CameraIntrinsics.from_camera_info(K) for K in infos]
        self._params = FusionParams() if params is None else params
        names = [f"view {k}" for k in range(len(infos))] if view_names is None else list(
            view_names)
        if len(names) != len(infos):
            raise ValueError(f"{len(infos)} views but {len(names)} view names")
        self._names = names
        self._depth, self._pose, self._color = [], [], []
        for k, K in enumerate(self._intrinsics):
            self._depth.append(self.DeclareAbstractInputPort(
                f"depth_image_{k}", AbstractValue.Make(ImageDepth32F(K.width, K.height))))
            self._pose.append(self.DeclareAbstractInputPort(
                f"camera_pose_{k}", AbstractValue.Make(RigidTransform())))
            self._color.append(self.DeclareAbstractInputPort(
                f"color_image_{k}", AbstractValue.Make(ImageRgba8U(K.width, K.height))))
        tickets = {self.input_port_ticket(p.get_index())
                   for p in (*self._depth, *self._pose, *self._color)}
        self.DeclareAbstractOutputPort(
            "point_cloud", lambda: AbstractValue.Make(PointCloud()), self._calc_cloud,
            prerequisites_of_calc=tickets)

    @property
    def num_views(self) -> int:
        return len(self._intrinsics)

    @property
    def params(self) -> FusionParams:
        return self._params

    @property
    def view_names(self) -> list[str]:
        return list(self._names)

    def fused_cloud(self, context):
        """The fused Open3D cloud of the current inputs (what ``point_cloud`` carries)."""
        depths, poses = [], []
        for k, (depth_port, pose_port) in enumerate(zip(self._depth, self._pose, strict=True)):
            for port in (depth_port, pose_port):
                if not port.HasValue(context):
                    raise ValueError(f"TsdfFusion: {self._names[k]}: input port "
                                     f"'{port.get_name()}' is not connected")
            depths.append(np.asarray(depth_port.Eval(context).data))
            poses.append(pose_port.Eval(context))
        with_color = [port.HasValue(context) for port in self._color]
        colors = None
        if all(with_color):
            colors = [np.asarray(port.Eval(context).data) for port in self._color]
        elif any(with_color):
            missing = [self._names[k] for k, c in enumerate(with_color) if not c]
            raise ValueError(f"TsdfFusion: colour is connected for some views but not for "
                             f"{', '.join(missing)}: connect every color_image_k or none")
        try:
            return fuse_with_params(depths, self._intrinsics, poses, self._params,
                                    colors=colors, view_names=self._names)
        except ValueError as err:
            raise ValueError(f"TsdfFusion: {err}") from None

    def _calc_cloud(self, context, output: AbstractValue) -> None:
        output.set_value(to_drake_point_cloud(self.fused_cloud(context)))

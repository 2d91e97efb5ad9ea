"""A camera's LCM interface: ``lcmt_image_array`` in, through Drake's ``LcmImageArrayToImages``.

Ports (as the simulated station's, each image only if the camera config enables it):
``{c}.rgb_image`` (``ImageRgba8U``), ``{c}.depth_image`` (``ImageDepth32F``, m),
``{c}.label_image`` (``ImageLabel16I``) and ``{c}.body_pose_in_world`` (``RigidTransform``
X_WB). The pose is not on the wire: for a camera fixed in the world it is the scenario's
``X_PB`` composed with its parent frame's pose; for a camera on the robot it is computed from
the measured arm (and gripper) states with the kinematic plant (:mod:`kinematics`).
Before the first image array the images are empty (0 × 0).
"""

from __future__ import annotations

from drake import lcmt_image_array
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.lcm import _Serializer_
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import CameraConfig, LcmImageArrayToImages

from stations.cameras import frame_by_scoped_name
from stations.hardware.channels import images_channel
from stations.hardware.kinematics import FramePose, default_pose, instances_moving
from stations.hardware.messages import (
    ExpectedImages,
    check_image_array,
    compress_multibyte_raw_images,
)
from stations.hardware.params import HardwareParams
from stations.hardware.receiver import LcmReceiver


class ImageArrayReceiver(LcmReceiver):
    """A camera's checked image arrays, as the C++ message ``LcmImageArrayToImages`` takes.

    A message is only handed on after :func:`check_image_array` has shown that Drake's
    decoder will accept it (Drake's C++ deserializer and decoder abort or read out of bounds
    on malformed input), and with its uncompressed depth and label images zlib-compressed
    (:func:`compress_multibyte_raw_images`: Drake decodes those wrongly).

    .. pydrake_system::

        name: ImageArrayReceiver
        output_ports:
        - status
        - image_array
    """

    def __init__(self, channel: str, lcm: DrakeLcmInterface, expected: ExpectedImages, *,
                 timeout_s: float, poll_period_s: float):
        super().__init__(channel, lcmt_image_array, lcm,
                         lambda m: check_image_array(m, expected),
                         timeout_s=timeout_s, poll_period_s=poll_period_s)
        # pydrake's C++ serializer of lcmt_image_array (what LcmSubscriberSystem.Make uses).
        self._serializer = _Serializer_[lcmt_image_array]()
        self._encoded: tuple[int, bytes] | None = None  # (latched count, bytes) memo
        self.DeclareAbstractOutputPort("image_array", self._serializer.CreateDefaultValue,
                                       self._calc, prerequisites_of_calc={self.latched_ticket()})

    def prepare(self, msg: lcmt_image_array) -> lcmt_image_array:
        return compress_multibyte_raw_images(msg)

    def _calc(self, context, output) -> None:
        latched = self.latched(context)
        if latched.message is None:
            output.SetFrom(self._serializer.CreateDefaultValue())
            return
        if self._encoded is None or self._encoded[0] != latched.count:
            self._encoded = (latched.count, latched.message.encode())
        self._serializer.Deserialize(self._encoded[1], output)


def add_camera_interface(builder: DiagramBuilder, config: CameraConfig, plant,
                         positions: OutputPort | None, lcm: DrakeLcmInterface,
                         params: HardwareParams) -> ImageArrayReceiver:
    """Adds camera ``config.name``'s receiver, decoder and pose and exports their ports.

    ``plant`` is the kinematic plant; ``positions`` its measured positions (needed only when
    the camera's parent frame moves with the robot).
    """
    name = config.name
    expected = ExpectedImages(config.width, config.height, config.rgb, config.depth,
                              config.label)
    receiver = builder.AddNamedSystem(
        f"{name}.images_receiver",
        ImageArrayReceiver(images_channel(name), lcm, expected,
                           timeout_s=params.image_timeout_s(config.fps),
                           poll_period_s=params.image_poll_period_s(config.fps)),
    )
    to_images = builder.AddNamedSystem(f"{name}.to_images", LcmImageArrayToImages())
    builder.Connect(receiver.GetOutputPort("image_array"), to_images.image_array_t_input_port())
    if config.rgb:
        builder.ExportOutput(to_images.color_image_output_port(), f"{name}.rgb_image")
    if config.depth:
        builder.ExportOutput(to_images.depth_image_output_port(), f"{name}.depth_image")
    if config.label:
        builder.ExportOutput(to_images.label_image_output_port(), f"{name}.label_image")

    parent = frame_by_scoped_name(plant, config.X_PB.base_frame or "")
    X_PB = config.X_PB.GetDeterministicValue()
    if instances_moving(plant, parent):
        if positions is None:
            raise ValueError(f"cameras.{name}: its frame moves but no measured positions given")
        pose = builder.AddNamedSystem(f"{name}.pose", FramePose(plant, parent, X_PB))
        builder.Connect(positions, pose.get_input_port())
    else:
        pose = builder.AddNamedSystem(
            f"{name}.pose",
            ConstantValueSource(AbstractValue.Make(default_pose(plant, parent, X_PB))))
    builder.ExportOutput(pose.get_output_port(), f"{name}.body_pose_in_world")
    return receiver

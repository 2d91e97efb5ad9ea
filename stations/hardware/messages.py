"""Checks and unit conversions of the ``lcmt_*`` messages of the station's devices.

Pure functions over decoded messages (``from drake import lcmt_*``). Each ``check_*`` returns
``None`` for a message the station can use, else a one-line reason; the receivers log the
reason and drop the message. Units on the wire follow Drake's drivers: the Schunk WSG
messages carry millimetres (position, speed) and newtons; everything else is SI.
"""

from __future__ import annotations

import dataclasses as dc
import zlib

import numpy as np
from drake import (
    lcmt_force_torque,
    lcmt_iiwa_command,
    lcmt_iiwa_status,
    lcmt_image,
    lcmt_image_array,
    lcmt_schunk_wsg_command,
    lcmt_schunk_wsg_status,
)

IIWA_STATUS_FIELDS = (
    "joint_position_measured", "joint_velocity_estimated", "joint_position_commanded",
    "joint_position_ipo", "joint_torque_measured", "joint_torque_commanded",
    "joint_torque_external",
)


def _non_finite(values) -> bool:
    return not np.all(np.isfinite(np.asarray(values, dtype=float)))


def check_iiwa_status(msg: lcmt_iiwa_status, num_joints: int) -> str | None:
    """An arm status must report exactly ``num_joints`` joints, all values finite."""
    if msg.num_joints != num_joints:
        return f"{msg.num_joints} joints, expected {num_joints}"
    for field in IIWA_STATUS_FIELDS:
        values = getattr(msg, field)
        if len(values) != num_joints:
            return f"{field} has {len(values)} values, expected {num_joints}"
        if _non_finite(values):
            return f"{field} is not finite"
    return None


@dc.dataclass(frozen=True)
class ArmStatus:
    """An arm status in the station's port layout (rad, rad/s, N·m)."""

    state_estimated: np.ndarray  # [q; v]
    position_commanded: np.ndarray
    torque_commanded: np.ndarray
    torque_external: np.ndarray


def arm_status(msg: lcmt_iiwa_status) -> ArmStatus:
    """The station's arm outputs from a checked ``lcmt_iiwa_status``."""
    return ArmStatus(
        state_estimated=np.concatenate([msg.joint_position_measured,
                                        msg.joint_velocity_estimated]).astype(float),
        position_commanded=np.asarray(msg.joint_position_commanded, dtype=float),
        torque_commanded=np.asarray(msg.joint_torque_commanded, dtype=float),
        torque_external=np.asarray(msg.joint_torque_external, dtype=float),
    )


def check_iiwa_command(msg: lcmt_iiwa_command, num_joints: int) -> str | None:
    """An arm command must carry ``num_joints`` finite positions (torques: none or n)."""
    if msg.num_joints != num_joints or len(msg.joint_position) != num_joints:
        return f"{msg.num_joints} joint positions, expected {num_joints}"
    if msg.num_torques not in (0, num_joints) or len(msg.joint_torque) != msg.num_torques:
        return f"{msg.num_torques} joint torques, expected 0 or {num_joints}"
    if _non_finite(msg.joint_position) or _non_finite(msg.joint_torque):
        return "joint values are not finite"
    return None


def check_wsg_status(msg: lcmt_schunk_wsg_status) -> str | None:
    """A gripper status must be finite."""
    if _non_finite([msg.actual_position_mm, msg.actual_speed_mm_per_s, msg.actual_force]):
        return "position, speed or force is not finite"
    return None


def wsg_state_measured(msg: lcmt_schunk_wsg_status) -> np.ndarray:
    """``[width (m), width rate (m/s)]`` from the message's millimetres."""
    return np.array([msg.actual_position_mm, msg.actual_speed_mm_per_s]) / 1000.0


def check_wsg_command(msg: lcmt_schunk_wsg_command) -> str | None:
    """A gripper command must be finite, its force limit not negative."""
    if _non_finite([msg.target_position_mm, msg.force]):
        return "target position or force is not finite"
    if msg.force < 0:
        return f"negative force limit {msg.force} N"
    return None


def wsg_command(msg: lcmt_schunk_wsg_command) -> tuple[float, float]:
    """``(finger width (m), force limit (N))`` from a checked command."""
    return msg.target_position_mm / 1000.0, float(msg.force)


def check_force_torque(msg: lcmt_force_torque) -> str | None:
    """A force/torque reading must be finite."""
    if _non_finite([msg.fx, msg.fy, msg.fz, msg.tx, msg.ty, msg.tz]):
        return "force or torque is not finite"
    return None


def wrench(msg: lcmt_force_torque) -> np.ndarray:
    """The station's wrench layout, Drake ``SpatialForce`` order ``[τx, τy, τz, fx, fy, fz]``."""
    return np.array([msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz], dtype=float)


def force_torque_message(wrench_value: np.ndarray, time_s: float) -> lcmt_force_torque:
    """The ``lcmt_force_torque`` of a station wrench ``[τ; f]`` read at ``time_s``."""
    msg = lcmt_force_torque()
    msg.timestamp = round(time_s * 1e6)
    msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz = (float(x) for x in wrench_value)
    return msg


# Drake's LcmImageArrayToImages takes the first image of each kind; these are the layouts it
# decodes into the station's image types (ImageRgba8U, ImageDepth32F, ImageLabel16I).
_COLOR = {lcmt_image.PIXEL_FORMAT_RGB: 3, lcmt_image.PIXEL_FORMAT_RGBA: 4}
_ANY_COLOR = (*_COLOR, lcmt_image.PIXEL_FORMAT_BGR, lcmt_image.PIXEL_FORMAT_BGRA)
_DEPTH = {lcmt_image.CHANNEL_TYPE_FLOAT32: 4, lcmt_image.CHANNEL_TYPE_UINT16: 2}


@dc.dataclass(frozen=True)
class ExpectedImages:
    """What one camera's image arrays must hold: its size and which images are enabled."""

    width: int
    height: int
    rgb: bool
    depth: bool
    label: bool


def _first(msg: lcmt_image_array, formats) -> lcmt_image | None:
    return next((image for image in msg.images if image.pixel_format in formats), None)


def _check_data(image: lcmt_image, bytes_per_pixel: int, kind: str,
                channels: int | None = None) -> str | None:
    expected = image.width * image.height * bytes_per_pixel
    stride = image.width * bytes_per_pixel
    if image.row_stride != stride:
        return f"{kind} image row stride {image.row_stride}, expected {stride}"
    if image.bigendian:
        return f"{kind} image is big-endian"
    method = image.compression_method
    if method == lcmt_image.COMPRESSION_METHOD_NOT_COMPRESSED:
        size = image.size
    elif method == lcmt_image.COMPRESSION_METHOD_ZLIB:
        try:
            size = len(zlib.decompress(bytes(image.data)))
        except zlib.error as e:
            return f"{kind} image: zlib data does not decompress ({e})"
    elif method in (lcmt_image.COMPRESSION_METHOD_PNG, lcmt_image.COMPRESSION_METHOD_JPEG) \
            and channels is not None:
        import cv2

        decoded = cv2.imdecode(np.frombuffer(bytes(image.data), np.uint8), cv2.IMREAD_UNCHANGED)
        if decoded is None:
            return f"{kind} image: PNG/JPEG data does not decode"
        shape = (image.height, image.width, channels)
        if decoded.shape != shape:
            return f"{kind} image decodes to {decoded.shape}, expected {shape}"
        return None
    else:
        return f"{kind} image: unsupported compression method {method}"
    if size != expected:
        return f"{kind} image holds {size} bytes, expected {expected}"
    return None


def check_image_array(msg: lcmt_image_array, expected: ExpectedImages) -> str | None:
    """An image array must hold each enabled image at the camera's size, in a layout that
    Drake's ``LcmImageArrayToImages`` decodes (RGB/RGBA 8-bit colour, 32F or 16U depth,
    16-bit labels; raw or zlib, PNG/JPEG for colour) and whose data has the right size."""
    if msg.num_images != len(msg.images):
        return f"num_images {msg.num_images} but {len(msg.images)} images"
    wanted = []
    if expected.rgb:
        wanted.append(("colour", _ANY_COLOR))
    if expected.depth:
        wanted.append(("depth", (lcmt_image.PIXEL_FORMAT_DEPTH,)))
    if expected.label:
        wanted.append(("label", (lcmt_image.PIXEL_FORMAT_LABEL,)))
    for kind, formats in wanted:
        image = _first(msg, formats)
        if image is None:
            return f"no {kind} image"
        if (image.width, image.height) != (expected.width, expected.height):
            return (f"{kind} image is {image.width} x {image.height}, expected "
                    f"{expected.width} x {expected.height}")
        if kind == "colour":
            if image.pixel_format not in _COLOR:
                return f"colour image pixel format {image.pixel_format} (only RGB, RGBA)"
            if image.channel_type != lcmt_image.CHANNEL_TYPE_UINT8:
                return f"colour image channel type {image.channel_type}, expected UINT8"
            reason = _check_data(image, _COLOR[image.pixel_format], kind,
                                 channels=_COLOR[image.pixel_format])
        elif kind == "depth":
            if image.channel_type not in _DEPTH:
                return f"depth image channel type {image.channel_type}, expected FLOAT32 or UINT16"
            reason = _check_data(image, _DEPTH[image.channel_type], kind)
        else:
            if image.channel_type != lcmt_image.CHANNEL_TYPE_INT16:
                return f"label image channel type {image.channel_type}, expected INT16"
            reason = _check_data(image, 2, kind)
        if reason is not None:
            return reason
    return None


def compress_multibyte_raw_images(msg: lcmt_image_array) -> lcmt_image_array:
    """``msg`` with every uncompressed image of more than one byte per channel (depth, labels)
    zlib-compressed; ``msg`` itself when there is none.

    Drake 1.51's ``LcmImageArrayToImages`` copies only width · height · channels *bytes* of an
    uncompressed image — a quarter of a 32F depth image, half of a label image — while its
    zlib path is right; so such images are compressed before they reach it.
    """
    def multibyte_raw(image: lcmt_image) -> bool:
        return (image.compression_method == lcmt_image.COMPRESSION_METHOD_NOT_COMPRESSED
                and image.channel_type not in (lcmt_image.CHANNEL_TYPE_UINT8,
                                               lcmt_image.CHANNEL_TYPE_INT8))

    if not any(multibyte_raw(image) for image in msg.images):
        return msg
    out = lcmt_image_array.decode(msg.encode())  # a deep copy
    for image in out.images:
        if multibyte_raw(image):
            image.data = zlib.compress(bytes(image.data), 1)
            image.size = len(image.data)
            image.compression_method = lcmt_image.COMPRESSION_METHOD_ZLIB
    return out

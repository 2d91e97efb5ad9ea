"""LCM channel names of the station's devices, one set per model instance (or sensor).

* arm ``{arm}`` (``JointPositionDriver``): ``{arm}_COMMAND`` (``lcmt_iiwa_command``, to the
  robot) and ``{arm}_STATUS`` (``lcmt_iiwa_status``, from it);
* gripper ``{g}`` (``GripperDriver``): ``{g}_COMMAND`` (``lcmt_schunk_wsg_command``) and
  ``{g}_STATUS`` (``lcmt_schunk_wsg_status``);
* wrist F/T sensor ``{s}``: ``{s}_WRENCH`` (``lcmt_force_torque``);
* camera ``{c}``: ``{c}_IMAGES`` (``lcmt_image_array``).
"""

from __future__ import annotations


def command_channel(instance: str) -> str:
    """The channel on which the station commands arm or gripper ``instance``."""
    return f"{instance}_COMMAND"


def status_channel(instance: str) -> str:
    """The channel on which arm or gripper ``instance`` reports its measured state."""
    return f"{instance}_STATUS"


def wrench_channel(sensor: str) -> str:
    """The channel of force/torque sensor ``sensor``'s readings."""
    return f"{sensor}_WRENCH"


def images_channel(camera: str) -> str:
    """The channel of camera ``camera``'s image arrays."""
    return f"{camera}_IMAGES"

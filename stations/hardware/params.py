"""Rates and timeouts of the hardware interface."""

from __future__ import annotations

import dataclasses as dc


@dc.dataclass(frozen=True)
class HardwareParams:
    """How often the interface talks and how long a silence it tolerates.

    The arm rates follow Drake's iiwa driver (200 Hz in position mode), the gripper's the
    Schunk WSG driver (20 Hz); a camera is stale after ``image_timeout_frames`` frame periods
    (at least ``status_timeout_s``).
    """

    status_timeout_s: float = 0.25  # arm, gripper and F/T status older than this is stale
    image_timeout_frames: float = 10.0
    poll_period_s: float = 0.005  # received messages are latched into the context this often
    arm_command_period_s: float = 0.005  # 200 Hz
    gripper_command_period_s: float = 0.05  # 20 Hz

    def image_timeout_s(self, fps: float) -> float:
        return max(self.status_timeout_s, self.image_timeout_frames / fps)

    def image_poll_period_s(self, fps: float) -> float:
        """Images are latched at twice the frame rate (never faster than the status poll)."""
        return max(self.poll_period_s, 0.5 / fps)

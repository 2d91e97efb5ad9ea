"""Faults: malformed or wrong-sized messages are logged and dropped; silence means stale."""

from __future__ import annotations

import logging
import zlib

import numpy as np
import pytest
from drake import (
    lcmt_force_torque,
    lcmt_header,
    lcmt_iiwa_command,
    lcmt_iiwa_status,
    lcmt_image,
    lcmt_image_array,
    lcmt_schunk_wsg_status,
)
from pydrake.systems.analysis import Simulator, SimulatorStatus

from diagrams.hardware_sim import make_hardware_sim
from stations.hardware import HardwareParams, stop_when_stale
from stations.hardware.messages import (
    ExpectedImages,
    check_image_array,
    force_torque_message,
    wrench,
)
from stations.station import make_station
from tests.stations.hardware.conftest import default_positions, memq_lcm, scenario, sim_station

N = 6  # the cobot's joints
LOGGER = "stations.hardware.receiver"


def iiwa_status(q, num_joints=N) -> lcmt_iiwa_status:
    msg = lcmt_iiwa_status()
    msg.num_joints = num_joints
    q = np.resize(np.asarray(q, dtype=float), num_joints)
    msg.joint_position_measured = list(q)
    for field in ("joint_velocity_estimated", "joint_position_commanded", "joint_position_ipo",
                  "joint_torque_measured", "joint_torque_commanded", "joint_torque_external"):
        setattr(msg, field, [0.0] * num_joints)
    return msg


def wsg_status(width_mm: float) -> lcmt_schunk_wsg_status:
    msg = lcmt_schunk_wsg_status()
    msg.actual_position_mm, msg.actual_speed_mm_per_s, msg.actual_force = width_mm, 0.0, 3.0
    return msg


class Client:
    """A hardware-mode bin-picking station on its own memq bus, commands fixed."""

    def __init__(self, params: HardwareParams | None = None):
        self.lcm = memq_lcm()
        self.station = make_station(scenario("bin_picking", cameras=None), hardware=True,
                                    lcm=self.lcm, hardware_params=params)
        self.simulator = Simulator(self.station)
        self.context = self.simulator.get_mutable_context()
        self.station.GetInputPort("arm.position").FixValue(self.context, np.zeros(N))
        self.station.GetInputPort("gripper.position").FixValue(self.context, [0.05])
        self.station.GetInputPort("gripper.force_limit").FixValue(self.context, [40.0])

    def advance(self, dt: float) -> None:
        self.simulator.AdvanceTo(self.context.get_time() + dt)

    def out(self, port: str):
        return self.station.GetOutputPort(port).Eval(self.context)

    def publish(self, channel: str, data) -> None:
        self.lcm.Publish(channel, data if isinstance(data, bytes) else data.encode())


def test_malformed_and_wrong_sized_arm_status_is_logged_and_ignored(caplog):
    client = Client()
    good = np.linspace(0.1, 0.6, N)
    client.publish("arm_STATUS", iiwa_status(good))
    client.advance(0.02)
    np.testing.assert_allclose(client.out("arm.state_estimated")[:N], good)

    nan = iiwa_status(good)
    nan.joint_position_measured[2] = float("nan")
    bad = [b"\x00\x01 not an lcm message", iiwa_status(good, N + 1).encode(),
           iiwa_status(good, N - 1).encode(), nan.encode(), iiwa_status(good).encode()[:-9]]
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        for data in bad:
            client.publish("arm_STATUS", data)
            client.advance(0.01)
    np.testing.assert_allclose(client.out("arm.state_estimated")[:N], good)
    dropped = [r.getMessage() for r in caplog.records if "arm_STATUS" in r.getMessage()]
    assert len(dropped) == len(bad), dropped
    assert "undecodable" in dropped[0]
    assert f"{N + 1} joints, expected {N}" in dropped[1]
    assert f"{N - 1} joints, expected {N}" in dropped[2]
    assert "joint_position_measured is not finite" in dropped[3]
    assert "undecodable" in dropped[4]

    client.publish("arm_STATUS", iiwa_status(-good))  # still listening after all that
    client.advance(0.02)
    np.testing.assert_allclose(client.out("arm.state_estimated")[:N], -good)


def test_gripper_wrench_and_image_garbage_is_dropped(caplog):
    client = Client()
    client.publish("gripper_STATUS", wsg_status(42.0))
    client.advance(0.02)
    assert client.out("gripper.state_measured")[0] == pytest.approx(0.042)
    assert client.out("gripper.force_measured")[0] == pytest.approx(3.0)
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        client.publish("gripper_STATUS", b"garbage")
        client.publish("gripper_STATUS", wsg_status(float("inf")))
        client.publish("bin_camera_IMAGES", b"\xff" * 64)
        small = lcmt_image_array()
        small.header = lcmt_header()
        image = lcmt_image()
        image.header = lcmt_header()
        image.width, image.height, image.row_stride = 8, 8, 32
        image.pixel_format, image.channel_type = lcmt_image.PIXEL_FORMAT_RGBA, \
            lcmt_image.CHANNEL_TYPE_UINT8
        image.data = bytes(256)
        image.size = 256
        small.images, small.num_images = [image], 1
        client.publish("bin_camera_IMAGES", small)
        client.advance(0.1)
    assert client.out("gripper.state_measured")[0] == pytest.approx(0.042)
    assert client.out("bin_camera.rgb_image").width() == 0  # nothing good arrived
    messages = " | ".join(r.getMessage() for r in caplog.records)
    assert messages.count("gripper_STATUS") == 2
    assert "not finite" in messages
    assert "colour image is 8 x 8, expected 224 x 171" in messages
    assert messages.count("bin_camera_IMAGES") == 2


def test_no_status_for_longer_than_the_timeout_is_stale():
    client = Client(HardwareParams(status_timeout_s=0.1, image_timeout_frames=1.0))
    status = client.out("hardware_status")
    assert not status.ok
    for _ in range(20):  # 0.2 s of good arm and gripper status
        client.publish("arm_STATUS", iiwa_status(np.zeros(N)))
        client.publish("gripper_STATUS", wsg_status(50.0))
        client.advance(0.01)
    status = client.out("hardware_status")
    assert not status.channel("arm_STATUS").stale
    assert not status.channel("gripper_STATUS").stale
    assert status.channel("bin_camera_IMAGES").stale  # never arrived; timeout 1 frame, 0.1 s
    assert status.stale_channels == ("bin_camera_IMAGES",)

    client.advance(0.05)  # silence, still within the timeout
    assert not client.out("hardware_status").channel("arm_STATUS").stale
    client.advance(0.1)
    status = client.out("hardware_status")
    assert status.stale
    assert set(status.stale_channels) == {"arm_STATUS", "gripper_STATUS", "bin_camera_IMAGES"}
    assert status.channel("arm_STATUS").age_s > 0.1
    assert "arm_STATUS: no message for" in status.reason()

    client.publish("arm_STATUS", iiwa_status(np.zeros(N)))  # the robot is back
    client.advance(0.01)
    assert not client.out("hardware_status").channel("arm_STATUS").stale


def test_stop_when_stale_ends_the_simulation_naming_the_channels():
    client = Client(HardwareParams(status_timeout_s=0.1, image_timeout_frames=100.0))
    stop_when_stale(client.simulator, client.station)
    for _ in range(10):
        client.publish("arm_STATUS", iiwa_status(np.zeros(N)))
        client.publish("gripper_STATUS", wsg_status(50.0))
        step = client.simulator.AdvanceTo(client.context.get_time() + 0.01)
        assert step.reason() == SimulatorStatus.ReturnReason.kReachedBoundaryTime
    status = client.simulator.AdvanceTo(5.0)  # the robot went silent at 0.1 s
    assert status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    assert 0.2 <= client.context.get_time() < 0.25
    assert "stale hardware status: arm_STATUS: no message for" in status.message()
    assert "gripper_STATUS" in status.message()


def test_the_hardware_sim_drops_bad_commands_and_holds_the_last_good_one(caplog):
    bin_picking = scenario("bin_picking")
    lcm = memq_lcm()
    hardware_sim = make_hardware_sim(bin_picking, lcm=lcm)
    simulator = Simulator(hardware_sim)
    station = sim_station(hardware_sim)
    target = default_positions(hardware_sim, "arm") + 0.1
    command = lcmt_iiwa_command()
    command.num_joints, command.joint_position = N, list(target)
    command.num_torques, command.joint_torque = 0, []
    lcm.Publish("arm_COMMAND", command.encode())
    simulator.AdvanceTo(0.05)
    wrong = lcmt_iiwa_command()
    wrong.num_joints, wrong.joint_position = N + 1, [0.0] * (N + 1)
    wrong.num_torques, wrong.joint_torque = 0, []
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        lcm.Publish("arm_COMMAND", wrong.encode())
        lcm.Publish("arm_COMMAND", b"\x00")
        simulator.AdvanceTo(0.1)
    context = station.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_allclose(
        station.GetOutputPort("arm.position_commanded").Eval(context), target)
    assert sum("arm_COMMAND" in r.getMessage() for r in caplog.records) == 2


def test_force_torque_messages_keep_drake_spatial_force_order():
    value = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])  # [τ; f]
    msg = lcmt_force_torque.decode(force_torque_message(value, 1.25).encode())
    assert (msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz) == tuple(value)
    assert msg.timestamp == 1_250_000
    np.testing.assert_array_equal(wrench(msg), value)


def _image(fmt, channel, width, height, pixel_bytes, *, compress):
    image = lcmt_image()
    image.header = lcmt_header()
    image.width, image.height, image.row_stride = width, height, width * pixel_bytes
    image.pixel_format, image.channel_type = fmt, channel
    raw = bytes(width * height * pixel_bytes)
    image.data = zlib.compress(raw) if compress else raw
    image.size = len(image.data)
    image.compression_method = lcmt_image.COMPRESSION_METHOD_ZLIB if compress else \
        lcmt_image.COMPRESSION_METHOD_NOT_COMPRESSED
    return image


def test_image_array_checks():
    expected = ExpectedImages(16, 8, rgb=True, depth=True, label=False)
    rgba = _image(lcmt_image.PIXEL_FORMAT_RGBA, lcmt_image.CHANNEL_TYPE_UINT8, 16, 8, 4,
                  compress=True)
    depth = _image(lcmt_image.PIXEL_FORMAT_DEPTH, lcmt_image.CHANNEL_TYPE_FLOAT32, 16, 8, 4,
                   compress=False)
    msg = lcmt_image_array()
    msg.header = lcmt_header()
    msg.images, msg.num_images = [rgba, depth], 2
    assert check_image_array(msg, expected) is None
    msg.images, msg.num_images = [rgba], 1
    assert check_image_array(msg, expected) == "no depth image"
    truncated = _image(lcmt_image.PIXEL_FORMAT_DEPTH, lcmt_image.CHANNEL_TYPE_FLOAT32, 16, 8, 4,
                       compress=True)
    truncated.data = truncated.data[:-4]
    truncated.size = len(truncated.data)
    msg.images, msg.num_images = [rgba, truncated], 2
    assert "does not decompress" in check_image_array(msg, expected)
    bgr = _image(lcmt_image.PIXEL_FORMAT_BGR, lcmt_image.CHANNEL_TYPE_UINT8, 16, 8, 3,
                 compress=False)
    msg.images, msg.num_images = [bgr, depth], 2
    assert "only RGB, RGBA" in check_image_array(msg, expected)


def test_a_stale_wrench_reads_nan_so_the_force_controller_faults_on_it():
    lcm = memq_lcm()
    station = make_station(scenario("ironing", cameras=()), hardware=True, lcm=lcm,
                           hardware_params=HardwareParams(status_timeout_s=0.1))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("arm.position").FixValue(context, np.zeros(N))
    port = station.GetOutputPort("iron.wrench")
    assert np.isnan(port.Eval(context)).all()  # nothing received yet
    reading = np.array([0.1, -0.2, 0.3, 1.0, 2.0, -14.0])
    for _ in range(5):
        lcm.Publish("iron_WRENCH", force_torque_message(reading, 0.0).encode())
        simulator.AdvanceTo(context.get_time() + 0.01)
    np.testing.assert_allclose(port.Eval(context), reading)
    simulator.AdvanceTo(context.get_time() + 0.08)  # silent, within the timeout
    np.testing.assert_allclose(port.Eval(context), reading)
    simulator.AdvanceTo(context.get_time() + 0.05)
    assert np.isnan(port.Eval(context)).all()
    lcm.Publish("iron_WRENCH", force_torque_message(-reading, 0.0).encode())
    simulator.AdvanceTo(context.get_time() + 0.01)
    np.testing.assert_allclose(port.Eval(context), -reading)

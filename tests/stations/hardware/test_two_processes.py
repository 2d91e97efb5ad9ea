"""Across two processes on loopback: ``laundry hardware-sim`` and a hardware-mode client."""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from stations.hardware import wait_for_first_status
from stations.scenario import load_scenario, scenario_file
from stations.station import make_station

REPO = Path(__file__).resolve().parents[3]


def _multicast_url() -> str:
    """A loopback-only UDP multicast URL on a port of its own (tests may run side by side)."""
    return f"udpm://239.255.76.67:{random.randint(7700, 7999)}?ttl=0"


def _multicast_works(url: str) -> bool:
    lcm = DrakeLcm(url)
    got = []
    lcm.Subscribe("PROBE", got.append)
    deadline = time.monotonic() + 2.0
    while not got and time.monotonic() < deadline:
        lcm.Publish("PROBE", b"probe")
        lcm.HandleSubscriptions(100)
    return bool(got)


@pytest.fixture
def url():
    url = _multicast_url()
    if not _multicast_works(url):
        pytest.skip(f"UDP multicast on {url} is unavailable here")
    return url


def test_client_drives_the_hardware_sim_process_and_sees_it_die(url, tmp_path):
    overrides = f"{{lcm_buses: {{default: {{lcm_url: '{url}'}}}}}}"
    robot = subprocess.Popen(
        [sys.executable, "-m", "diagrams.cli", "hardware-sim",
         "--scenario-file", str(scenario_file("bin_picking")), "--scenario-name", "default",
         "--scenario-text", overrides, "--duration", "60"],
        cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.DEVNULL, stderr=(tmp_path / "hardware_sim.log").open("w"),
    )
    try:
        scenario = load_scenario(filename=scenario_file("bin_picking"),
                                 scenario_name="default", scenario_text=overrides)
        builder = DiagramBuilder()
        station = builder.AddSystem(make_station(scenario, hardware=True))
        target_source = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
        builder.Connect(target_source.get_output_port(), station.GetInputPort("arm.position"))
        for name, value in (("gripper.position", 0.07), ("gripper.force_limit", 40.0)):
            source = builder.AddSystem(ConstantVectorSource([value]))
            builder.Connect(source.get_output_port(), station.GetInputPort(name))
        simulator = Simulator(builder.Build())
        simulator.set_target_realtime_rate(1.0)
        context = simulator.get_mutable_context()

        seeds = wait_for_first_status(station, context, timeout_s=60.0)
        target = seeds["arm"] + np.array([0.15, -0.1, 0.1, 0.0, 0.1, 0.2])
        target_source.get_mutable_source_value(
            target_source.GetMyMutableContextFromRoot(context)).SetFromVector(target)
        station_context = station.GetMyContextFromRoot(context)
        simulator.AdvanceTo(2.0)
        q = station.GetOutputPort("arm.state_estimated").Eval(station_context)[:6]
        assert np.max(np.abs(q - target)) < 2e-3, (q, target)
        assert station.GetOutputPort("gripper.state_measured").Eval(station_context)[0] == \
            pytest.approx(0.07, abs=3e-3)
        status = station.GetOutputPort("hardware_status").Eval(station_context)
        assert status.ok, status.reason()
        image = station.GetOutputPort("bin_camera.depth_image").Eval(station_context)
        assert (image.width(), image.height()) == (224, 171)

        robot.kill()
        robot.wait(timeout=10)
        simulator.AdvanceTo(2.5)  # 0.5 s of silence > the 0.25 s status timeout
        status = station.GetOutputPort("hardware_status").Eval(station_context)
        assert status.stale
        assert {"arm_STATUS", "gripper_STATUS"} <= set(status.stale_channels)
        assert "arm_STATUS: no message for" in status.reason()
    finally:
        if robot.poll() is None:
            robot.kill()
            robot.wait(timeout=10)


def _laundry(*args: str, log=None, stderr=None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "diagrams.cli", *args], cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)}, stdout=subprocess.PIPE,
        stderr=stderr if stderr is not None else log, text=True)


def test_ironing_runs_against_the_hardware_sim_and_stops_when_it_dies(url, tmp_path):
    """``laundry hardware-sim`` (the ironing station, cloth and cameras) and
    ``laundry run ironing --hardware`` as two processes on loopback multicast: a short run
    completes; a long one stops with the stale-status message when the robot is killed.
    Both ends run at real-time rate 0.1, which the simulated cloth scene keeps up with on
    a loaded machine."""
    rate = "0.1"
    buses = f"lcm_buses: {{default: {{lcm_url: '{url}'}}}}"
    ironing = str(scenario_file("ironing"))
    robot = _laundry("hardware-sim", "--scenario-file", ironing, "--scenario-name",
                     "wrinkled", "--scenario-text", f"{{{buses}}}", "--realtime-rate", rate,
                     log=(tmp_path / "hardware_sim.log").open("w"))
    task = None
    try:
        short = _laundry("run", "ironing", "--hardware", "--realtime-rate", rate,
                         "--startup-timeout", "120", "--no-progress", "--out",
                         str(tmp_path / "short"), "--scenario-text",
                         f"{{{buses}, simulation_duration: 0.5}}",
                         stderr=subprocess.PIPE)
        out, err = short.communicate(timeout=300)
        assert short.returncode == 0, err
        metrics = json.loads(out)
        assert metrics["hardware"] is True and metrics["sim_time_s"] == pytest.approx(0.5)
        assert metrics["ground_truth_wrinkle_height_m"] is None  # no ground truth on hardware
        assert "every status channel delivered; measured arm [" in err

        task = _laundry("run", "ironing", "--hardware", "--realtime-rate", rate,
                        "--startup-timeout", "120", "--no-progress", "--out",
                        str(tmp_path / "long"), "--scenario-text",
                        f"{{{buses}, simulation_duration: 120}}", stderr=subprocess.PIPE)
        line = task.stderr.readline()
        while line and "every status channel delivered" not in line:
            line = task.stderr.readline()
        assert line, "the task never connected"
        time.sleep(2.0)
        robot.kill()
        robot.wait(timeout=10)
        out, err = task.communicate(timeout=120)
        assert task.returncode == 3, err
        assert "stale hardware status: arm_STATUS: no message for" in err
        assert "the robot holds its last command" in err
    finally:
        for process in (robot, task):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait(timeout=10)

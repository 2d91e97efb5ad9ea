"""``laundry hardware-sim`` on the command line."""

from __future__ import annotations

import json

from diagrams.cli import main
from stations.scenario import scenario_file

MEMQ = "{lcm_buses: {default: {lcm_url: 'memq://cli_test'}}}"


def test_hardware_sim_runs_for_its_duration(capsys):
    status = main(["hardware-sim", "--scenario-file", str(scenario_file("bin_picking")),
                   "--scenario-text", MEMQ, "--duration", "0.05", "--realtime-rate", "0"])
    out = capsys.readouterr()
    assert status == 0, out.err
    assert json.loads(out.out)["sim_time_s"] == 0.05
    assert "listening to arm_COMMAND, gripper_COMMAND; publishing arm_STATUS, " \
           "gripper_STATUS, bin_camera_IMAGES; on memq://cli_test" in out.err


def test_hardware_sim_bad_input_exits_2(capsys):
    path = str(scenario_file("bin_picking"))
    assert main(["hardware-sim", "--scenario-file", path, "--duration", "0"]) == 2
    assert "--duration 0.0: must be > 0" in capsys.readouterr().err
    assert main(["hardware-sim", "--scenario-file", path, "--scenario-name", "nope"]) == 2
    assert "no scenario named 'nope'" in capsys.readouterr().err

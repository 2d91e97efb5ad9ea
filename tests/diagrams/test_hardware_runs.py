"""Task diagrams in hardware mode (issue #8): built around the station's LCM interface,
driving the hardware-sim in process, and the ``laundry run TASK --hardware`` command line."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.bin_picking import build_bin_picking
from diagrams.cli import main
from diagrams.contour_tracing import build_contour_tracing, hardware_scenario
from diagrams.hardware_mode import HardwareMode, start_task
from diagrams.hardware_sim import make_hardware_sim
from diagrams.ironing import IroningTaskParams, build_ironing
from diagrams.unfolding import build_unfolding
from diagrams.washer_loading import build_washer_loading
from stations.hardware import HardwareStartupError
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.ironing.hybrid_force_controller import Stage
from tests.stations.hardware.conftest import memq_lcm

MEMQ = "{lcm_buses: {default: {lcm_url: 'memq://hardware_run_test'}}}"


def _scenario(task: str, name: str = "default"):
    return load_scenario(filename=scenario_file(task), scenario_name=name)


@pytest.mark.parametrize("task, build", [
    ("bin_picking", lambda s, h: build_bin_picking(s, "entropy", hardware=h)[:2]),
    ("washer_loading", lambda s, h: (lambda d, x: (d, x["station"]))(
        *build_washer_loading(s, hardware=h))),
    ("unfolding", lambda s, h: (lambda d, x: (d, x["station"]))(
        *build_unfolding(s, hardware=h))),
    ("ironing", lambda s, h: (lambda t: (t.diagram, t.station))(
        build_ironing(_scenario("ironing", "wrinkled"), hardware=h))),
    ("contour_tracing", lambda s, h: build_contour_tracing(s, "rectangle", 200,
                                                           hardware=h)[:2]),
])
def test_every_task_diagram_builds_around_the_hardware_station(task, build):
    diagram, station = build(_scenario(task), HardwareMode(lcm=memq_lcm()))
    assert station.HasOutputPort("hardware_status")
    assert not station.HasOutputPort("cloth.ground_truth")
    # every command input of the station is driven by the task (nothing left unconnected)
    simulator = Simulator(diagram)
    silent = r"no message within 0\.2 s on (tracing_)?arm_STATUS"
    with pytest.raises(HardwareStartupError, match=silent):
        start_task(simulator, station, HardwareMode(startup_timeout_s=0.2))


def test_ironing_in_hardware_mode_drives_the_hardware_sim_and_parks_the_iron():
    """One diagram, two halves on one memq bus: the ironing task diagram around the
    hardware-mode station, and the hardware-sim; the force controller parks the iron
    (commands out over LCM, the measured state back) and the iron reaches the park point."""
    scenario = _scenario("ironing", "wrinkled")
    lcm = memq_lcm()
    builder = DiagramBuilder()
    robot = builder.AddSystem(make_hardware_sim(scenario, lcm=lcm))
    params = IroningTaskParams()
    task = build_ironing(scenario, params, hardware=HardwareMode(lcm=lcm))
    builder.AddSystem(task.diagram)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    controller_context = task.controller.GetMyContextFromRoot(context)
    plant = robot.GetSubsystemByName("station").GetSubsystemByName("plant")
    soleplate = plant.GetFrameByName("soleplate", plant.GetModelInstanceByName("iron"))
    model = make_planning_model(scenario).plant()
    start = soleplate.CalcPoseInWorld(plant.GetMyContextFromRoot(context)).translation()
    park = np.asarray(params.controller.park_p_W)
    assert np.linalg.norm(start - park) > 0.05, "the iron starts away from the park point"
    stage = None
    while stage != Stage.PARKED.value and context.get_time() < 4.0:
        simulator.AdvanceTo(context.get_time() + 0.05)
        stage = task.controller.GetOutputPort("status").Eval(controller_context).stage
    assert stage == Stage.PARKED.value, f"not parked by {context.get_time():.2f} s"
    p = soleplate.CalcPoseInWorld(plant.GetMyContextFromRoot(context)).translation()
    assert np.linalg.norm(p - park) < 0.02, (p, park)  # the simulated robot is there
    station_context = task.station.GetMyContextFromRoot(context)
    q_measured = task.station.GetOutputPort("arm.state_estimated").Eval(station_context)
    q_sim = plant.GetPositions(plant.GetMyContextFromRoot(context),
                               plant.GetModelInstanceByName("arm"))
    np.testing.assert_allclose(q_measured[:len(q_sim)], q_sim, atol=0.02)
    assert model.num_positions() == plant.num_positions()
    status = task.station.GetOutputPort("hardware_status").Eval(station_context)
    assert status.ok, status.reason()


def test_run_hardware_without_a_robot_exits_3_naming_the_silent_channels(capsys, tmp_path):
    code = main(["run", "bin-picking", "--hardware", "--startup-timeout", "0.3",
                 "--method", "entropy", "--scenario-text", MEMQ, "--out", str(tmp_path),
                 "--no-progress"])
    err = capsys.readouterr().err
    assert code == 3, err
    assert "no message within 0.3 s on arm_STATUS, gripper_STATUS, bin_camera_IMAGES" in err


@pytest.mark.parametrize("argv, message", [
    (["run", "bin-picking", "--realtime-rate", "0.5"], "--realtime-rate: only with --hardware"),
    (["run", "bin-picking", "--hardware", "--status-timeout", "0"], "must be > 0"),
    (["run", "bin-picking", "--hardware", "--realtime-rate", "-1"], "must be > 0"),
    (["run", "bin-picking", "--hardware", "--episodes", "2"], "one episode"),
    (["run", "bin-picking", "--hardware"], "pick with one --method"),
])
def test_run_hardware_bad_options_exit_2(argv, message, capsys, tmp_path):
    code = main([*argv, "--scenario-text", MEMQ, "--out", str(tmp_path), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err
    assert not (tmp_path / "metrics.json").exists()



def test_contour_tracing_on_hardware_needs_the_finger_camera():
    scenario = _scenario("contour_tracing")
    assert list(hardware_scenario(scenario).cameras) == ["finger_camera"]
    del scenario.cameras["finger_camera"]
    with pytest.raises(ValueError, match="needs the camera 'finger_camera'"):
        hardware_scenario(scenario)

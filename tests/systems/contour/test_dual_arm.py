"""The two-arm contour tracer's state machine on its own (station plant, fixed inputs)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.sensors import ImageRgba8U

from diagrams.contour_tracing import tracing_scenario
from stations.scenario import load_scenario, scenario_file
from stations.station import make_station, station_plant
from systems.contour import dual_arm as mut


@pytest.fixture(scope="module")
def plant():
    scenario = load_scenario(filename=scenario_file("contour_tracing"), scenario_name="default")
    station = make_station(tracing_scenario(scenario))
    return station, station_plant(station)


def _run_with_image(plant_pair, gray: int):
    _, plant = plant_pair
    dut = mut.DualArmContourTracer(plant, task=mut.TaskParams(present_s=1.0))
    sim = Simulator(dut)
    ctx = sim.get_mutable_context()
    pc = plant.CreateDefaultContext()
    for arm in ("tracing_arm", "hanging_arm"):
        q = plant.GetPositions(pc, plant.GetModelInstanceByName(arm))
        dut.GetInputPort(f"{arm}.state").FixValue(ctx, np.concatenate([q, 0 * q]))
    img = ImageRgba8U(640, 480)
    img.mutable_data[:] = gray
    img.mutable_data[:, :, 3] = 255
    dut.GetInputPort("finger_image").FixValue(ctx, img)
    sim.AdvanceTo(2.6)  # present (1 s) + settle, then the first image at t = 2
    return dut, dut.GetOutputPort("status").Eval(ctx), ctx


def test_ports(plant):
    dut = mut.DualArmContourTracer(plant[1])
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "finger_image", "tracing_arm.state", "hanging_arm.state"]
    assert [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())] == [
        "tracing_arm.position", "tracing_gripper.position", "hanging_arm.position",
        "hanging_gripper.position", "regrasp_count", "regrasp_point_W", "regrasp_events",
        "trace", "developed_shape_raw", "developed_shape_corrected", "status"]


@pytest.mark.parametrize("gray, words", [(225, "no cloth"), (30, "fills")])
def test_lost_contour_stops_the_tracer_with_the_reason(plant, gray, words):
    dut, status, ctx = _run_with_image(plant, gray)
    assert status.mode == "stopped"
    assert "lost contour" in status.reason and words in status.reason
    assert status.trace.images == 1 and len(status.trace.chain) == 0
    assert not dut.GetOutputPort("developed_shape_corrected").Eval(ctx).ok
    # The hands hold where they are.
    q = dut.GetOutputPort("tracing_arm.position").Eval(ctx)
    np.testing.assert_allclose(q, status.tracing_knots[-1])


def test_bad_parameters_are_named(plant):
    with pytest.raises(ValueError, match="hold_normal_W must be a horizontal unit vector"):
        mut.TaskParams(hold_normal_W=(0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="move_fraction"):
        mut.TaskParams(move_fraction=0.0)
    with pytest.raises(ValueError, match="task must be a TaskParams"):
        mut.DualArmContourTracer(plant[1], task=object())

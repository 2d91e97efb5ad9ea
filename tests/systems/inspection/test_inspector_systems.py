"""DrumInspector / FloorInspector as Drake systems: ports, reference latching, reports."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.sensors import ImageRgba8U

from systems.inspection import (
    STATUS_NO_REFERENCE,
    STATUS_OK,
    STATUS_TAG_NOT_FOUND,
    DrumInspector,
    FloorInspector,
)
from tests.systems.inspection.synthetic import X_WC_FRONT, K, washer_image

PATCH = (-0.05, 0.05, -0.22, -0.12, (200, 30, 30))


def _rgba(rgb):
    image = ImageRgba8U(rgb.shape[1], rgb.shape[0])
    image.mutable_data[:, :, :3] = rgb
    image.mutable_data[:, :, 3] = 255
    return image


def test_ports_and_names():
    dut = DrumInspector(K, X_WC=X_WC_FRONT)
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "rgb_image", "X_WC", "capture_reference"]
    assert dut.get_output_port(0).get_name() == "drum_report"
    assert FloorInspector(K).get_output_port(0).get_name() == "floor_report"


def test_capture_reference_latches_on_request_only():
    dut = DrumInspector(K, X_WC=X_WC_FRONT)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    empty, loaded = washer_image(), washer_image(patch=PATCH)
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(empty))
    dut.GetInputPort("capture_reference").FixValue(context, [0.0])
    simulator.AdvanceTo(0.25)
    assert dut.reference(context) is None
    report = dut.GetOutputPort("drum_report").Eval(context)
    assert report.status == STATUS_NO_REFERENCE and report.p_WO is not None
    dut.GetInputPort("capture_reference").FixValue(context, [1.0])
    simulator.AdvanceTo(0.35)
    assert np.array_equal(dut.reference(context), empty)
    dut.GetInputPort("capture_reference").FixValue(context, [0.0])
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(loaded))
    simulator.AdvanceTo(0.55)
    assert np.array_equal(dut.reference(context), empty)  # kept while the flag is low
    report = dut.GetOutputPort("drum_report").Eval(context)
    assert report.status == STATUS_OK and report.item_outside
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(washer_image(tag=False)))
    report = dut.GetOutputPort("drum_report").Eval(context)
    assert report.status == STATUS_TAG_NOT_FOUND and not report.item_outside


def test_a_stored_reference_set_in_the_context_is_used_and_kept():
    dut = DrumInspector(K, X_WC=X_WC_FRONT, reference_time_s=0.0)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    empty, loaded = washer_image(), washer_image(patch=PATCH)
    dut.set_reference(context, empty)
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(loaded))
    simulator.AdvanceTo(0.25)  # already latched: the loaded frame does not replace it
    assert np.array_equal(dut.reference(context), empty)
    assert dut.GetOutputPort("drum_report").Eval(context).item_outside
    with pytest.raises(ValueError, match="reference image"):
        dut.set_reference(context, empty[:10])


def test_unconnected_capture_latches_once_after_reference_time_and_skips_black_frames():
    dut = FloorInspector(K, X_WC=X_WC_FRONT, reference_time_s=0.2)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    black = np.zeros((K.height, K.width, 3), np.uint8)
    first, later = washer_image(), washer_image(patch=PATCH)
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(black))
    simulator.AdvanceTo(0.25)
    assert dut.reference(context) is None  # not rendered yet: not latched
    assert dut.GetOutputPort("floor_report").Eval(context).status == STATUS_NO_REFERENCE
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(first))
    simulator.AdvanceTo(0.35)
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(later))
    simulator.AdvanceTo(0.55)
    assert np.array_equal(dut.reference(context), first)  # once only
    report = dut.GetOutputPort("floor_report").Eval(context)
    assert report.status == STATUS_OK and report.item_fallen


def test_construction_errors():
    with pytest.raises(ValueError, match="params"):
        DrumInspector(K, params=object())
    with pytest.raises(ValueError, match="reference_image"):
        DrumInspector(K, reference_image=np.zeros((10, 10, 3), np.uint8))
    with pytest.raises(ValueError, match="roi"):
        FloorInspector(K, roi=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="X_WC"):
        FloorInspector(K, X_WC=np.eye(4))
    dut = DrumInspector(K)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("rgb_image").FixValue(context, _rgba(washer_image()))
    with pytest.raises(ValueError, match="X_WC input port is not connected"):
        dut.GetOutputPort("drum_report").Eval(context)

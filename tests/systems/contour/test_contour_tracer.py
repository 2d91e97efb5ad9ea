"""The ContourTracer LeafSystem in a closed kinematic loop with a synthetic finger camera."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from systems.contour import contour_tracer as mut
from systems.contour.local_image import FingerCameraGeometry
from systems.contour.tracing_law import TracingParams

from .synthetic import BRIGHT, half_plane_c, render, rot, world_to_c

CAM = FingerCameraGeometry()


class KinematicFingerCamera(LeafSystem):
    """A hand that follows the tracer's body twist exactly, and its finger camera's image of
    a cloth polygon in the plane (test stand-in for the station)."""

    def __init__(self, cloth_w, substeps_per_cycle=20, cycle_s=1.0):
        super().__init__()
        self._cloth = np.asarray(cloth_w)
        self._cmd = self.DeclareVectorInputPort("tracing_command", 7)
        self._pose = self.DeclareDiscreteState(3)  # [o_x, o_y, β]
        self._dt = cycle_s / substeps_per_cycle
        # Offset by half a step, so the tracer (at whole cycles) sees completed moves.
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, self._dt / 2, self._step)
        self.DeclareAbstractOutputPort(
            "image", lambda: AbstractValue.Make(ImageRgba8U(CAM.width_px, CAM.height_px)),
            self._render, prerequisites_of_calc={self.discrete_state_ticket(self._pose)})

    def _step(self, context, state):
        o_x, o_y, beta = context.get_discrete_state(self._pose).get_value()
        V = self._cmd.Eval(context)
        w, v = V[2], np.array([-V[4], V[3]])  # C → Σ_c
        o = np.array([o_x, o_y]) + rot(beta + 0.5 * w * self._dt) @ v * self._dt
        state.get_mutable_vector(self._pose).SetFromVector([*o, beta + w * self._dt])

    def _render(self, context, output):
        o_x, o_y, beta = context.get_discrete_state(self._pose).get_value()
        rng = np.random.default_rng(int(1e3 * context.get_time()))
        img = ImageRgba8U(CAM.width_px, CAM.height_px)
        img.mutable_data[:] = render(world_to_c(self._cloth, np.array([o_x, o_y]), beta), CAM,
                                     rng, rgba=True)
        output.set_value(img)


def _loop(cloth_w, **kwargs):
    builder = DiagramBuilder()
    dut = builder.AddSystem(mut.ContourTracer(**kwargs))
    hand = builder.AddSystem(KinematicFingerCamera(cloth_w))
    builder.Connect(hand.GetOutputPort("image"), dut.GetInputPort("finger_image"))
    builder.Connect(dut.GetOutputPort("tracing_command"), hand.GetInputPort("tracing_command"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    return sim, dut, hand


def test_ports_and_initial_outputs():
    dut = mut.ContourTracer()
    assert [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())] == [
        "finger_image"]
    assert [dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())] == [
        "tracing_command", "trace", "corners", "developed_shape"]
    assert dut.GetOutputPort("tracing_command").size() == 7
    ctx = dut.CreateDefaultContext()
    np.testing.assert_array_equal(dut.GetOutputPort("tracing_command").Eval(ctx),
                                  [0, 0, 0, 0, 0, 0, TracingParams().grip_width_m])
    assert not dut.GetOutputPort("developed_shape").Eval(ctx).ok
    assert dut.GetOutputPort("corners").Eval(ctx).count == 0
    assert dut.GetOutputPort("trace").Eval(ctx).images == 0
    with pytest.raises(ValueError, match="tracing must be a TracingParams"):
        mut.ContourTracer(tracing=CAM)


def test_traces_a_straight_edge_in_closed_loop():
    tilt = np.radians(15.0)
    sim, dut, _ = _loop(half_plane_c([0.004, 0.0], tilt, size_m=3.0))
    sim.AdvanceTo(8.5)  # images at t = 0, 1, …, 8
    ctx = dut.GetMyContextFromRoot(sim.get_context())
    trace = dut.GetOutputPort("trace").Eval(ctx)
    assert trace.images == 9 and trace.images_lost == 0
    params = TracingParams()
    assert trace.last.grip_depth_m == pytest.approx(params.g_h_ref_m, abs=4 * CAM.m_per_px_row)
    # The camera turned to the edge (dead-reckoned heading = −tilt).
    assert trace.heading_rad == pytest.approx(-tilt, abs=np.radians(0.5))
    pts = trace.points_m(mut.LocalImageParams())
    d = pts[-1] - pts[0]
    assert np.degrees(np.arctan2(d[1], d[0])) == pytest.approx(15.0, abs=0.3)
    span = (CAM.width_px - 1 - 2 * 3) * CAM.m_per_px_col
    assert np.linalg.norm(d) == pytest.approx(9 * span, rel=0.02)
    assert dut.GetOutputPort("corners").Eval(ctx).count == 0
    shape = dut.GetOutputPort("developed_shape").Eval(ctx)
    assert shape.ok and shape.num_nodes == 2
    assert shape.side_lengths_m[0] == pytest.approx(np.linalg.norm(d))
    # The command holds the last cycle's move: along the edge, grip width of eq. 3.
    cmd = dut.GetOutputPort("tracing_command").Eval(ctx)
    assert cmd[3] == pytest.approx(span / params.cycle_s, rel=0.03)  # v along x_C = y_c
    assert cmd[6] == params.grip_width_m


@pytest.mark.parametrize("turn_deg", [45.0, 90.0])
def test_follows_and_finds_a_corner_in_closed_loop(turn_deg):
    # Cloth below a polyline that turns clockwise (seen from the camera) at y = 0.12 m.
    turn = np.radians(turn_deg)
    a, b = np.array([0.004, -1.0]), np.array([0.004, 0.12])
    c = b + np.array([-np.sin(turn), np.cos(turn)])
    cloth = np.array([a, b, c, c - [2.0, 2.0], a - [2.0, 0.0]])
    sim, dut, _ = _loop(cloth, corners=mut.CornerParams(varsigma_px=200))
    sim.AdvanceTo(8.5)
    ctx = dut.GetMyContextFromRoot(sim.get_context())
    trace = dut.GetOutputPort("trace").Eval(ctx)
    assert trace.images == 9 and trace.images_lost == 0
    # Past the corner the hand has turned with the edge (30° per cycle at most) and holds
    # the reference grip depth again.
    assert trace.heading_rad == pytest.approx(turn, abs=np.radians(1.0))
    assert trace.last.grip_depth_m == pytest.approx(TracingParams().g_h_ref_m, abs=0.3e-3)
    corners = dut.GetOutputPort("corners").Eval(ctx)
    assert corners.count == 1
    assert np.degrees(corners.theta_rad[0]) == pytest.approx(turn_deg, abs=2.0)
    # Where: 0.12 m along the edge from the world origin, i.e. from the first P_k (at
    # ^c y = −23.7 mm) 0.1437 m along x_D.
    first_pk_y = (3 - (CAM.width_px - 1) / 2) * CAM.m_per_px_col
    np.testing.assert_allclose(corners.points[0], [0.12 - first_pk_y, 0.0], atol=0.5e-3)
    shape = dut.GetOutputPort("developed_shape").Eval(ctx)
    assert shape.num_nodes == 3
    assert shape.side_lengths_m[0] == pytest.approx(0.12 - first_pk_y, abs=0.5e-3)
    assert np.degrees(shape.deflection_rad[1]) == pytest.approx(turn_deg, abs=2.0)


def test_lost_contour_stops_the_hand_and_keeps_the_trace():
    dut = mut.ContourTracer()
    sim = Simulator(dut)
    ctx = sim.get_mutable_context()
    rng = np.random.default_rng(0)

    def feed(array, t):
        img = ImageRgba8U(CAM.width_px, CAM.height_px)
        img.mutable_data[:] = array
        dut.GetInputPort("finger_image").FixValue(ctx, img)
        sim.AdvanceTo(t)  # one tracing cycle (images at t = 0, 1, …)

    feed(render(half_plane_c([0.0, 0.0], 0.0), CAM, rng, rgba=True), 0.5)
    before = dut.GetOutputPort("trace").Eval(ctx)
    assert before.images == 1 and before.last.ok and len(before.chain) > 600
    assert np.any(dut.GetOutputPort("tracing_command").Eval(ctx)[:6] != 0)
    feed(np.full((CAM.height_px, CAM.width_px, 4), BRIGHT, np.uint8), 1.5)
    trace = dut.GetOutputPort("trace").Eval(ctx)
    assert not trace.last.ok and "no cloth" in trace.last.reason
    assert trace.images == 2 and trace.images_lost == 1
    np.testing.assert_array_equal(trace.chain, before.chain)
    cmd = dut.GetOutputPort("tracing_command").Eval(ctx)
    np.testing.assert_array_equal(cmd[:6], 0.0)
    assert cmd[6] == TracingParams().grip_width_m

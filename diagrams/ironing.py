"""The ironing task diagram (Estévez et al. §4): perceive → plan → iron → repeat.

::

    station ── {camera}.depth/rgb/pose, per view ─→ TsdfFusion ── point_cloud ─→ WiLDPathPlanner
       ▲   └── arm.state_estimated, iron.wrench ─→ HybridForceController     plan ─→ Supervisor
       └──────────────── arm.position ←─────────── position_command ←── stroke ──┘   ↑ status

Reconstruction (§4.1, the paper's Kinect Fusion): the depth views of every depth camera of
the scenario (``IroningTaskParams.cameras``; the ironing scenarios have two Kinect v2, and
``single_view`` one) are fused by ``TsdfFusion`` in a TSDF volume over the board (its box
from the board's collision geometry, grown by ``fusion_margin_m``) into one cloud, which
the planner segments; one view works the same way.

The supervisor's state machine (abstract state, periodic unrestricted update): wait until
the controller has parked the iron out of the camera's view → wait for a fresh camera frame
→ PERCEIVE (evaluate the planner's plan: WiLD on the fused cloud) → if the
wrinkleness (eq. 11) is below ε, the plan is empty ("no wrinkle", "no garment", ...) or N
strokes were made: DONE; else send the path as a stroke and wait until the controller has
ironed it and parked again → PERCEIVE ... The planner renders and plans only when the
supervisor reads it.

``run_task`` writes ``metrics.json`` keys (ARCHITECTURE §10): ``wrinkleness`` (one per
perception, first = before ironing), ``iterations`` (strokes ironed), ``force_error_rms_frac``
and ``force_error_max_frac`` (|F_z − F_dz| / |F_dz| over every FOLLOW sample of the
controller's low-passed F/T reading), ``path_error_rms_m`` (board-plane distance of the
iron to the path while following), ``time_per_iteration_s`` (simulated time of each stroke,
from sending the path to parked again); plus ``sim_time_s``, ``wall_time_s``,
``real_time_factor`` and extras (below), among them ``views_fused`` (depth views fused
per perception) and ``fused_points`` (points of the fused cloud, one per perception).
Simulation-only scoring figures come from the
``cloth.ground_truth`` port, never seen by the algorithms.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Meshcat
from pydrake.planning import RobotDiagram
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink
from tqdm import tqdm

from diagrams.camera_pictures import write_camera_pictures
from diagrams.hardware_mode import (
    HardwareMode,
    add_task_station,
    has_ground_truth,
    start_task,
)
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, RunTiming, make_simulator, wait_for_meshcat_viewer
from diagrams.task_run import RunOptions
from stations.cameras import camera_info
from stations.planning_model import make_planning_model
from stations.scenario import Scenario
from systems.ironing.force_control import Phase
from systems.ironing.fusion import FusionParams
from systems.ironing.fusion_system import TsdfFusion
from systems.ironing.hybrid_force_controller import (
    PHASE_CODES,
    TELEMETRY,
    ControllerStatus,
    HybridForceController,
    HybridForceControllerParams,
    IroningStroke,
)
from systems.ironing.planner import IroningPlan, PlannerParams
from systems.ironing.wild_system import WiLDPathPlanner

CAMERA = "overhead_camera"
# The paper's §5.2 values, except H_t of eq. 8: 0.98 instead of 0.95. The simulated ridges
# (12–30 mm high, σ 15–30 mm, settled) are gentler than the paper's real wrinkles: at 0.95
# WiLD finds almost none of them (mean JSI 0.23 on the benchmark's 10 garments, 0.56 at
# 0.98; flat cloth under the Kinect v2 noise model stays above 0.98). ``python
# benchmarks/ironing.py`` prints both.
_PAPER_PLANNER = PlannerParams()
STATION_PLANNER = replace(_PAPER_PLANNER, projection=replace(_PAPER_PLANNER.projection,
                                                             wild_high=0.98))
FOLLOW = PHASE_CODES[Phase.FOLLOW]


@dataclass(frozen=True)
class IroningTaskParams:
    """The iteration loop of §5.2 (ours where the paper gives no value)."""

    max_iterations: int = 4  # N: strokes at most
    wrinkleness_epsilon: float = 0.001  # ε: "sufficiently close to 0 to be negligible"
    update_period_s: float = 0.05  # the supervisor's period
    fresh_frame_s: float = 0.25  # after parking, wait this long (a frame taken at rest)
    # "wild": iron the planner's path (§4.1); "straight": the naive baseline of the
    # benchmark, one straight stroke along the board's long axis through the garment's
    # centre (ARCHITECTURE §11), whatever the wrinkles.
    strokes: str = "wild"
    controller: HybridForceControllerParams = field(
        default_factory=HybridForceControllerParams)
    planner: PlannerParams = field(default_factory=lambda: STATION_PLANNER)
    # Reconstruction: the scenario cameras whose depth views are fused (empty: every camera
    # with depth, in scenario order), the TSDF parameters, and (when ``fusion.bounds_W`` is
    # None) the fusion volume: the board's box grown by ``fusion_margin_m`` sideways, from
    # ``fusion_below_m`` below its top to ``fusion_above_m`` above (ours; the planner looks
    # no higher than garment_max_height_m = 0.10 m above the board).
    cameras: tuple[str, ...] = ()
    fusion: FusionParams = field(default_factory=FusionParams)
    fusion_margin_m: float = 0.10
    fusion_below_m: float = 0.05
    fusion_above_m: float = 0.15

    def __post_init__(self) -> None:
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 0):
            raise ValueError(f"max_iterations must be a non-negative integer, got "
                             f"{self.max_iterations!r}")
        if not self.wrinkleness_epsilon >= 0:
            raise ValueError("wrinkleness_epsilon must be non-negative")
        if self.strokes not in ("wild", "straight"):
            raise ValueError(f"strokes must be 'wild' or 'straight', got {self.strokes!r}")
        for name in ("update_period_s", "fresh_frame_s", "fusion_above_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        for name in ("fusion_margin_m", "fusion_below_m"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be non-negative")
        if isinstance(self.cameras, str):
            raise ValueError(f"cameras must be a tuple of camera names, got {self.cameras!r}")


@dataclass(frozen=True)
class Perception:
    """One perception: when, the plan, and how long the planner took (wall)."""

    time_s: float
    plan: IroningPlan
    wall_s: float


@dataclass(frozen=True)
class Stroke:
    """One ironing stroke: sent and finished (sim time), and the fault ("" if none)."""

    stroke_id: int
    start_s: float
    end_s: float = math.nan
    fault: str = ""


@dataclass(frozen=True)
class SupervisorState:
    phase: str = "wait_park"  # wait_park | settle | perceive | iron | done
    since_s: float = 0.0
    iteration: int = 0
    perceptions: tuple[Perception, ...] = ()
    strokes: tuple[Stroke, ...] = ()
    stroke: IroningStroke = field(default_factory=IroningStroke)
    reason: str = ""

    @property
    def done(self) -> bool:
        return self.phase == "done"


class IroningSupervisor(LeafSystem):
    """The task state machine of the ironing loop (see the module docstring).

    .. pydrake_system::

        name: IroningSupervisor
        input_ports:
        - plan
        - controller_status
        output_ports:
        - stroke
        - task_state
    """

    def __init__(self, params: IroningTaskParams = IroningTaskParams()):
        super().__init__()
        self._params = params
        self._plan = self.DeclareAbstractInputPort(
            "plan", AbstractValue.Make(IroningPlan.empty("no input")))
        self._status = self.DeclareAbstractInputPort(
            "controller_status", AbstractValue.Make(ControllerStatus()))
        self._index = self.DeclareAbstractState(AbstractValue.Make(SupervisorState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(params.update_period_s, 0.0, self._update)
        ticket = {self.abstract_state_ticket(self._index)}
        self.DeclareAbstractOutputPort(
            "stroke", lambda: AbstractValue.Make(IroningStroke()),
            lambda c, o: o.set_value(self.state(c).stroke), prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "task_state", lambda: AbstractValue.Make(SupervisorState()),
            lambda c, o: o.set_value(self.state(c)), prerequisites_of_calc=ticket)

    def state(self, context) -> SupervisorState:
        return context.get_abstract_state(int(self._index)).get_value()

    def _update(self, context, state) -> None:
        s = self.step(self.state(context), context.get_time(),
                      self._status.Eval(context), lambda: self._plan.Eval(context))
        state.get_mutable_abstract_state(int(self._index)).set_value(s)

    def step(self, s: SupervisorState, t: float, status: ControllerStatus, plan_of
             ) -> SupervisorState:
        p = self._params
        if s.phase == "wait_park":
            return replace(s, phase="settle", since_s=t) if status.finished else s
        if s.phase == "settle":
            return replace(s, phase="perceive") if t - s.since_s >= p.fresh_frame_s else s
        if s.phase == "perceive":
            start = time.perf_counter()
            plan: IroningPlan = plan_of()
            perceptions = (*s.perceptions, Perception(t, plan, time.perf_counter() - start))
            s = replace(s, perceptions=perceptions)
            w = plan.wrinkleness
            if plan.is_empty:
                return replace(s, phase="done", reason=plan.reason)
            if w < p.wrinkleness_epsilon:
                return replace(s, phase="done",
                               reason=f"wrinkleness {w:.4f} < ε = {p.wrinkleness_epsilon}")
            if s.iteration >= p.max_iterations:
                return replace(s, phase="done", reason=f"{p.max_iterations} iterations made "
                                                       f"(wrinkleness {w:.4f})")
            path = np.array(plan.path_W) if p.strokes == "wild" else straight_stroke(plan)
            stroke = IroningStroke(s.iteration, path)
            return replace(s, phase="iron", since_s=t, stroke=stroke,
                           strokes=(*s.strokes, Stroke(s.iteration, t)))
        if s.phase == "iron":
            if status.stroke_id == s.stroke.stroke_id and status.finished:
                last = replace(s.strokes[-1], end_s=t, fault=status.fault)
                return replace(s, phase="settle", since_s=t, iteration=s.iteration + 1,
                               strokes=(*s.strokes[:-1], last))
            return s
        return s


def straight_stroke(plan: IroningPlan, axis_W=(0.0, 1.0, 0.0), margin_m: float = 0.03,
                    spacing_m: float = 0.01) -> np.ndarray:
    """The baseline stroke: along ``axis_W`` (the board's long axis) through the centre of
    the plan's garment mask, from end to end less ``margin_m``, on the board plane."""
    rows, cols = np.nonzero(plan.garment_mask)
    if len(rows) == 0 or plan.projection is None:
        return np.zeros((0, 3))
    p_W = plan.projection.pixel_to_world(np.column_stack([rows, cols]))
    c = p_W.mean(axis=0)
    a = np.asarray(axis_W, float) / np.linalg.norm(axis_W)
    s = (p_W - c) @ a
    lo, hi = s.min() + margin_m, s.max() - margin_m
    if hi <= lo:
        return c[None, :]
    t = np.linspace(lo, hi, max(2, int((hi - lo) / spacing_m) + 1))
    return c + t[:, None] * a


@dataclass
class IroningDiagram:
    diagram: Diagram
    station: Diagram
    fusion: TsdfFusion
    planner: WiLDPathPlanner
    controller: HybridForceController
    supervisor: IroningSupervisor
    telemetry: VectorLogSink


def ironing_views(scenario: Scenario, params: IroningTaskParams = IroningTaskParams()
                  ) -> list[str]:
    """The cameras whose depth views are fused: ``params.cameras``, or every camera of the
    scenario with depth (ValueError when there is none, or a named one is missing)."""
    if params.cameras:
        for name in params.cameras:
            if name not in scenario.cameras:
                raise ValueError(f"ironing: no camera '{name}' to fuse (cameras: "
                                 f"{', '.join(scenario.cameras) or 'none'})")
            if not scenario.cameras[name].depth:
                raise ValueError(f"ironing: camera '{name}' has no depth image to fuse")
        return list(params.cameras)
    names = [name for name, camera in scenario.cameras.items() if camera.depth]
    if not names:
        raise ValueError(f"ironing needs a depth camera over the board, e.g. '{CAMERA}' "
                         f"(cameras: {', '.join(scenario.cameras) or 'none'})")
    return names


def board_fusion_volume(model: RobotDiagram, params: IroningTaskParams = IroningTaskParams()
                        ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The TSDF volume (world box (min_xyz, max_xyz)) over the board: the world box of the
    board's top (its highest collision box in the scenario's ``model``,
    ``stations.planning_model.make_planning_model``; the board is welded) grown by
    ``params.fusion_margin_m`` sideways, from ``fusion_below_m`` below its top to
    ``fusion_above_m`` above."""
    plant = model.plant()
    inspector = model.scene_graph().model_inspector()
    context = plant.CreateDefaultContext()
    best = None
    for body_index in plant.GetBodyIndices(plant.GetModelInstanceByName("board")):
        body = plant.get_body(body_index)
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        for gid in plant.GetCollisionGeometriesForBody(body):
            shape = inspector.GetShape(gid)
            if not isinstance(shape, Box):
                continue
            half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
            corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * half
            p_W = (X_WB @ inspector.GetPoseInFrame(gid)).multiply(corners.T).T
            if best is None or p_W[:, 2].max() > best[:, 2].max():
                best = p_W
    if best is None:
        raise ValueError("ironing: the board model has no box collision geometry")
    m, top = params.fusion_margin_m, best[:, 2].max()
    lo = (*(best[:, :2].min(axis=0) - m), top - params.fusion_below_m)
    hi = (*(best[:, :2].max(axis=0) + m), top + params.fusion_above_m)
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi)


def check_ironing_scenario(scenario: Scenario,
                           params: IroningTaskParams = IroningTaskParams()) -> None:
    """Bad input for the ironing task, named (ValueError)."""
    if not scenario.garments:
        raise ValueError("ironing needs a garment on the board: use --scenario-name "
                         "wrinkled or --scenario-text \"{garments: [{kind: osawa_triangle, "
                         "placement: board, wrinkles: 2}]}\"")
    if scenario.garments[0].placement != "board":
        raise ValueError(f"ironing: garments[0].placement is '{scenario.garments[0].placement}'"
                         ", the garment must lie on the board (placement: board)")
    ironing_views(scenario, params)
    if "iron" not in scenario.force_torque_sensors:
        raise ValueError("ironing needs the force/torque sensor 'iron'")


def build_ironing(scenario: Scenario, params: IroningTaskParams = IroningTaskParams(),
                  meshcat: Meshcat | None = None, hardware: HardwareMode | None = None
                  ) -> IroningDiagram:
    """The ironing task diagram of ``scenario`` (see the module docstring), around the
    simulated station or, with ``hardware``, its LCM interface (``diagrams.hardware_mode``).
    The controller's kinematics and the board's geometry come from the scenario's model."""
    check_ironing_scenario(scenario, params)
    views = ironing_views(scenario, params)
    builder = DiagramBuilder()
    station = add_task_station(builder, scenario, meshcat, hardware)
    model = make_planning_model(scenario)
    plant = model.plant()
    iron = plant.GetModelInstanceByName("iron")
    fusion_params = params.fusion
    if fusion_params.bounds_W is None:
        fusion_params = replace(fusion_params, bounds_W=board_fusion_volume(model, params))
    fusion = builder.AddNamedSystem("tsdf_fusion", TsdfFusion(
        [camera_info(scenario.cameras[name]) for name in views], fusion_params,
        view_names=views))
    with_color = all(scenario.cameras[name].rgb for name in views)  # colour of all or none
    for k, name in enumerate(views):
        builder.Connect(station.GetOutputPort(f"{name}.depth_image"),
                        fusion.GetInputPort(f"depth_image_{k}"))
        builder.Connect(station.GetOutputPort(f"{name}.body_pose_in_world"),
                        fusion.GetInputPort(f"camera_pose_{k}"))
        if with_color:
            builder.Connect(station.GetOutputPort(f"{name}.rgb_image"),
                            fusion.GetInputPort(f"color_image_{k}"))
    planner = builder.AddNamedSystem("wild_planner", WiLDPathPlanner(params.planner))
    builder.Connect(fusion.GetOutputPort("point_cloud"), planner.GetInputPort("point_cloud"))
    controller = builder.AddNamedSystem("hybrid_force_controller", HybridForceController(
        plant, plant.GetModelInstanceByName("arm"), plant.GetFrameByName("soleplate", iron),
        plant.GetFrameByName("ft_sensor", iron), params.controller))
    builder.Connect(station.GetOutputPort("arm.state_estimated"),
                    controller.GetInputPort("arm_state"))
    builder.Connect(station.GetOutputPort("iron.wrench"), controller.GetInputPort("wrench"))
    builder.Connect(controller.GetOutputPort("position_command"),
                    station.GetInputPort("arm.position"))
    supervisor = builder.AddNamedSystem("supervisor", IroningSupervisor(params))
    builder.Connect(planner.GetOutputPort("plan"), supervisor.GetInputPort("plan"))
    builder.Connect(controller.GetOutputPort("status"),
                    supervisor.GetInputPort("controller_status"))
    builder.Connect(supervisor.GetOutputPort("stroke"), controller.GetInputPort("stroke"))
    telemetry = LogVectorOutput(controller.GetOutputPort("telemetry"), builder,
                                params.controller.period_s)
    controller.planning_model = model  # keeps the plant's owner alive with the system
    diagram = builder.Build()
    diagram.set_name("ironing")
    return IroningDiagram(diagram, station, fusion, planner, controller, supervisor,
                          telemetry)


def ground_truth_wrinkle_height_m(truth, board_z_m: float, ridge: np.ndarray) -> float:
    """Sim-only: the highest particle of the initially wrinkled cloth above the flat cloth
    (board + half the thickness is ≈ 0 for flat cloth), m."""
    if not ridge.any():
        return 0.0
    return float(np.max(truth.positions[ridge, 2]) - board_z_m)


@dataclass
class GroundTruthWrinkles:
    """Sim-only scoring: per perception, the initially wrinkled cloth's height above the
    board and the wrinkle field's maximum (``cloth.ground_truth``)."""

    port: object
    board_z_m: float
    ridge: np.ndarray
    heights_m: list[float] = field(default_factory=list)
    field_max: list[float] = field(default_factory=list)

    @classmethod
    def of(cls, station: Diagram, station_context, scenario: Scenario
           ) -> GroundTruthWrinkles | None:
        """The first scores (before ironing); None for a hardware-mode station."""
        if not has_ground_truth(station):
            return None
        plant = make_planning_model(scenario).plant()
        board_z = plant.GetFrameByName("top_center", plant.GetModelInstanceByName("board")
                                       ).CalcPoseInWorld(plant.CreateDefaultContext())
        port = station.GetOutputPort("cloth.ground_truth")
        ridge = port.Eval(station_context).wrinkle_field > 0.05
        truth = cls(port, float(board_z.translation()[2]), ridge)
        truth.score(station_context)
        return truth

    def score(self, station_context) -> None:
        truth = self.port.Eval(station_context)
        self.heights_m.append(ground_truth_wrinkle_height_m(truth, self.board_z_m, self.ridge))
        self.field_max.append(float(truth.wrinkle_field.max(initial=0.0)))


def _finite(x: float) -> float | None:
    return round(float(x), 6) if math.isfinite(x) else None


def run_ironing(scenario: Scenario, params: IroningTaskParams, out_dir: Path | None, *,
                meshcat: Meshcat | None = None, live: bool = False, progress: bool = False,
                label: str = "ironing", hardware: HardwareMode | None = None) -> dict:
    """Builds and simulates the ironing loop until DONE or ``simulation_duration``; writes
    pictures into ``out_dir`` (None: none) and returns the metrics. With ``hardware`` it runs
    against the robot (``diagrams.hardware_mode``: raises ``HardwareStartupError`` or
    ``HardwareStaleError``) and the ground-truth figures are None."""
    if not math.isfinite(scenario.simulation_duration) or scenario.simulation_duration <= 0:
        raise ValueError(f"simulation_duration must be finite and positive for a run, got "
                         f"{scenario.simulation_duration}")
    build_start = time.perf_counter()
    task = build_ironing(scenario, params, meshcat, hardware)
    build_s = time.perf_counter() - build_start
    simulator = make_simulator(task.diagram, scenario)
    if live:
        simulator.set_target_realtime_rate(1.0)
    root = simulator.get_mutable_context()
    station_context = task.station.GetMyContextFromRoot(root)
    sup_context = task.supervisor.GetMyContextFromRoot(root)
    truth = GroundTruthWrinkles.of(task.station, station_context, scenario)
    if meshcat is not None:
        start_recording(meshcat, live=live)
    duration = scenario.simulation_duration
    start = time.perf_counter()
    clock = start_task(simulator, task.station, hardware)
    chunk = 0.25
    show = progress and sys.stderr.isatty()
    bar = tqdm(total=round(duration, 2), desc=label, unit="sim s", disable=not show,
               leave=False)
    seen = 0
    t = 0.0
    while t < duration - 1e-9:
        t = min(duration, root.get_time() + chunk)
        clock.advance_to(t)
        bar.update(chunk)
        s = task.supervisor.state(sup_context)
        if len(s.perceptions) > seen:  # score each perception against the ground truth
            seen = len(s.perceptions)
            if seen > 1 and truth is not None:
                truth.score(station_context)
        if s.done:
            break
    bar.close()
    timing = RunTiming(root.get_time(), time.perf_counter() - start)
    s = task.supervisor.state(sup_context)
    log = task.telemetry.FindLog(root)
    data, times = log.data(), log.sample_times()
    col = {name: i for i, name in enumerate(TELEMETRY)}
    follow = data[col["phase"]] == FOLLOW
    f_d = params.controller.law.desired_force_z_N
    err = (data[col["force_z_N"]][follow] - f_d) / abs(f_d)
    raw = (data[col["raw_force_z_N"]][follow] - f_d) / abs(f_d)
    path_err = data[col["path_error_m"]][follow]
    path_err = path_err[np.isfinite(path_err)]
    strokes = s.strokes
    metrics = {
        **timing.as_metrics(),
        "build_time_s": round(build_s, 4),
        "wrinkleness": [_finite(p.plan.wrinkleness) for p in s.perceptions],
        "iterations": len([k for k in strokes if math.isfinite(k.end_s)]),
        "force_error_rms_frac": _finite(np.sqrt(np.mean(err**2))) if len(err) else None,
        "force_error_max_frac": _finite(np.max(np.abs(err))) if len(err) else None,
        "force_error_rms_frac_unfiltered": (_finite(np.sqrt(np.mean(raw**2)))
                                            if len(raw) else None),
        "path_error_rms_m": _finite(np.sqrt(np.mean(path_err**2))) if len(path_err) else None,
        "time_per_iteration_s": [_finite(k.end_s - k.start_s) for k in strokes],
        "perception_time_s": [round(p.wall_s, 4) for p in s.perceptions],
        "views_fused": task.fusion.num_views,
        "fused_points": [int(p.plan.n_input_points) for p in s.perceptions],
        "faults": [k.fault for k in strokes if k.fault],
        "follow_time_s": round(float(follow.sum()) * params.controller.period_s, 3),
        "desired_force_z_N": f_d,
        "controller_mode": params.controller.mode,
        "stop_reason": s.reason or f"simulation_duration {duration} s reached",
        "complete": s.done,
        "control_rate_hz": round(len(times) / timing.wall_time_s, 2)
        if timing.wall_time_s > 0 else None,
        "hardware": hardware is not None,
        # diagram time paused while a step blocked (hardware mode; diagrams.hardware_mode)
        "hardware_paused_s": round(clock.paused_s, 3) if hardware is not None else None,
        "ground_truth_wrinkle_height_m": truth and [round(h, 5) for h in truth.heights_m],
        "ground_truth_wrinkle_field_max_rad": truth and [round(f, 5) for f in truth.field_max],
        "plan_reasons": [p.plan.reason for p in s.perceptions],
    }
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        for k, p in enumerate(s.perceptions):
            write_plan_pictures(p.plan, out_dir, f"iteration_{k}")
        write_force_plot(times, data[col["force_z_N"]], data[col["phase"]], f_d,
                         out_dir / "force_vs_time.png", raw=data[col["raw_force_z_N"]])
        write_camera_pictures(task.station, station_context, out_dir)
    return metrics


# Pictures ------------------------------------------------------------------------------
def _upscale(img: np.ndarray, scale: int = 3) -> np.ndarray:
    return cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def write_plan_pictures(plan: IroningPlan, out_dir: Path, prefix: str) -> list[Path]:
    """``{prefix}_wild.png`` (WiLD map, turbo: low = red... NaN black), ``_mask.png`` (the
    eq. 8 wrinkle mask on the garment), ``_skeleton.png`` (region and skeleton) and
    ``_path.png`` (WiLD map with the path, start blue, end green). Nothing for a plan
    without images."""
    if plan.wild_image.size == 0:
        return []
    paths = []
    wild = np.asarray(plan.wild_image, dtype=np.float64)
    valid = np.isfinite(wild)
    if plan.descriptor == "wild":
        scaled = np.clip(np.nan_to_num(wild, nan=0.0), 0.0, 1.0)
    else:
        lo, hi = (np.nanpercentile(wild, [2, 98]) if valid.any() else (0.0, 1.0))
        scaled = np.clip((np.nan_to_num(wild, nan=lo) - lo) / max(hi - lo, 1e-9), 0, 1)
    wild_bgr = cv2.applyColorMap((255 * scaled).astype(np.uint8), cv2.COLORMAP_TURBO)
    wild_bgr[~valid] = 0
    garment = np.asarray(plan.garment_mask, bool)
    mask = np.zeros((*garment.shape, 3), np.uint8)
    mask[garment] = (90, 90, 90)
    if plan.wrinkle_mask.size:
        mask[np.asarray(plan.wrinkle_mask, bool)] = (255, 255, 255)
    skel = np.zeros_like(mask)
    skel[garment] = (60, 60, 60)
    if plan.region_mask.size:
        skel[np.asarray(plan.region_mask, bool)] = (0, 140, 255)
    if plan.skeleton.size:
        skel[np.asarray(plan.skeleton, bool)] = (255, 255, 255)
    path_img = wild_bgr.copy()
    pts = np.asarray(plan.path_px)
    for name, img in (("wild", wild_bgr), ("mask", mask), ("skeleton", skel)):
        file = out_dir / f"{prefix}_{name}.png"
        cv2.imwrite(str(file), _upscale(img))
        paths.append(file)
    big = _upscale(path_img)
    if len(pts):
        xy = (pts[:, ::-1] * 3 + 1).astype(np.int32)
        cv2.polylines(big, [xy.reshape(-1, 1, 2)], False, (255, 255, 255), 2)
        cv2.circle(big, tuple(int(v) for v in xy[0]), 6, (255, 0, 0), -1)
        cv2.circle(big, tuple(int(v) for v in xy[-1]), 6, (0, 200, 0), -1)
    file = out_dir / f"{prefix}_path.png"
    cv2.imwrite(str(file), big)
    paths.append(file)
    return paths


def write_force_plot(times: np.ndarray, force_z: np.ndarray, phase: np.ndarray, f_d: float,
                     path: Path, *, raw: np.ndarray | None = None,
                     size: tuple[int, int] = (900, 360)) -> Path:
    """F_z (N) vs time (s), drawn with OpenCV: low-passed F_z blue, unfiltered grey, F_dz
    dashed red, FOLLOW samples shaded."""
    w, h = size
    margin_l, margin_r, margin_t, margin_b = 60, 20, 20, 40
    img = np.full((h, w, 3), 255, np.uint8)
    t = np.asarray(times, float)
    f = np.asarray(force_z, float)
    if len(t) < 2:
        cv2.putText(img, "no force samples", (margin_l, h // 2), cv2.FONT_HERSHEY_SIMPLEX,
                    0.6, (0, 0, 0), 1)
        cv2.imwrite(str(path), img)
        return path
    finite = np.isfinite(f)
    f_lo = min(float(np.nanmin(f[finite])) if finite.any() else f_d, 1.5 * f_d)
    f_hi = max(float(np.nanmax(f[finite])) if finite.any() else 0.0, 5.0)
    t0, t1 = float(t[0]), float(t[-1])

    def X(v):
        return (margin_l + (np.asarray(v) - t0) / max(t1 - t0, 1e-9)
                * (w - margin_l - margin_r)).astype(np.int32)

    def Y(v):
        return (margin_t + (f_hi - np.asarray(v)) / max(f_hi - f_lo, 1e-9)
                * (h - margin_t - margin_b)).astype(np.int32)

    follow = np.asarray(phase) == FOLLOW
    for x in X(t[follow]):
        cv2.line(img, (int(x), margin_t), (int(x), h - margin_b), (235, 245, 235), 1)
    cv2.rectangle(img, (margin_l, margin_t), (w - margin_r, h - margin_b), (0, 0, 0), 1)
    for value in np.linspace(f_lo, f_hi, 5):
        y = int(Y(value))
        cv2.putText(img, f"{value:.0f}", (5, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    for value in np.linspace(t0, t1, 6):
        x = int(X(value))
        cv2.putText(img, f"{value:.0f}", (x - 8, h - margin_b + 15), cv2.FONT_HERSHEY_SIMPLEX,
                    0.4, (0, 0, 0), 1)
    cv2.putText(img, "t (s)", (w // 2, h - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
    cv2.putText(img, "F_z (N)", (margin_l + 5, margin_t + 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (0, 0, 0), 1)
    y_d = int(Y(f_d))
    for x in range(margin_l, w - margin_r, 12):
        cv2.line(img, (x, y_d), (min(x + 6, w - margin_r), y_d), (0, 0, 220), 1)
    for series, color in ((raw, (170, 170, 170)), (f, (200, 80, 0))):
        if series is None:
            continue
        series = np.asarray(series, float)
        ok = np.isfinite(series)
        pts = np.column_stack([X(t[ok]), Y(series[ok])]).reshape(-1, 1, 2)
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, color, 1, cv2.LINE_AA)
    cv2.imwrite(str(path), img)
    return path


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run ironing``: the perceive → plan → iron loop, its replay and pictures."""
    if options.episodes != 1:
        raise ValueError(f"--episodes {options.episodes}: ironing runs one episode")
    if options.garments not in (None, 1):
        raise ValueError(f"--garments {options.garments}: ironing irons one garment")
    check_ironing_scenario(scenario)
    meshcat = make_meshcat(camera_W=(1.3, -1.0, 1.9), target_W=(0.48, 0.0, 0.9))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    metrics = run_ironing(scenario, IroningTaskParams(), out.out_dir, meshcat=meshcat,
                          live=options.meshcat, progress=options.progress, label=options.task,
                          hardware=options.hardware)
    out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    return metrics

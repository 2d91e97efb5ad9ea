"""The contour-tracing task diagram (Osawa, Kanou & Yamada 2014): two arms, the finger
camera, corners, regrasps and the developed shape.

``laundry run contour-tracing --shape triangle|rectangle|circle --varsigma 50|200``

Wiring: the station (two arms with their joint drivers, the tracing hand with its finger
camera frame, the hanging hand) ← ``DualArmContourTracer`` (systems.contour.dual_arm): its
joint commands (full-pose IK of the finger camera) drive the tracing arm, its hanging-hand
commands the hanging arm; it reads both arms' ``state_estimated`` and the finger image.

**Simplification — the cloth.** The station's XPBD cloth hangs from the one particle a
corner pinch catches, drapes and turns about it (a 230 × 215 mm piece settles 17 mm RMS out
of any plane, 7 cm wide), so no flat edge exists to trace. The diagram therefore holds the
paper's cut piece as a *flat, limp-free panel* in the hanging hand's pad plane
(``HangingFlatCloth``): the world stand-in follows the hanging hand's pinch frame, re-hangs
from the hand-over point at each regrasp (corner at the hand, centroid below), and renders
the back-lit finger image (``systems.contour.finger_view``) from the tracing arm's actual
finger-camera pose. The tracer sees only that image and the arm states. Not modelled: the
hand-over motions of Fig. 4 themselves (the hanging arm does not travel to the corner),
contact between the two hands (filtered: they overlap near the held corner), cloth
deformation and slip, the wrist F/T sensor (none in this station). The scenario's cameras
are not rendered (the finger image comes from the stand-in; nothing else needs pictures).

**Hardware mode** (``--hardware``): the station is the robot's LCM interface and the tracer
reads the finger camera's ``rgb_image`` — the stand-in exists only in simulation. Against
``laundry hardware-sim`` the finger camera sees the station's own XPBD cloth (if the
scenario hangs one), which the tracer does not follow well yet (issue #7).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, LeafSystem, State
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.sensors import ImageRgba8U
from tqdm import tqdm

from diagrams.hardware_mode import HardwareMode, add_task_station, start_task
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, RunTiming, make_simulator, wait_for_meshcat_viewer
from diagrams.task_run import RunOptions
from stations.planning_model import make_planning_model
from stations.scenario import Scenario
from stations.station import station_plant
from systems.contour.acquisition import ShapeAcquisition, osawa_outline, shape_report
from systems.contour.dual_arm import DualArmContourTracer, TaskParams, default_acquisition
from systems.contour.finger_view import PinholeIntrinsics, gray_to_rgba, render_flat_cloth
from systems.contour.form import DiscrepancyParams, shape_discrepancy
from systems.contour.kinematic_trace import AXIS_MARGIN_PX, station_camera
from systems.contour.local_image import LocalImageParams
from systems.contour.tracing_law import TracingParams

SHAPES = ("triangle", "rectangle", "circle")
VARSIGMAS = (50, 200)
TRACING_FORCE_LIMIT_N = 5.0  # "lightly pinching" (§2)
HANGING_FORCE_LIMIT_N = 40.0
HOLD_INSET_M = 0.0  # the panel is held at its corner (the pinch point is the corner)
FINGER_CAMERA = "finger_camera"


class HangingFlatCloth(LeafSystem):
    """World stand-in: a flat cloth piece held in the hanging hand's pinch frame G (its
    x–z plane), and its back-lit image in the finger camera (module docstring).

    .. pydrake_system::

        name: HangingFlatCloth
        input_ports:
        - plant_state
        - regrasp_count
        - regrasp_point_W
        output_ports:
        - finger_image
        - X_WP

    The piece's plane frame P: x_P = x_G, y_P = −z_G (down), z_P = y_G. The imaged cloth is
    kept inside the finger gap (``gap_depth_m`` from the camera: the panel at 55 mm, the
    moving finger g_w in front of it), as the pads would keep it. Simulation-only (it reads
    the plant state); the tracer never sees anything but ``finger_image``.
    """

    def __init__(self, plant: MultibodyPlant, outline_D: np.ndarray,
                 intrinsics: PinholeIntrinsics, *, noise_gray: float = 4.0, seed: int = 0,
                 camera_frame: tuple[str, str] = ("tracing_gripper", "finger_camera"),
                 hold_frame: tuple[str, str] = ("hanging_gripper", "pinch"),
                 meshcat: Meshcat | None = None,
                 gap_depth_m: tuple[float, float] = (0.053, 0.055)) -> None:
        super().__init__()
        self._gap = (float(gap_depth_m[0]), float(gap_depth_m[1]))  # panel 55 mm, g_w 2 mm
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._cam = plant.GetFrameByName(camera_frame[1],
                                         plant.GetModelInstanceByName(camera_frame[0]))
        self._hold = plant.GetFrameByName(hold_frame[1],
                                          plant.GetModelInstanceByName(hold_frame[0]))
        d = np.asarray(outline_D, float)
        self._outline = np.stack([d[:, 0], -d[:, 1]], axis=1)  # D (y up) → P (y down)
        self._k, self._noise, self._seed = intrinsics, float(noise_gray), int(seed)
        self._meshcat = meshcat
        nx = plant.num_multibody_states()
        self._x = self.DeclareVectorInputPort("plant_state", nx)
        self._count = self.DeclareVectorInputPort("regrasp_count", 1)
        self._point = self.DeclareVectorInputPort("regrasp_point_W", 3)
        # [regrasps seen, X_GP (16)]: the piece's pose in the hanging hand's pinch frame.
        initial = self.hang_from(self._outline[0])
        self._s = self.DeclareAbstractState(AbstractValue.Make((0, initial)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(0.02, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "finger_image", lambda: AbstractValue.Make(ImageRgba8U(intrinsics.width_px,
                                                                   intrinsics.height_px)),
            self._render, prerequisites_of_calc={self._x.ticket(),
                                                 self.abstract_state_ticket(self._s)})
        self.DeclareAbstractOutputPort(
            "X_WP", lambda: AbstractValue.Make(RigidTransform()), self._calc_X_WP,
            prerequisites_of_calc={self._x.ticket(), self.abstract_state_ticket(self._s)})
        if meshcat is not None:
            self._draw_mesh()
            self.DeclarePeriodicPublishEvent(1.0 / 30.0, 0.0, self._publish)

    @property
    def outline_P(self) -> np.ndarray:
        return self._outline

    def hang_from(self, point_P: np.ndarray) -> np.ndarray:
        """X_GP (4 × 4) of the piece hanging from ``point_P`` (a point of its outline, in P)
        with its centroid straight below it (−z_G)."""
        c = self._outline.mean(axis=0) if len(self._outline) > 8 else _centroid(self._outline)
        down = c - point_P
        a = np.arctan2(down[1], down[0])  # the piece's direction of "down" in P
        turn = np.pi / 2 - a  # rotate P about z_P so that it points along +y_P (down)
        R = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
        # In G: x_P = x_G, y_P = −z_G, z_P = y_G (the panel frame at the pinch), then the turn.
        R_GP0 = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
        R2 = np.eye(3)
        R2[:2, :2] = R
        X = np.eye(4)
        X[:3, :3] = R_GP0 @ R2
        X[:3, 3] = -(X[:3, :3] @ np.array([*point_P, 0.0]))
        return X

    def _poses(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        self._plant.SetPositionsAndVelocities(self._ctx, self._x.Eval(context))
        X_WC = self._cam.CalcPoseInWorld(self._ctx).GetAsMatrix4()
        X_WG = self._hold.CalcPoseInWorld(self._ctx).GetAsMatrix4()
        X_GP = context.get_abstract_state(self._s).get_value()[1]
        return X_WC, X_WG @ X_GP

    def _update(self, context: Context, state: State) -> None:
        seen, _ = context.get_abstract_state(self._s).get_value()
        count = round(float(self._count.Eval(context)[0]))
        if count <= seen:
            return
        _, X_WP = self._poses(context)
        p_W = np.asarray(self._point.Eval(context), float)
        p_P = np.linalg.solve(X_WP, np.append(p_W, 1.0))[:2]
        dense = _densify(self._outline, 1e-3)
        nearest = dense[int(np.argmin(np.hypot(*(dense - p_P).T)))]
        state.get_mutable_abstract_state(self._s).set_value((count, self.hang_from(nearest)))

    def _render(self, context: Context, output: AbstractValue) -> None:
        X_WC, X_WP = self._poses(context)
        X_CP = np.linalg.solve(X_WC, X_WP)
        # The fingers confine the pinched cloth to the finger gap (g_w > c_th, eq. 3): where
        # the hand's position error would put the cloth plane outside the gap, the pads push
        # it back in, so the imaged cloth lies between the panel and the moving finger.
        n = X_CP[:3, 2]
        depth = float(n @ X_CP[:3, 3]) / max(abs(float(n[2])), 1e-9)
        clamped = float(np.clip(depth, self._gap[0], self._gap[1]))
        X_CP[:3, 3] += (clamped - depth) * np.array([0.0, 0.0, 1.0])
        rng = np.random.default_rng([self._seed, round(1e3 * context.get_time())])
        gray = render_flat_cloth(self._outline, X_CP, self._k, rng, self._noise)
        image = ImageRgba8U(self._k.width_px, self._k.height_px)
        image.mutable_data[:] = gray_to_rgba(gray)
        output.set_value(image)

    def _calc_X_WP(self, context: Context, output: AbstractValue) -> None:
        output.set_value(RigidTransform(self._poses(context)[1]))

    def _draw_mesh(self) -> None:
        p = self._outline
        c = p.mean(axis=0)
        verts = np.vstack([np.append(c, 0.0)] + [np.append(v, 0.0) for v in p])
        n = len(p)
        faces = np.array([[0, 1 + i, 1 + (i + 1) % n] for i in range(n)])
        self._meshcat.SetTriangleMesh("contour_cloth", verts.T, faces.T,
                                      Rgba(0.30, 0.80, 0.35, 1.0))

    def _publish(self, context: Context) -> None:
        _, X_WP = self._poses(context)
        self._meshcat.SetTransform("contour_cloth", RigidTransform(X_WP), context.get_time())


def _centroid(p: np.ndarray) -> np.ndarray:
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    a = cr.sum() / 2
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6 * a)


def _densify(p: np.ndarray, step_m: float) -> np.ndarray:
    out = []
    for a, b in zip(p, np.roll(p, -1, axis=0), strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        out.append(a + np.outer(np.arange(n) / n, b - a))
    return np.concatenate(out)


def _check_options(options: RunOptions) -> tuple[str, int]:
    shape = options.choice("shape", "rectangle", SHAPES)
    varsigma = options.int_choice("varsigma", 200, VARSIGMAS)  # the paper's ς values
    if options.episodes != 1:
        raise ValueError(f"--episodes {options.episodes}: contour-tracing runs one episode")
    if options.garments is not None:
        raise ValueError("--garments: contour-tracing traces the one --shape piece")
    return shape, varsigma


def tracing_scenario(scenario: Scenario) -> Scenario:
    """The scenario as the diagram simulates it: no XPBD garments and no rendered cameras
    (the flat stand-in cloth provides the finger image; module docstring)."""
    from copy import deepcopy

    s = deepcopy(scenario)
    s.garments = []
    s.cameras = {}
    s.depth_noise = {}
    return s


def hardware_scenario(scenario: Scenario) -> Scenario:
    """The scenario as a hardware run reads it: the robot's finger camera is the only camera
    the tracer needs (no stand-in cloth, no other pictures)."""
    from copy import deepcopy

    if FINGER_CAMERA not in scenario.cameras:
        raise ValueError(f"contour-tracing --hardware needs the camera '{FINGER_CAMERA}' in "
                         "the scenario (the tracer reads its rgb_image)")
    s = deepcopy(scenario)
    s.cameras = {FINGER_CAMERA: s.cameras[FINGER_CAMERA]}
    s.depth_noise = {k: v for k, v in s.depth_noise.items() if k == FINGER_CAMERA}
    return s


def build_contour_tracing(scenario: Scenario, shape: str, varsigma_px: int,
                          meshcat: Meshcat | None = None, task: TaskParams | None = None,
                          outline_D: np.ndarray | None = None,
                          hardware: HardwareMode | None = None
                          ) -> tuple[Diagram, Diagram, DualArmContourTracer,
                                     HangingFlatCloth | None]:
    """The task diagram: station + tracer + world stand-in (module docstring). With
    ``hardware`` the station is the robot's LCM interface and the tracer reads the finger
    camera's ``rgb_image`` instead of the stand-in (which is then None)."""
    builder = DiagramBuilder()
    station = add_task_station(builder, tracing_scenario(scenario) if hardware is None
                               else hardware_scenario(scenario), meshcat, hardware)
    model = make_planning_model(scenario)
    plant = model.plant()
    tracing = TracingParams()
    geometry, intrinsics = station_camera(tracing.grip_width_m)
    local = LocalImageParams(camera=geometry, axis_margin_px=AXIS_MARGIN_PX)
    tracer = builder.AddNamedSystem("contour_tracer", DualArmContourTracer(
        plant, local=local, tracing=tracing, acquisition=default_acquisition(varsigma_px),
        task=task, intrinsics=intrinsics))
    tracer.planning_model = model  # keeps the plant's owner alive with the system
    world = None
    if hardware is None:
        outline = osawa_outline(shape) if outline_D is None else outline_D
        world = builder.AddNamedSystem("flat_cloth", HangingFlatCloth(
            station_plant(station), outline, intrinsics, seed=scenario.random_seed,
            meshcat=meshcat))
        builder.Connect(station.GetOutputPort("plant_state"),
                        world.GetInputPort("plant_state"))
        builder.Connect(tracer.GetOutputPort("regrasp_count"),
                        world.GetInputPort("regrasp_count"))
        builder.Connect(tracer.GetOutputPort("regrasp_point_W"),
                        world.GetInputPort("regrasp_point_W"))
        builder.Connect(world.GetOutputPort("finger_image"),
                        tracer.GetInputPort("finger_image"))
    else:
        builder.Connect(station.GetOutputPort(f"{FINGER_CAMERA}.rgb_image"),
                        tracer.GetInputPort("finger_image"))
    for arm in ("tracing_arm", "hanging_arm"):
        builder.Connect(station.GetOutputPort(f"{arm}.state_estimated"),
                        tracer.GetInputPort(f"{arm}.state"))
        builder.Connect(tracer.GetOutputPort(f"{arm}.position"),
                        station.GetInputPort(f"{arm}.position"))
    for g, force in (("tracing_gripper", TRACING_FORCE_LIMIT_N),
                     ("hanging_gripper", HANGING_FORCE_LIMIT_N)):
        builder.Connect(tracer.GetOutputPort(f"{g}.position"),
                        station.GetInputPort(f"{g}.position"))
        src = builder.AddNamedSystem(f"{g}_force", ConstantVectorSource([force]))
        builder.Connect(src.get_output_port(), station.GetInputPort(f"{g}.force_limit"))
    rotator = builder.AddNamedSystem("rotator_hold", ConstantVectorSource([0.0]))
    builder.Connect(rotator.get_output_port(), station.GetInputPort("hanging_rotator.position"))
    diagram = builder.Build()
    diagram.set_name("contour_tracing")
    return diagram, station, tracer, world


def filter_hand_contacts(diagram: Diagram, station: Diagram, context: Context) -> None:
    """No contact between the two arms and their hands (the hands overlap at the held
    corner; module docstring), in this context's scene graph only."""
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

    plant = station_plant(station)
    scene_graph = station.GetSubsystemByName("scene_graph")
    sg_context = scene_graph.GetMyMutableContextFromRoot(context)
    sets = []
    for names in (("tracing_arm", "tracing_gripper"),
                  ("hanging_arm", "hanging_gripper", "hanging_rotator")):
        ids = []
        for name in names:
            instance = plant.GetModelInstanceByName(name)
            for b in plant.GetBodyIndices(instance):
                ids.append(plant.GetBodyFrameIdOrThrow(b))
        sets.append(GeometrySet(ids))
    scene_graph.collision_filter_manager(sg_context).Apply(
        CollisionFilterDeclaration().ExcludeBetween(sets[0], sets[1]))


def run_contour_tracing(scenario: Scenario, shape: str, varsigma_px: int, *,
                        meshcat: Meshcat | None = None, progress: bool = False,
                        live: bool = False, task: TaskParams | None = None,
                        outline_D: np.ndarray | None = None, duration_s: float | None = None,
                        hardware: HardwareMode | None = None):
    """Builds and simulates until the tracer is done or stopped (or ``duration_s``, default
    the scenario's ``simulation_duration`` as an upper bound). Returns (timing, status,
    diagram, station, tracer, world, context); ``world`` is None with ``hardware``."""
    diagram, station, tracer, world = build_contour_tracing(scenario, shape, varsigma_px,
                                                            meshcat, task, outline_D, hardware)
    simulator = make_simulator(diagram, scenario)
    if live:
        simulator.set_target_realtime_rate(1.0)
    context = simulator.get_mutable_context()
    if hardware is None:
        filter_hand_contacts(diagram, station, context)
    tracer_context = tracer.GetMyContextFromRoot(context)
    limit = scenario.simulation_duration if duration_s is None else duration_s
    if not np.isfinite(limit):
        raise ValueError("simulation_duration must be finite for a run")
    chunk = 2.0 * tracer.task_params.present_s
    start = time.perf_counter()
    clock = start_task(simulator, station, hardware)
    bar = tqdm(total=round(limit, 2), desc="contour-tracing", unit="sim s", leave=False,
               disable=not (progress and sys.stderr.isatty()))
    while context.get_time() < limit - 1e-9:
        step = min(chunk, limit - context.get_time())
        clock.advance_to(context.get_time() + step)
        bar.update(step)
        if tracer.GetOutputPort("status").Eval(tracer_context).mode in ("done", "stopped"):
            break
    bar.close()
    status = tracer.GetOutputPort("status").Eval(tracer_context)
    timing = RunTiming(context.get_time(), time.perf_counter() - start)
    return timing, status, diagram, station, tracer, world, context


# -- pictures -------------------------------------------------------------------------------
def _canvas_transform(polys: list[np.ndarray], size_px: int = 800, margin_px: int = 40):
    allp = np.concatenate(polys)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    scale = (size_px - 2 * margin_px) / max(float((hi - lo).max()), 1e-6)

    def to_px(p: np.ndarray) -> np.ndarray:
        q = (np.asarray(p) - lo) * scale + margin_px
        return np.stack([q[:, 0], size_px - q[:, 1]], axis=1).round().astype(np.int32)

    return to_px


def draw_trace_png(acq: ShapeAcquisition, points_m: np.ndarray, path: Path) -> Path:
    """The traced contour (chain codes joined across images, frame D) with its nodes."""
    pts = np.asarray(points_m, float)
    to_px = _canvas_transform([pts])
    img = np.full((800, 800, 3), 255, np.uint8)
    cv2.polylines(img, [to_px(pts).reshape(-1, 1, 2)], False, (60, 60, 60), 1, cv2.LINE_AA)
    cv2.circle(img, tuple(int(v) for v in to_px(pts[:1])[0]), 6, (0, 160, 0), 2)
    if acq.ok:
        for i in acq.node_indices:
            cv2.circle(img, tuple(int(v) for v in to_px(acq.loop[i:i + 1])[0]), 6,
                       (0, 0, 220), 2)
    cv2.putText(img, "traced contour (green: start P_k^1, red: nodes)", (10, 24),
                cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), img)
    return path


def _overlay(actual: np.ndarray, developed: np.ndarray) -> np.ndarray:
    """The developed outline placed on the actual one as E_H's best overlay does."""
    d = shape_discrepancy(actual, developed, DiscrepancyParams(allow_reflection=True))
    from systems.contour.form import _centroid as centroid

    dev = developed - centroid(developed)
    if d.reflected:
        dev = dev * [1.0, -1.0]
    c, s = np.cos(d.rotation_rad), np.sin(d.rotation_rad)
    return dev @ np.array([[c, s], [-s, c]]) + centroid(actual)


def draw_shape_png(acq: ShapeAcquisition, shape: str, path: Path) -> Path:
    """Developed shape before (orange) and after (blue) correction over the actual shape
    (grey, filled), like the paper's Figs. 12–17."""
    actual = osawa_outline(shape)
    before = _overlay(actual, acq.outline_raw())
    after = _overlay(actual, acq.outline_corrected())
    to_px = _canvas_transform([actual, before, after])
    img = np.full((800, 800, 3), 255, np.uint8)
    cv2.fillPoly(img, [to_px(actual).reshape(-1, 1, 2)], (215, 215, 215))
    cv2.polylines(img, [to_px(before).reshape(-1, 1, 2)], True, (0, 140, 255), 2, cv2.LINE_AA)
    cv2.polylines(img, [to_px(after).reshape(-1, 1, 2)], True, (200, 80, 0), 2, cv2.LINE_AA)
    for text, colour, y in (("actual shape", (120, 120, 120), 24),
                            ("developed, before correction", (0, 140, 255), 48),
                            ("converged (eqs. 7-9)", (200, 80, 0), 72)):
        cv2.putText(img, text, (10, y), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2, cv2.LINE_AA)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), img)
    return path


def metrics_of(status, shape: str, varsigma_px: int) -> dict:
    """The contour-tracing metrics (ARCHITECTURE §10) of a finished run."""
    times = np.asarray(status.local_times_s, float)
    out = {
        "shape": shape,
        "varsigma_px": int(varsigma_px),
        "status": status.mode,
        "reason": status.reason,
        "images": int(status.trace.images),
        "regrasps": len(status.events),
        "regrasp_angles_deg": [round(e.theta_deg, 3) for e in status.events],
        "lifts": int(status.lifts),
        "local_image_time_s": round(float(times.mean()), 6) if times.size else None,
        "local_image_time_max_s": round(float(times.max()), 6) if times.size else None,
    }
    acq = status.acquisition
    if acq is not None and acq.ok:
        out.update(shape_report(acq, shape).as_metrics())
        out["trace_return_residual_m"] = round(acq.loop_residual_m, 6)
        out["closed_after_correction"] = bool(acq.corrected.converged)
    else:
        why = acq.reason if acq is not None else status.reason
        out.update({"side_lengths_m": [], "true_side_lengths_m": [], "corner_angles_deg": [],
                    "gap_before_m": None, "gap_after_m": None, "E_H_before": None,
                    "E_H_after": None, "corners_detected": 0, "shape_reason": why})
    return out


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run contour-tracing``: the trace, its pictures, replay and metrics."""
    shape, varsigma = _check_options(options)
    meshcat = make_meshcat(camera_W=(1.4, 0.9, 1.4), target_W=(0.3, -0.05, 0.75))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    start_recording(meshcat, live=options.meshcat)
    build_start = time.perf_counter()
    timing, status, *_ = run_contour_tracing(scenario, shape, varsigma, meshcat=meshcat,
                                             progress=options.progress, live=options.meshcat,
                                             hardware=options.hardware)
    out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    metrics = {**timing.as_metrics(),
               "build_and_run_wall_s": round(time.perf_counter() - build_start, 3),
               "hardware": options.hardware is not None,
               **metrics_of(status, shape, varsigma)}
    acq = status.acquisition
    pts = status.trace.points_m(_local_of(status))
    if len(pts) > 1:
        out.files.append(draw_trace_png(acq if acq is not None else
                                        ShapeAcquisition.failed(status.reason), pts,
                                        out.out_dir / "traced_contour.png"))
    if acq is not None and acq.ok:
        out.files.append(draw_shape_png(acq, shape, out.out_dir / "developed_shape.png"))
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    return metrics


def _local_of(status) -> LocalImageParams:
    geometry, _ = station_camera(TracingParams().grip_width_m)
    return LocalImageParams(camera=geometry, axis_margin_px=AXIS_MARGIN_PX)


__all__ = ["HangingFlatCloth", "build_contour_tracing", "draw_shape_png", "draw_trace_png",
           "filter_hand_contacts", "metrics_of", "run_contour_tracing", "run_task",
           "tracing_scenario"]

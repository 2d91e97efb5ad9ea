"""The bin-picking task diagram: select a grasp in the basket, pick it, lift it, hold it.

``station (bin_camera) → GraspSelector(method) → PickSequencer → station (arm, gripper)``.
Each episode drops 1–5 garments (drawn from ``GARMENT_POOL`` with the episode's seed, or
``--garments G``) into the basket with the cloth generator; the Pico Flexx-like camera
(224 × 171) above the basket renders them; the selector ranks grasps; the sequencer moves the
gripper over the best reachable one, descends vertically from 10 cm above it, closes, lifts
30 cm and holds for 2 s.

**Success** (scored from the simulation's ground truth, never seen by the algorithms): at the
end of the hold the gripper still pinches a garment, and the pinched cloth has risen at least
``LIFTED_FRACTION`` of the 30 cm lift from where it lay (it did not slip during the lift or
the hold). A garment longer than the lift still touches the pile below the gripper; how far
its lowest point rose is recorded as ``clear_m``.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder
from tqdm import tqdm

from diagrams.arm_commands import connect_arm_commander
from diagrams.camera_pictures import depth_to_colormap, label_to_colors
from diagrams.hardware_mode import (
    HardwareMode,
    add_task_station,
    has_ground_truth,
    start_task,
)
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, make_simulator, wait_for_meshcat_viewer
from diagrams.task_run import RunOptions
from stations.cameras import camera_info, camera_pose_in_world
from stations.planning_model import make_planning_model
from stations.scenario import GarmentConfig, Scenario
from systems.camera import CameraIntrinsics
from systems.grasp import GraspSelector
from systems.grasp.types import METHODS, GraspResult
from systems.inspection.projection import bounding_box_px
from systems.planning.pick_plan import PickParams
from systems.planning.pick_sequencer import PickSequencer, PickStatus

CAMERA = "bin_camera"
GARMENT_POOL = ("towel", "hand_towel", "t_shirt", "polo", "skirt")
MAX_GARMENTS = 5
LIFTED_FRACTION = 0.8
GRIP_FORCE_LIMIT_N = 40.0
PERCEIVE_AT_S = 0.3
FINGER_CLEARANCE_M = 0.005  # the TCP's fingertips stay this far above the basket floor


@dataclass(frozen=True)
class PickOutcome:
    """The scored result of one pick episode."""

    method: str
    seed: int
    garments: tuple[str, ...]
    attempted: bool
    # Scored against the cloth's ground truth; None in hardware mode.
    success: bool | None
    garments_held: int | None
    lift_m: float | None  # median rise of the pinched particles since the start (m)
    clear_m: float | None  # rise of the lowest particle of the held garments (m)
    selection_time_s: float
    num_candidates: int
    reason: str
    sim_time_s: float
    wall_time_s: float

    def as_metrics(self) -> dict:
        return {
            "method": self.method, "seed": self.seed, "garments": list(self.garments),
            "attempted": self.attempted, "success": self.success,
            "garments_held": self.garments_held, "lift_m": _rounded(self.lift_m, 4),
            "clear_m": _rounded(self.clear_m, 4),
            "selection_time_s": round(self.selection_time_s, 4),
            "num_candidates": self.num_candidates, "reason": self.reason,
            "sim_time_s": round(self.sim_time_s, 4), "wall_time_s": round(self.wall_time_s, 3),
        }


def _rounded(value: float | None, digits: int) -> float | None:
    return None if value is None else round(value, digits)


def episode_garments(seed: int, count: int | None = None, max_count: int = MAX_GARMENTS
                     ) -> list[GarmentConfig]:
    """The garments of an episode: ``count`` (default 1 to ``max_count``, drawn) kinds drawn
    from the pool with ``seed``, dropped into the basket."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, max_count + 1)) if count is None else count
    if not 1 <= n <= max_count:
        raise ValueError(f"--garments {n}: the basket takes 1 to {max_count} garments")
    return [GarmentConfig(kind=str(k), placement="basket")
            for k in rng.choice(GARMENT_POOL, size=n, replace=True)]


def basket_pick_params(scenario: Scenario) -> PickParams:
    """The pick motion clear of the basket: move over at 10 cm above its rim, never put the
    fingertips lower than the basket floor plus a clearance."""
    model = make_planning_model(scenario)
    plant = model.plant()
    context = plant.CreateDefaultContext()
    basket = plant.GetModelInstanceByName("basket")
    rim = plant.GetFrameByName("rim_inner_max", basket).CalcPoseInWorld(context).translation()
    floor = plant.GetFrameByName("inner_floor_center", basket).CalcPoseInWorld(context)
    params = PickParams()
    return replace(params, clearance_z_m=float(rim[2]) + 0.10,
                   min_tcp_z_m=float(floor.translation()[2]) + FINGER_CLEARANCE_M
                   + params.tcp_above_fingertips_m)


def basket_image_roi(plant, scenario: Scenario, camera: str) -> tuple[int, int, int, int]:
    """MGAC's basket region (washer paper §2.1) in ``camera``'s image: the rectangle
    ``(row0, row1, col0, col1)`` around the basket's rim opening (``rim_inner_min`` …
    ``rim_inner_max``) projected with the camera's mounting, in the planning ``plant``'s
    default context. The camera sees the inside of the basket through that opening, so the
    rectangle holds every pixel on it.

    Raises:
        ValueError: no camera of that name, or the rim is not in the camera's view.
    """
    if camera not in scenario.cameras:
        raise ValueError(f"no camera named '{camera}' in the scenario")
    context = plant.CreateDefaultContext()
    basket = plant.GetModelInstanceByName("basket")
    X_WL = plant.GetFrameByName("rim_inner_min", basket).CalcPoseInWorld(context)
    hi_L = X_WL.inverse() @ plant.GetFrameByName("rim_inner_max", basket).CalcPoseInWorld(
        context).translation()
    corners_W = np.array([X_WL @ np.array([x, y, 0.0]) for x in (0.0, hi_L[0])
                          for y in (0.0, hi_L[1])])
    config = scenario.cameras[camera]
    roi = bounding_box_px(CameraIntrinsics.from_camera_info(camera_info(config)),
                          camera_pose_in_world(plant, context, config), corners_W)
    if roi is None:
        raise ValueError(f"the basket's rim is not in the view of camera '{camera}'")
    return roi


def build_bin_picking(scenario: Scenario, method: str, meshcat: Meshcat | None = None,
                      hardware: HardwareMode | None = None
                      ) -> tuple[Diagram, Diagram, GraspSelector, PickSequencer]:
    """The task diagram (station — simulated, or with ``hardware`` its LCM interface —,
    selector, sequencer), and those three systems."""
    if method not in METHODS:
        raise ValueError(f"--method {method!r}: must be one of {', '.join(METHODS)}")
    if CAMERA not in scenario.cameras:
        raise ValueError(f"bin-picking needs a camera named '{CAMERA}' in the scenario")
    selector = GraspSelector(camera_info(scenario.cameras[CAMERA]), method)
    return build_pick_diagram(scenario, selector, CAMERA, basket_pick_params(scenario),
                              "bin_picking", meshcat, hardware)


def build_pick_diagram(scenario: Scenario, selector: GraspSelector, camera: str,
                       params: PickParams, name: str, meshcat: Meshcat | None = None,
                       hardware: HardwareMode | None = None
                       ) -> tuple[Diagram, Diagram, GraspSelector, PickSequencer]:
    """``station (camera) → selector → PickSequencer(params) → station (arm, gripper)``,
    the arm named ``arm`` with its TCP ``gripper::grasp_center``; returns the diagram
    (named ``name``), the station, the selector and the sequencer."""
    builder = DiagramBuilder()
    station = add_task_station(builder, scenario, meshcat, hardware)
    builder.AddNamedSystem("grasp_selector", selector)
    for port in ("rgb_image", "depth_image"):
        builder.Connect(station.GetOutputPort(f"{camera}.{port}"), selector.GetInputPort(port))
    builder.Connect(station.GetOutputPort(f"{camera}.body_pose_in_world"),
                    selector.GetInputPort("X_WC"))
    planning = make_planning_model(scenario)
    plant = planning.plant()
    sequencer = builder.AddNamedSystem("pick_sequencer", PickSequencer(
        plant, "arm", "grasp_center", "gripper", params, perceive_at_s=PERCEIVE_AT_S))
    sequencer.planning_model = planning  # keeps the plant's owner alive with the system
    builder.Connect(selector.GetOutputPort("grasp_candidates"),
                    sequencer.GetInputPort("grasp_candidates"))
    connect_arm_commander(builder, station, sequencer, GRIP_FORCE_LIMIT_N)
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram, station, selector, sequencer


def episode_duration_s(params: PickParams) -> float:
    """A generous bound on the episode's simulated time; the run stops when the pick is done."""
    return PERCEIVE_AT_S + 12.0 + params.hold_s


def run_episode(scenario: Scenario, method: str, *, meshcat: Meshcat | None = None,
                out_dir: Path | None = None, hardware: HardwareMode | None = None
                ) -> PickOutcome:
    """Builds and simulates one pick, scores it (in simulation), and (with ``out_dir``)
    writes its pictures."""
    wall_start = time.perf_counter()
    built = build_bin_picking(scenario, method, meshcat, hardware)
    return simulate_pick(built, scenario, method, wall_start, out_dir=out_dir,
                         hardware=hardware).outcome


@dataclass(frozen=True, eq=False)
class SimulatedPick:
    """A simulated pick: its scored ``outcome``, the sequencer's final ``status``, the cloth
    at the start (``positions0``, None on hardware) and its ground truth at the end
    (``truth``, None on hardware)."""

    outcome: PickOutcome
    status: PickStatus
    positions0: np.ndarray | None
    truth: object | None


def simulate_pick(built: tuple[Diagram, Diagram, GraspSelector, PickSequencer],
                  scenario: Scenario, method: str, wall_start: float, *,
                  out_dir: Path | None = None, hardware: HardwareMode | None = None,
                  camera: str = CAMERA, picture_scale: int = 3) -> SimulatedPick:
    """Simulates the pick diagram ``built`` (of :func:`build_pick_diagram`) until the pick
    is done, writes the selection pictures of ``camera`` (with ``out_dir``) and scores the
    pick from the cloth's ground truth (module docstring; not on hardware)."""
    diagram, station, selector, sequencer = built
    simulator = make_simulator(diagram, scenario)
    context = simulator.get_mutable_context()
    station_context = station.GetMyContextFromRoot(context)
    seq_context = sequencer.GetMyContextFromRoot(context)
    clock = start_task(simulator, station, hardware)
    scored = has_ground_truth(station)
    positions0 = None
    if scored:
        positions0 = station.GetOutputPort("cloth.positions").Eval(station_context
                                                                   ).reshape(-1, 3)
    limit = episode_duration_s(sequencer.params)
    clock.advance_to(PERCEIVE_AT_S + 0.06)  # the selection has been made
    status: PickStatus = sequencer.GetOutputPort("status").Eval(seq_context)
    if out_dir is not None:
        write_selection_pictures(station, station_context, selector,
                                 selector.GetMyContextFromRoot(context), status, out_dir,
                                 camera, picture_scale)
    while status.mode != "done" and context.get_time() < limit:
        clock.advance_to(context.get_time() + 0.25)
        status = sequencer.GetOutputPort("status").Eval(seq_context)
    outcome = PickOutcome(
        method=method, seed=scenario.random_seed,
        garments=tuple(g.kind for g in scenario.garments for _ in range(g.count)),
        attempted=status.attempted, success=None, garments_held=None, lift_m=None,
        clear_m=None, selection_time_s=status.selection_time_s,
        num_candidates=status.num_candidates, reason=status.reason,
        sim_time_s=context.get_time(), wall_time_s=time.perf_counter() - wall_start,
    )
    if not scored:
        return SimulatedPick(outcome, status, None, None)
    truth = station.GetOutputPort("cloth.ground_truth").Eval(station_context)
    held_particles = truth.attached.get("gripper", np.zeros(0, dtype=int))
    held = np.unique(truth.garment_id[held_particles]) if len(held_particles) else []
    lift = clear = 0.0
    if len(held):
        lift = float(np.median(truth.positions[held_particles, 2]
                               - positions0[held_particles, 2]))
        mask = np.isin(truth.garment_id, held)
        clear = float(truth.positions[mask, 2].min() - positions0[mask, 2].min())
    lift_needed = LIFTED_FRACTION * sequencer.params.lift_height_m
    success = bool(status.attempted and len(held) > 0 and lift >= lift_needed)
    outcome = replace(outcome, success=success, garments_held=len(held), lift_m=lift,
                      clear_m=clear)
    return SimulatedPick(outcome, status, positions0, truth)


def write_selection_pictures(station: Diagram, station_context, selector: GraspSelector,
                             selector_context, status: PickStatus, out_dir: Path,
                             camera: str = CAMERA, scale: int = 3) -> list[Path]:
    """PNGs of what the selector saw and chose in ``camera``'s images (enlarged ``scale``
    times): colour with the ranked grasps (the chosen one thick), depth, labels, and the
    method's score map, mask and convexity map."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rgb = station.GetOutputPort(f"{camera}.rgb_image").Eval(station_context).data[..., :3]
    depth = station.GetOutputPort(f"{camera}.depth_image").Eval(station_context).data
    labels = station.GetOutputPort(f"{camera}.label_image").Eval(station_context).data
    result: GraspResult = selector.GetOutputPort("grasp_candidates").Eval(selector_context)
    pictures = {
        "grasps": draw_grasps(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), result, status.candidate_rank,
                              scale),
        "depth": depth_to_colormap(depth), "labels": label_to_colors(labels),
    }
    score = selector.GetOutputPort("entropy_map").Eval(selector_context).data[..., 0]
    pictures["score_map"] = _scalar_picture(score)
    for name in ("mask", "convexity_map"):
        pictures[name] = selector.GetOutputPort(name).Eval(selector_context).data[..., 0]
    written = []
    for name, picture in pictures.items():
        if name != "grasps":
            picture = cv2.resize(picture, None, fx=scale, fy=scale,
                                 interpolation=cv2.INTER_NEAREST)
        path = out_dir / f"{selector.method}_{name}.png"
        cv2.imwrite(str(path), picture)
        written.append(path)
    return written


def _scalar_picture(values: np.ndarray) -> np.ndarray:
    valid = np.isfinite(values)
    picture = np.zeros((*values.shape, 3), np.uint8)
    if valid.any():
        lo, hi = np.min(values[valid]), np.max(values[valid])
        gray = np.clip((np.nan_to_num(values, nan=lo) - lo) / max(hi - lo, 1e-9), 0, 1)
        picture = cv2.applyColorMap((255 * gray).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
        picture[~valid] = 0
    return picture


def draw_grasps(bgr: np.ndarray, result: GraspResult, chosen_rank: int, scale: int
                ) -> np.ndarray:
    """The ranked candidates on the colour image: a ring and rank number per grasp, a
    filled green dot on the one picked."""
    picture = cv2.resize(bgr, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
    for rank, c in enumerate(result.candidates):
        if c.pixel_rc is None:
            continue
        r, col = (int(v * scale + scale // 2) for v in c.pixel_rc)
        chosen = rank == chosen_rank
        color = (0, 255, 0) if chosen else (0, 200, 255)
        cv2.circle(picture, (col, r), 7 if chosen else 4, color, -1 if chosen else 2)
        cv2.putText(picture, str(rank), (col + 6, r - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    color, 1, cv2.LINE_AA)
        if chosen:
            cv2.putText(picture, f"{result.method}: grasp {rank}", (8, 20),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.6, color, 2, cv2.LINE_AA)
    if result.is_empty:
        cv2.putText(picture, f"{result.method}: {result.status}", (8, 20),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 255), 2, cv2.LINE_AA)
    return picture


def parse_methods(text: str | None) -> list[str]:
    methods = [m.strip() for m in (text or ",".join(METHODS)).split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise ValueError(f"--method {text!r}: methods are {', '.join(METHODS)}")
    return methods


def summarize(records: list[dict], methods: list[str]) -> dict:
    """``{NAME: {attempts, successes, success_rate, mean_selection_time_s, ...}}`` over
    episode records (`PickOutcome.as_metrics`)."""
    summary = {}
    for m in methods:
        mine = [r for r in records if r["method"] == m]
        successes = sum(r["success"] for r in mine)
        times = [r["selection_time_s"] for r in mine if np.isfinite(r["selection_time_s"])]
        summary[m] = {
            "attempts": len(mine),
            "successes": successes,
            "success_rate": round(successes / len(mine), 4) if mine else 0.0,
            "mean_selection_time_s": round(float(np.mean(times)), 4) if times else None,
            "single_garment_successes": sum(r["success"] and r["garments_held"] == 1
                                            for r in mine),
            "single_garment_rate": round(sum(r["success"] and r["garments_held"] == 1
                                             for r in mine) / len(mine), 4) if mine else 0.0,
            "no_grasp_found": sum(not r["attempted"] for r in mine),
            "multiple_garments_held": sum(r["garments_held"] > 1 for r in mine),
            "bins": len({r["seed"] for r in mine}),
        }
    return summary


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run bin-picking [--method M[,M...]] [--episodes K] [--garments G]``."""
    methods = parse_methods(options.option("method"))
    if options.hardware is not None:
        return run_on_hardware(scenario, options, out, methods)
    meshcat = make_meshcat(camera_W=(0.0, -1.2, 2.2), target_W=(0.7, 0.0, 0.9))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    outcomes: list[PickOutcome] = []
    total = options.episodes * len(methods)
    show = options.progress and sys.stderr.isatty()
    bar = tqdm(total=total, desc="bin-picking", unit="pick", disable=not show)
    for k in range(options.episodes):
        seed = options.seed + k
        episode = replace(scenario, random_seed=seed,
                          garments=episode_garments(seed, options.garments))
        for j, method in enumerate(methods):
            replay = k == 0 and j == 0  # replay.html shows the run's first pick
            if replay:
                start_recording(meshcat, live=options.meshcat)
            outcome = run_episode(episode, method, meshcat=meshcat if replay else None,
                                  out_dir=out.out_dir if k == 0 else None)
            if replay:
                out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
            outcomes.append(outcome)
            bar.update(1)
            bar.set_postfix({m: f"{s['successes']}/{s['attempts']}" for m, s in summarize(
                [o.as_metrics() for o in outcomes], methods).items()})
    bar.close()
    sim_time = sum(o.sim_time_s for o in outcomes)
    wall_time = sum(o.wall_time_s for o in outcomes)
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    return {
        "sim_time_s": round(sim_time, 4),
        "wall_time_s": round(wall_time, 3),
        "real_time_factor": round(sim_time / wall_time, 4) if wall_time > 0 else None,
        "episodes_run": options.episodes,
        "methods": summarize([o.as_metrics() for o in outcomes], methods),
        "episodes": [o.as_metrics() for o in outcomes],
    }


def run_on_hardware(scenario: Scenario, options: RunOptions, out: RunOutputs,
                    methods: list[str]) -> dict:
    """``laundry run bin-picking --hardware``: one pick from the basket as it is, with one
    method; what the selector and the sequencer did (no ground truth to score it by)."""
    options.one_episode_on_hardware()
    if len(methods) != 1:
        raise ValueError("--hardware: pick with one --method")
    meshcat = make_meshcat(camera_W=(0.0, -1.2, 2.2), target_W=(0.7, 0.0, 0.9))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    start_recording(meshcat, live=options.meshcat)
    outcome = run_episode(scenario, methods[0], meshcat=meshcat, out_dir=out.out_dir,
                          hardware=options.hardware)
    out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    return {"hardware": True, "real_time_factor": round(
        outcome.sim_time_s / outcome.wall_time_s, 4), **outcome.as_metrics()}

"""The unfolding task diagram (Estévez et al. §3): perceive a folded garment on the table,
pick the folded-over layer, place it mirrored about the fold edge, repeat until flat.

``laundry run unfolding --garment towel|tshirt|trousers|polo|skirt --folds 1|2``

``station (overhead Xtion) → UnfoldPlanner → UnfoldSequencer → station (arm, gripper)``.
The garment is laid flat on the table and folded ``--folds`` times over random lines by the
cloth generator; the sequencer perceives, picks and places, lets the cloth settle, and
repeats until the planner says "already unfolded" or ``MAX_ACTIONS`` actions were made.

**Scoring** (from the simulation's ground truth, never seen by the algorithms), for the
first perception, as the paper's per-stage success (Tables 1–2):

* ``segmentation``: the planner's garment mask and the garment's true top view overlap
  with IoU ≥ ``SEGMENTATION_IOU``;
* ``clustering``: at least ``CLUSTER_ON_FLAP`` of the highest region lies over cloth that
  was folded over (a particle with ``layers`` ≥ 1 under it);
* ``pick_place``: the pick point lies on the folded-over cloth and the place point lies
  within ``PLACE_TOLERANCE_M`` of where the cloth under the pick goes when the last fold is
  undone (the pick's mirror about the true fold edge). "On the folded-over cloth": the
  topmost mesh triangle over the pick point (:func:`top_triangle`, the cloth a gripper
  coming down meets first) was folded over (all its particles have ``layers`` ≥ 1). Not
  the particle nearest to the pick in the table plane: where a flap lies on the layer it
  was folded from, the particles of both layers are equally near.

``coverage`` (`systems.cloth.coverage`) is measured before the first action and after each
one (when the cloth has settled for the next perception, or at the end).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder

from diagrams.arm_commands import connect_arm_commander
from diagrams.camera_pictures import write_camera_pictures
from diagrams.hardware_mode import (
    HardwareMode,
    add_task_station,
    has_ground_truth,
    start_task,
)
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, make_simulator, wait_for_meshcat_viewer
from diagrams.task_run import RunOptions
from stations.cameras import camera_info
from stations.planning_model import make_planning_model
from stations.scenario import GarmentConfig, Scenario
from systems.cloth.coverage import coverage, fill_triangles, top_view_area_m2
from systems.planning.unfold_sequencer import UnfoldSequencer, UnfoldStatus, UnfoldStep
from systems.unfolding.depth_average import DepthAverager
from systems.unfolding.pictures import write_pictures
from systems.unfolding.planner import UnfoldPlan
from systems.unfolding.unfold_planner_system import UnfoldPlanner

CAMERA = "overhead_camera"
GARMENTS = {"towel": "towel", "tshirt": "t_shirt", "trousers": "trousers", "polo": "polo",
            "skirt": "skirt"}  # --garment name → cloth library garment
FOLDS = (1, 2)
MAX_ACTIONS = 3
GRIP_FORCE_LIMIT_N = 40.0
PERCEIVE_AT_S = 0.5
DEPTH_FRAMES = 10  # frames averaged per perception (systems.unfolding.depth_average)
SETTLE_S = 1.5
POLL_S = 0.25
SEGMENTATION_IOU = 0.8
CLUSTER_ON_FLAP = 0.7
PLACE_TOLERANCE_M = 0.05


def table_top_z(scenario: Scenario) -> float:
    model = make_planning_model(scenario)
    plant = model.plant()
    top = plant.GetFrameByName("top_center", plant.GetModelInstanceByName("table"))
    return float(top.CalcPoseInWorld(plant.CreateDefaultContext()).translation()[2])


def first_perception_s(scenario: Scenario) -> float:
    """When the first perception plans: ``PERCEIVE_AT_S`` after the start, and not before
    the averager holds ``DEPTH_FRAMES`` frames."""
    return max(PERCEIVE_AT_S, DEPTH_FRAMES / scenario.cameras[CAMERA].fps)


def build_unfolding(scenario: Scenario, meshcat: Meshcat | None = None,
                    max_actions: int = MAX_ACTIONS, hardware: HardwareMode | None = None
                    ) -> tuple[Diagram, dict]:
    """The task diagram and its systems (``station`` — simulated, or with ``hardware`` its
    LCM interface —, ``averager``, ``planner``, ``sequencer``)."""
    if CAMERA not in scenario.cameras:
        raise ValueError(f"unfolding needs a camera named '{CAMERA}' in the scenario")
    builder = DiagramBuilder()
    station = add_task_station(builder, scenario, meshcat, hardware)
    camera = scenario.cameras[CAMERA]
    planner = builder.AddNamedSystem("unfold_planner", UnfoldPlanner(camera_info(camera)))
    # The planner sees the mean of the last DEPTH_FRAMES camera frames taken while the arm
    # waits (the garment lies still): the paper's multi-view reconstruction, simplest form.
    averager = builder.AddNamedSystem("depth_averager", DepthAverager(
        camera.width, camera.height, DEPTH_FRAMES, 1.0 / camera.fps, 0.5 / camera.fps,
        is_still=lambda status: status.mode == "wait", still_model=UnfoldStatus()))
    builder.Connect(station.GetOutputPort(f"{CAMERA}.depth_image"),
                    averager.GetInputPort("depth_image"))
    builder.Connect(averager.GetOutputPort("depth_image"), planner.GetInputPort("depth_image"))
    builder.Connect(station.GetOutputPort(f"{CAMERA}.rgb_image"),
                    planner.GetInputPort("rgb_image"))
    builder.Connect(station.GetOutputPort(f"{CAMERA}.body_pose_in_world"),
                    planner.GetInputPort("X_WC"))
    planning = make_planning_model(scenario)
    plant = planning.plant()
    sequencer = builder.AddNamedSystem("unfold_sequencer", UnfoldSequencer(
        plant, "arm", "grasp_center", "gripper", table_top_z(scenario),
        perceive_at_s=first_perception_s(scenario), settle_s=SETTLE_S,
        max_actions=max_actions))
    sequencer.planning_model = planning  # keeps the plant's owner alive with the system
    builder.Connect(planner.GetOutputPort("plan"), sequencer.GetInputPort("unfold_plan"))
    builder.Connect(sequencer.GetOutputPort("status"), averager.GetInputPort("still"))
    connect_arm_commander(builder, station, sequencer, GRIP_FORCE_LIMIT_N)
    diagram = builder.Build()
    diagram.set_name("unfolding")
    return diagram, {"station": station, "averager": averager, "planner": planner,
                     "sequencer": sequencer}


# -- scoring ----------------------------------------------------------------------------------
def _mirror(p_xy: np.ndarray, edge_W: np.ndarray) -> np.ndarray:
    a, b = edge_W[0, :2], edge_W[1, :2]
    t = (b - a) / np.linalg.norm(b - a)
    d = p_xy - a
    return a + 2 * (d @ t) * t - d


def score_stages(plan: UnfoldPlan, positions: np.ndarray, triangles: np.ndarray,
                 truth: dict) -> dict:
    """The per-stage success of one perception against the ground truth (module
    docstring)."""
    layers = np.asarray(truth.get("layers", np.zeros(len(positions))))
    out = {"segmentation": False, "clustering": False, "pick_place": False}
    if plan.mask is None or plan.frame is None or not plan.segmentation:
        return out
    frame = plan.frame
    rows, cols = plan.mask.shape
    true_mask = np.zeros((rows, cols), np.uint8)
    px, _ = frame.to_map(positions)  # (N, 2) [row, col]
    vertices = np.round(px[:, ::-1]).astype(np.int32)  # [x, y] = [col, row]
    fill_triangles(true_mask, vertices, triangles)
    mine = plan.mask.astype(bool)
    union = np.logical_or(mine, true_mask).sum()
    out["segmentation"] = bool(union and np.logical_and(mine, true_mask).sum() / union
                               >= SEGMENTATION_IOU)
    if plan.labels is not None and plan.clustering and plan.highest_label:
        flap_mask = np.zeros((rows, cols), np.uint8)
        flap = layers[triangles].min(axis=1) >= 1
        if flap.any():
            fill_triangles(flap_mask, vertices, triangles[flap])
        region = plan.labels == plan.highest_label
        out["clustering"] = bool(region.any() and flap_mask[region].mean() >= CLUSTER_ON_FLAP)
    edges = truth.get("fold_edges_W", [])
    if plan.pick_place and len(edges) and np.all(np.isfinite(plan.pick_W)):
        top = top_triangle(positions, triangles, plan.pick_W[:2])
        on_flap = top is not None and layers[triangles[top]].min() >= 1
        target = _mirror(plan.pick_W[:2], np.asarray(edges[-1]))
        out["pick_place"] = bool(on_flap and np.hypot(*(target - plan.place_W[:2]))
                                 <= PLACE_TOLERANCE_M)
    return out


def top_triangle(positions: np.ndarray, triangles: np.ndarray, xy: np.ndarray) -> int | None:
    """The index of the highest triangle over the point ``xy`` of the table plane: among the
    triangles whose projection contains it (barycentric coordinates all ≥ 0), the one whose
    plane is highest there; None when no triangle lies over it."""
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    e1, e2, r = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2], np.asarray(xy, float) - a[:, :2]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = np.abs(det) > 1e-12
    det = np.where(ok, det, 1.0)
    u = (r[:, 0] * e2[:, 1] - r[:, 1] * e2[:, 0]) / det
    v = (e1[:, 0] * r[:, 1] - e1[:, 1] * r[:, 0]) / det
    inside = ok & (u >= 0) & (v >= 0) & (u + v <= 1)
    if not inside.any():
        return None
    z = a[:, 2] + u * (b[:, 2] - a[:, 2]) + v * (c[:, 2] - a[:, 2])
    return int(np.flatnonzero(inside)[np.argmax(z[inside])])


# -- an episode -------------------------------------------------------------------------------
def run_episode(scenario: Scenario, *, meshcat: Meshcat | None = None,
                out_dir: Path | None = None, progress: bool = False,
                max_actions: int = MAX_ACTIONS, hardware: HardwareMode | None = None) -> dict:
    """Builds and simulates one unfolding episode; returns its metrics (and with ``out_dir``
    writes the planner's pictures of every perception and the camera's view). With
    ``hardware`` the ground-truth figures (stages, coverage, area) are None."""
    wall_start = time.perf_counter()
    diagram, systems = build_unfolding(scenario, meshcat, max_actions, hardware)
    station, sequencer = systems["station"], systems["sequencer"]
    simulator = make_simulator(diagram, scenario)
    context = simulator.get_mutable_context()
    station_context = station.GetMyContextFromRoot(context)
    seq_context = sequencer.GetMyContextFromRoot(context)
    clock = start_task(simulator, station, hardware)
    scored = has_ground_truth(station)
    model = station.GetSubsystemByName("cloth").model if scored else None

    def positions() -> np.ndarray:
        return station.GetOutputPort("cloth.positions").Eval(station_context).reshape(-1, 3)

    def pinched() -> int:  # particles the gripper holds (simulation truth)
        held = station.GetOutputPort("cloth.attached").Eval(station_context)
        return sum(len(v) for v in held.values())

    initial = positions().copy() if scored else None
    limit = scenario.simulation_duration
    coverages: list[float] = []
    seen = 0
    status: UnfoldStatus = sequencer.GetOutputPort("status").Eval(seq_context)
    held: list[int] = []  # per executed action, the most particles the pinch held
    while status.mode != "done" and context.get_time() < limit:
        clock.advance_to(min(limit, context.get_time() + POLL_S))
        status = sequencer.GetOutputPort("status").Eval(seq_context)
        if scored and status.mode == "execute" and status.actions:
            held += [0] * (status.actions - len(held))
            held[status.actions - 1] = max(held[status.actions - 1], pinched())
        if len(status.steps) > seen:  # a perception: the cloth as the planner saw it
            if scored:
                coverages += [coverage(model, positions())] * (len(status.steps) - seen)
            seen = len(status.steps)
    if scored and (not coverages or (status.steps and status.steps[-1].executed)):
        coverages.append(coverage(model, positions()))  # after the last action
    steps: tuple[UnfoldStep, ...] = status.steps
    stages = flap_share = None
    if scored:
        truth = station.GetSubsystemByName("cloth").scene_truth
        flap_share = truth["flap_shares"][-1] if truth.get("flap_shares") else None
        stages = (score_stages(steps[0].plan, initial, model.mesh.triangles, truth) if steps
                  else {"segmentation": False, "clustering": False, "pick_place": False})
    if out_dir is not None:
        write_step_pictures(steps, out_dir)
        write_camera_pictures(station, station_context, out_dir)
    sim_time = context.get_time()
    wall = time.perf_counter() - wall_start
    garment = next(g for g in scenario.garments)
    return {
        "garment": garment.kind,
        "folds": garment.folds,
        "seed": scenario.random_seed,
        "stages": stages,
        "planner_stages": {k: bool(getattr(steps[0].plan, k)) if steps else False
                           for k in ("segmentation", "clustering", "pick_place")},
        "coverage": [round(c, 4) for c in coverages] if scored else None,
        "flap_share": None if flap_share is None else round(flap_share, 3),
        "pinched_per_action": held if scored else None,
        "actions": status.actions,
        "unfolded": bool(status.reason.startswith("already unfolded")),
        "end_reason": status.reason or f"time limit {limit} s",
        "planning_time_s": [round(s.planning_time_s, 4) for s in steps],
        "motion_planning_time_s": [round(s.motion_time_s, 4) for s in steps if s.executed],
        "steps": [{"time_s": round(s.time_s, 3), "status": s.plan.status,
                   "reason": s.reason or s.plan.reason, "executed": s.executed,
                   "pick_m": _rounded(s.plan.pick_W), "place_m": _rounded(s.plan.place_W),
                   "placed_m": _rounded(s.place_W),
                   "place_fraction": round(s.place_fraction, 3) if s.executed else None,
                   "fold_edge_m": _rounded(s.plan.fold_edge_W)} for s in steps],
        "top_view_area_m2": round(top_view_area_m2(positions(), model.mesh.triangles), 4)
        if scored else None,
        "sim_time_s": round(sim_time, 3),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim_time / wall, 4) if wall > 0 else None,
    }


def _rounded(a: np.ndarray) -> list | None:
    a = np.asarray(a, float)
    return np.round(a, 4).tolist() if np.all(np.isfinite(a)) else None


def write_step_pictures(steps: tuple[UnfoldStep, ...], out_dir: Path) -> list[Path]:
    """Per perception K: ``stepK_segmentation.png`` (mask + polygon), ``stepK_clusters.png``,
    ``stepK_paths.png`` (candidate paths and the chosen direction), like Figs. 2–4."""
    return [p for k, step in enumerate(steps, start=1)
            for p in write_pictures(step.plan, out_dir, prefix=f"step{k}_")]


# -- the command line -------------------------------------------------------------------------
def episode_scenario(scenario: Scenario, garment: str, folds: int, seed: int) -> Scenario:
    """The scenario with the one ``--garment`` folded ``--folds`` times on the table."""
    return replace(scenario, random_seed=seed, garments=[
        GarmentConfig(kind=GARMENTS[garment], placement="table", folds=folds)])


def parse_options(options: RunOptions) -> tuple[str, int]:
    garment = options.choice("garment", "towel", GARMENTS)
    folds = options.int_choice("folds", 1, FOLDS)
    if options.garments is not None:
        raise ValueError("--garments: unfolding lays out the one --garment")
    return garment, folds


def summarize(records: list[dict]) -> dict:
    """Rates over episodes: per-stage success, coverage before / after 1 and 2 actions,
    unfolded share, mean actions and planning time."""
    n = len(records)

    def mean(values: list[float]) -> float | None:
        return round(float(np.mean(values)), 4) if values else None

    return {
        "episodes": n,
        "stages": {k: round(sum(r["stages"][k] for r in records) / n, 4) if n else None
                   for k in ("segmentation", "clustering", "pick_place")},
        "coverage_before": mean([r["coverage"][0] for r in records if r["coverage"]]),
        "coverage_after_1": mean([r["coverage"][1] for r in records if len(r["coverage"]) > 1]),
        "coverage_after_2": mean([r["coverage"][2] for r in records if len(r["coverage"]) > 2]),
        "unfolded": round(sum(r["unfolded"] for r in records) / n, 4) if n else None,
        "mean_actions": mean([r["actions"] for r in records]),
        "mean_planning_time_s": mean([t for r in records for t in r["planning_time_s"]]),
        "empty_grasp_rate": mean([float(k == 0) for r in records
                                  for k in r.get("pinched_per_action") or []]),
    }


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run unfolding [--garment G] [--folds 1|2] [--episodes K] [--seed N]``."""
    garment, folds = parse_options(options)
    options.one_episode_on_hardware()
    meshcat = make_meshcat(camera_W=(0.2, -1.2, 1.9), target_W=(0.56, 0.0, 0.75))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    records = []
    for k in range(options.episodes):
        episode = episode_scenario(scenario, garment, folds, options.seed + k)
        first = k == 0
        if first:
            start_recording(meshcat, live=options.meshcat)
        records.append(run_episode(episode, meshcat=meshcat if first else None,
                                   out_dir=out.out_dir if first else None,
                                   progress=options.progress, hardware=options.hardware))
        if first:
            out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    total = summarize(records) if options.hardware is None else None
    first = records[0]
    sim = sum(r["sim_time_s"] for r in records)
    wall = sum(r["wall_time_s"] for r in records)
    return {
        "garment": garment,
        "folds": folds,
        "hardware": options.hardware is not None,
        "stages": first["stages"] if len(records) == 1 else total["stages"],
        "coverage": first["coverage"],
        "actions": first["actions"],
        "sim_time_s": round(sim, 3),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim / wall, 4) if wall > 0 else None,
        "summary": total,
        "episodes": records,
    }

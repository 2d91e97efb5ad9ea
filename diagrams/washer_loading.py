"""The washer-loading task diagram (``washing_machine_loading_mgac.md``), the main job.

``station (overhead_camera) → GraspSelector(method) ┐
station (drum_camera) → DrumInspector ─────────────┼→ LoadingSequencer → station (arm, gripper)
station (floor_camera) → FloorInspector ───────────┘``

Each episode drops ``--garments G`` garments (drawn from bin picking's ``GARMENT_POOL`` with
the episode's seed) into the basket; the sequencer loads them one by one — pick, carry over
the basket, pre-entry on the drum axis from the tag, entry, push, release, retreat — inspects
the drum and the floor after each load and corrects (`systems.planning.loading_sequencer`).

**Scoring** (from the simulation's ground truth, never seen by the algorithms): at the end,
each garment is *in the drum* (every particle inside the drum's cylinder, or resting on the
lip within the door opening no more than ``DOOR_TOLERANCE_M`` in front of the door plane),
*partly out* (some inside), *on the floor* (any particle on the floor, none inside), *in the
basket* (most particles inside the basket's box) or elsewhere.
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
from diagrams.bin_picking import basket_image_roi, basket_pick_params, draw_grasps
from diagrams.bin_picking import episode_garments as basket_garments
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
from diagrams.washer_inspection import empty_references, washer_floor_roi
from stations.cameras import camera_info
from stations.planning_model import make_planning_model
from stations.scenario import GarmentConfig, Scenario
from systems.grasp import GraspSelector
from systems.grasp.types import COLLAR_METHOD, METHODS, GraspResult, parse_method_chain
from systems.inspection import DrumGeometry, DrumInspector, FloorInspector
from systems.planning.load_plan import LoadPlanner
from systems.planning.loading_sequencer import OUTCOMES, LoadingParams, LoadingSequencer
from systems.planning.pick_plan import PickParams

BASKET_CAMERA, DRUM_CAMERA, FLOOR_CAMERA = "overhead_camera", "drum_camera", "floor_camera"
MAX_GARMENTS = 8
DEFAULT_METHOD = "entropy+mgac"  # MGAC (the washer paper's) where entropy finds no wrinkle
GRIP_FORCE_LIMIT_N = 40.0
FINGER_CLEARANCE_M = 0.008  # fingertips stay this far above the floor they grasp from
POLL_S = 0.25
DRUM_RADIUS_M = 0.25  # the bundled washer's drum (models/README.md)
DOOR_TOLERANCE_M = 0.02  # cloth this far in front of the door plane, within the opening, is in


def episode_garments(seed: int, count: int) -> list[GarmentConfig]:
    """``count`` garment kinds drawn from the pool with ``seed`` (at most 8)."""
    return basket_garments(seed, count, max_count=MAX_GARMENTS)


def loading_params(scenario: Scenario) -> LoadingParams:
    """The picks: from the basket (clear of its rim and floor) and from the floor (the
    fingertips just above it); both approach from 10 cm above the grasp point."""
    basket = basket_pick_params(scenario)
    floor = replace(PickParams(), min_tcp_z_m=FINGER_CLEARANCE_M
                    + PickParams().tcp_above_fingertips_m, hold_s=0.0,
                    cartesian_step_m=0.015)
    return LoadingParams(basket_pick=basket, floor_pick=floor)


@dataclass(frozen=True)
class Washer:
    """Ground-truth volumes for scoring: the drum (opening frame, radius, depth), the
    basket's inner box."""

    X_WO: np.ndarray  # 4 x 4 drum-opening frame (+x out of the washer)
    door_radius_m: float
    drum_radius_m: float
    drum_depth_m: float
    basket_lo: np.ndarray
    basket_hi: np.ndarray

    @staticmethod
    def from_scenario(scenario: Scenario) -> Washer:
        model = make_planning_model(scenario)
        plant = model.plant()
        context = plant.CreateDefaultContext()

        def frame(name: str, model_name: str):
            return plant.GetFrameByName(name, plant.GetModelInstanceByName(model_name)
                                        ).CalcPoseInWorld(context)

        X_WO, X_WD = frame("drum_opening_center", "washer"), frame("drum_center", "washer")
        depth = 2 * float(np.linalg.norm(X_WD.translation() - X_WO.translation()))
        lo = frame("rim_inner_min", "basket").translation()
        hi = frame("rim_inner_max", "basket").translation()
        floor = frame("inner_floor_center", "basket").translation()
        door = DrumGeometry.from_plant(plant, plant.GetModelInstanceByName("washer"))
        return Washer(X_WO.GetAsMatrix4(), door.inner_radius_m, DRUM_RADIUS_M, depth,
                      np.array([lo[0], lo[1], floor[2]]), np.array([hi[0], hi[1], hi[2] + 0.15]))

    def regions(self, positions: np.ndarray) -> dict[str, np.ndarray]:
        """Per particle: ``inside`` (the drum's cylinder, or on the lip within the door
        opening no more than ``DOOR_TOLERANCE_M`` in front of the door plane: a closing door
        pushes it in), ``on_floor`` (below 3 cm) and ``in_basket`` (the basket's inner box)."""
        X_OW = np.linalg.inv(self.X_WO)
        p_O = positions @ X_OW[:3, :3].T + X_OW[:3, 3]
        r = np.hypot(p_O[:, 1], p_O[:, 2])
        in_drum = (p_O[:, 0] < 0) & (p_O[:, 0] > -self.drum_depth_m - 0.02) \
            & (r < self.drum_radius_m + 0.02)
        in_door = (p_O[:, 0] < DOOR_TOLERANCE_M) & (r < self.door_radius_m + 0.01)
        return {"inside": in_drum | in_door, "on_floor": positions[:, 2] < 0.03,
                "in_basket": np.all((positions >= self.basket_lo)
                                    & (positions <= self.basket_hi), axis=1)}

    def classify(self, positions: np.ndarray, garment_id: np.ndarray) -> list[str]:
        """Per garment: ``in_drum`` (every particle inside), ``partly_out`` (some inside),
        ``on_floor`` (any on the floor), ``in_basket`` (most in the basket) or
        ``elsewhere``, in that order of precedence."""
        return [end["state"] for end in self.garment_ends(positions, garment_id)]

    def garment_ends(self, positions: np.ndarray, garment_id: np.ndarray) -> list[dict]:
        """Per garment: its ``state`` (`classify`), where its particles are (``centroid_m``,
        ``lowest_m`` and ``highest_m`` points in world) and the shares of them ``inside``
        the drum, ``on_floor`` and ``in_basket`` (`regions`)."""
        regions = self.regions(positions)
        ends = []
        for g in range(int(garment_id.max()) + 1 if len(garment_id) else 0):
            m = garment_id == g
            share = {name: float(mask[m].mean()) for name, mask in regions.items()}
            if share["inside"] == 1.0:
                state = "in_drum"
            elif share["inside"] > 0.0:
                state = "partly_out"
            elif share["on_floor"] > 0.0:
                state = "on_floor"
            elif share["in_basket"] > 0.5:
                state = "in_basket"
            else:
                state = "elsewhere"
            p = positions[m]
            ends.append({"state": state,
                         "centroid_m": [round(float(v), 3) for v in p.mean(axis=0)],
                         "lowest_m": [round(float(v), 3) for v in p[np.argmin(p[:, 2])]],
                         "highest_m": [round(float(v), 3) for v in p[np.argmax(p[:, 2])]],
                         **{f"share_{k}": round(v, 3) for k, v in share.items()}})
        return ends


def build_washer_loading(scenario: Scenario, method: str = DEFAULT_METHOD,
                         meshcat: Meshcat | None = None, hardware: HardwareMode | None = None
                         ) -> tuple[Diagram, dict]:
    """The task diagram and its systems by name (station — simulated, or with ``hardware``
    its LCM interface —, grasp_selector, drum_inspector, floor_inspector, sequencer)."""
    for cam in (BASKET_CAMERA, DRUM_CAMERA, FLOOR_CAMERA):
        if cam not in scenario.cameras:
            raise ValueError(f"washer-loading needs a camera named '{cam}' in the scenario")
    builder = DiagramBuilder()
    station = add_task_station(builder, scenario, meshcat, hardware)
    planning = make_planning_model(scenario)
    selector = builder.AddNamedSystem("grasp_selector", GraspSelector(
        camera_info(scenario.cameras[BASKET_CAMERA]), method,
        roi=basket_image_roi(planning.plant(), scenario, BASKET_CAMERA)))
    for port in ("rgb_image", "depth_image"):
        builder.Connect(station.GetOutputPort(f"{BASKET_CAMERA}.{port}"),
                        selector.GetInputPort(port))
    builder.Connect(station.GetOutputPort(f"{BASKET_CAMERA}.body_pose_in_world"),
                    selector.GetInputPort("X_WC"))
    drum = builder.AddNamedSystem("drum_inspector", DrumInspector(
        camera_info(scenario.cameras[DRUM_CAMERA])))
    floor = builder.AddNamedSystem("floor_inspector", FloorInspector(
        camera_info(scenario.cameras[FLOOR_CAMERA]),
        roi=washer_floor_roi(planning.plant(), scenario)))
    for inspector, cam in ((drum, DRUM_CAMERA), (floor, FLOOR_CAMERA)):
        builder.Connect(station.GetOutputPort(f"{cam}.rgb_image"),
                        inspector.GetInputPort("rgb_image"))
        builder.Connect(station.GetOutputPort(f"{cam}.body_pose_in_world"),
                        inspector.GetInputPort("X_WC"))
    planner = LoadPlanner(planning)
    q_inspect = planner.plant.GetPositions(planner.plant.CreateDefaultContext(), planner.arm)
    sequencer = builder.AddNamedSystem("loading_sequencer", LoadingSequencer(
        planner, q_inspect, loading_params(scenario)))
    builder.Connect(selector.GetOutputPort("grasp_candidates"),
                    sequencer.GetInputPort("grasp_candidates"))
    builder.Connect(drum.GetOutputPort("drum_report"), sequencer.GetInputPort("drum_report"))
    builder.Connect(floor.GetOutputPort("floor_report"), sequencer.GetInputPort("floor_report"))
    connect_arm_commander(builder, station, sequencer, GRIP_FORCE_LIMIT_N)
    diagram = builder.Build()
    diagram.set_name("washer_loading")
    return diagram, {"station": station, "grasp_selector": selector, "drum_inspector": drum,
                     "floor_inspector": floor, "sequencer": sequencer}


def run_episode(scenario: Scenario, method: str = DEFAULT_METHOD, *,
                meshcat: Meshcat | None = None, out_dir: Path | None = None,
                progress: bool = False, hardware: HardwareMode | None = None) -> dict:
    """Builds and simulates one episode until the sequencer is done or the scenario's
    ``simulation_duration`` has passed; returns its metrics, and with ``out_dir`` writes its
    pictures. With ``hardware`` the garments' end states (ground truth) are None."""
    wall_start = time.perf_counter()
    diagram, systems = build_washer_loading(scenario, method, meshcat, hardware)
    station, sequencer = systems["station"], systems["sequencer"]
    simulator = make_simulator(diagram, scenario)
    context = simulator.get_mutable_context()
    seq_context = sequencer.GetMyContextFromRoot(context)
    station_context = station.GetMyContextFromRoot(context)
    clock = start_task(simulator, station, hardware)
    garments = sum(g.count for g in scenario.garments)
    limit = scenario.simulation_duration
    pictures: list[Path] = []
    seen_attempts = 0
    status = sequencer.GetOutputPort("status").Eval(seq_context)
    bar = tqdm(total=round(limit), desc="washer-loading", unit="sim s",
               disable=not (progress and sys.stderr.isatty()))
    while status.mode != "done" and context.get_time() < limit:
        clock.advance_to(context.get_time() + POLL_S)
        bar.update(POLL_S)
        status = sequencer.GetOutputPort("status").Eval(seq_context)
        if out_dir is not None and len(status.attempts) > seen_attempts:
            seen_attempts = len(status.attempts)
            pictures += write_grasp_picture(systems, context, status, out_dir, seen_attempts)
    bar.close()
    ends = None  # where the garments ended: ground truth, simulation only
    if has_ground_truth(station):
        truth = station.GetOutputPort("cloth.ground_truth").Eval(station_context)
        ends = Washer.from_scenario(scenario).garment_ends(truth.positions, truth.garment_id) \
            if garments else []
    if out_dir is not None:
        pictures += write_inspection_pictures(sequencer.reports(seq_context), out_dir)
        pictures += write_camera_pictures(station, station_context, out_dir)
    attempts = status.attempts
    outcome = {k: sum(a.outcome == k for a in attempts) for k in OUTCOMES}
    sim_time = context.get_time()
    wall = time.perf_counter() - wall_start
    return {
        "seed": scenario.random_seed,
        "garments": garments,
        "garment_kinds": [g.kind for g in scenario.garments for _ in range(g.count)],
        "attempts": len(attempts),
        **outcome,
        "recoveries": sum(len(a.corrections) for a in attempts),
        "recoveries_executed": sum(c.executed for a in attempts for c in a.corrections),
        **garment_states(ends, garments),
        "attempt_log": [attempt_record(a) for a in attempts],
        "end_reason": status.reason or f"time bound {limit:.0f} s reached",
        "mean_selection_time_s": round(float(np.mean(status.selection_time_s)), 4)
        if status.selection_time_s else None,
        "mean_plan_time_s": round(float(np.mean(status.plan_time_s)), 4)
        if status.plan_time_s else None,
        "sim_time_s": round(sim_time, 3),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim_time / wall, 4) if wall > 0 else None,
        "pictures": [p.name for p in pictures],
    }


def run_drum_correction(scenario: Scenario) -> dict:
    """The drum inspection and its corrections on a scene that starts with the garments where
    the scenario places them (e.g. ``door_rim``), in the whole diagram: the inspectors take
    the empty station's images as references (`empty_references`), the sequencer locates
    the drum and starts an attempt at the inspection (`LoadingSequencer.inspect_now`), and
    the task runs until done or ``simulation_duration``. Returns the garments' ground-truth
    states (``before``, at the inspection, and ``after``) and where they were
    (``before_ends``, ``after_ends``: `Washer.garment_ends`; ``release_ends``: per
    correction, at the last poll of its release, before the fingers leave), the attempt
    and the times."""
    wall_start = time.perf_counter()
    references = empty_references(scenario)
    diagram, systems = build_washer_loading(scenario)
    simulator = make_simulator(diagram, scenario)
    context = simulator.get_mutable_context()
    for name, camera in (("drum_inspector", DRUM_CAMERA), ("floor_inspector", FLOOR_CAMERA)):
        systems[name].set_reference(systems[name].GetMyMutableContextFromRoot(context),
                                    references[camera])
    sequencer, station = systems["sequencer"], systems["station"]
    seq_context = sequencer.GetMyMutableContextFromRoot(context)
    washer = Washer.from_scenario(scenario)

    def ends() -> list[dict]:
        truth = station.GetOutputPort("cloth.ground_truth").Eval(
            station.GetMyContextFromRoot(context))
        return washer.garment_ends(truth.positions, truth.garment_id)

    status = sequencer.GetOutputPort("status").Eval(seq_context)
    while status.mode != "pick" and context.get_time() < scenario.simulation_duration:
        if status.mode == "done":
            raise ValueError(f"run_drum_correction: {status.reason}")
        simulator.AdvanceTo(context.get_time() + 0.05)  # until the drum is located
        status = sequencer.GetOutputPort("status").Eval(seq_context)
    before = ends()
    sequencer.inspect_now(seq_context)
    released: list[list[dict]] = []  # per correction, where the garments lay as it released
    was_releasing = False
    while status.mode != "done" and context.get_time() < scenario.simulation_duration:
        simulator.AdvanceTo(context.get_time() + POLL_S)
        status = sequencer.GetOutputPort("status").Eval(seq_context)
        releasing = status.mode == "execute" and status.phase == "release"
        if releasing and was_releasing:
            released[-1] = ends()
        elif releasing:
            released.append(ends())
        was_releasing = releasing
    after = ends()
    return {"before": [e["state"] for e in before], "after": [e["state"] for e in after],
            "before_ends": before, "after_ends": after, "release_ends": released,
            "attempt": status.attempts[0], "end_reason": status.reason,
            "sim_time_s": round(context.get_time(), 3),
            "wall_time_s": round(time.perf_counter() - wall_start, 3)}


def garment_states(ends: list[dict] | None, garments: int) -> dict:
    """Where the garments ended (`Washer.garment_ends`; ground truth, every figure None in
    hardware mode): the count per state, ``all_loaded``, ``garment_states`` and
    ``garment_ends``."""
    counts = {"garments_in_drum": "in_drum", "garments_partly_out": "partly_out",
              "garments_on_floor": "on_floor", "garments_left": "in_basket",
              "garments_elsewhere": "elsewhere"}
    if ends is None:
        return {**dict.fromkeys(counts), "all_loaded": None, "garment_states": None,
                "garment_ends": None}
    labels = [end["state"] for end in ends]
    return {**{key: labels.count(label) for key, label in counts.items()},
            "all_loaded": garments > 0 and labels.count("in_drum") == garments,
            "garment_states": labels, "garment_ends": ends}


def attempt_record(attempt) -> dict:
    return {
        "index": attempt.index, "outcome": attempt.outcome,
        "start_time_s": round(attempt.start_time_s, 3),
        "end_time_s": round(attempt.end_time_s, 3) if np.isfinite(attempt.end_time_s) else None,
        "candidate_rank": attempt.candidate_rank,
        "grasp_m": [round(v, 4) for v in attempt.grasp_W],
        "corrections": [{"kind": c.kind, "executed": c.executed,
                         "time_s": round(c.start_time_s, 3), "reason": c.reason}
                        for c in attempt.corrections],
    }


def write_grasp_picture(systems: dict, context, status, out_dir: Path, k: int) -> list[Path]:
    """``attempt{k}_grasp.png``: the basket camera's colour image with the ranked grasps."""
    station, selector = systems["station"], systems["grasp_selector"]
    station_context = station.GetMyContextFromRoot(context)
    rgb = station.GetOutputPort(f"{BASKET_CAMERA}.rgb_image").Eval(station_context).data[..., :3]
    result: GraspResult = selector.GetOutputPort("grasp_candidates").Eval(
        selector.GetMyContextFromRoot(context))
    picture = draw_grasps(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), result,
                          status.attempts[-1].candidate_rank, 2)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"attempt{k}_grasp.png"
    cv2.imwrite(str(path), picture)
    return [path]


def write_inspection_pictures(reports, out_dir: Path) -> list[Path]:
    """Per inspection ``inspection{i}_drum.png`` (log-polar ROI of the image and of the
    reference, the difference, the mask) or ``inspection{i}_floor.png`` (hue, value and
    combined differences, the component)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for i, (t, kind, report) in enumerate(reports):
        images = report.images
        if images is None:
            continue
        if kind == "drum":
            tiles = [images.log_polar, images.log_polar_reference, images.difference,
                     images.mask]
        else:
            tiles = [images.hue_difference, images.value_difference, images.difference,
                     images.component]
        tiles = [cv2.cvtColor(np.asarray(x), cv2.COLOR_GRAY2BGR) if np.asarray(x).ndim == 2
                 else cv2.cvtColor(np.asarray(x)[..., :3], cv2.COLOR_RGB2BGR) for x in tiles]
        h = max(x.shape[0] for x in tiles)
        tiles = [cv2.resize(x, (int(x.shape[1] * h / x.shape[0]), h)) for x in tiles]
        sheet = np.hstack(tiles).astype(np.uint8)
        found = report.item_outside if kind == "drum" else report.item_fallen
        label = f"t={t:.1f}s {kind}: {report.status} " + ("ITEM" if found else "clear")
        cv2.putText(sheet, label, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 255), 2,
                    cv2.LINE_AA)
        path = out_dir / f"inspection{i:02d}_{kind}.png"
        cv2.imwrite(str(path), sheet)
        written.append(path)
    return written


def summarize(episodes: list[dict]) -> dict:
    """Totals over episodes: attempts, outcomes, recoveries, garments, loaded episodes."""
    keys = ("garments", "attempts", *OUTCOMES, "recoveries", "recoveries_executed",
            "garments_in_drum", "garments_partly_out", "garments_on_floor", "garments_left",
            "garments_elsewhere")
    total = {k: sum(e[k] for e in episodes) for k in keys}
    total["all_loaded"] = all(e["all_loaded"] for e in episodes) if episodes else False
    total["episodes_all_loaded"] = sum(e["all_loaded"] for e in episodes)
    first = total["attempts"]
    total["complete_rate"] = round(total["complete"] / first, 4) if first else None
    return total


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run washer-loading [--garments G] [--episodes K] [--seed N] [--method M]``."""
    method = options.option("method") or DEFAULT_METHOD
    try:
        usable = COLLAR_METHOD not in parse_method_chain(method)  # collar needs a model file
    except ValueError:
        usable = False
    if not usable:
        raise ValueError(f"--method {method!r}: washer-loading takes one of {', '.join(METHODS)} "
                         f"or a fallback chain of them such as {DEFAULT_METHOD!r}")
    options.one_episode_on_hardware()
    meshcat = make_meshcat(camera_W=(-0.9, -1.3, 1.9), target_W=(0.35, 0.2, 0.5))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    episodes = []
    for k in range(options.episodes):
        seed = options.seed + k
        episode = replace(scenario, random_seed=seed)
        if options.garments is not None:  # else the scenario's own garments, re-dropped
            episode = replace(episode, garments=episode_garments(seed, options.garments))
        first = k == 0
        if first:
            start_recording(meshcat, live=options.meshcat)
        episodes.append(run_episode(episode, method, meshcat=meshcat if first else None,
                                    out_dir=out.out_dir if first else None,
                                    progress=options.progress, hardware=options.hardware))
        if first:
            out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
        if options.progress and options.hardware is None:
            e = episodes[-1]
            print(f"episode {k}: {e['garments_in_drum']}/{e['garments']} in the drum, "
                  f"{e['attempts']} attempts, {e['wall_time_s']:.0f} s", file=sys.stderr)
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    sim_time = sum(e["sim_time_s"] for e in episodes)
    wall_time = sum(e["wall_time_s"] for e in episodes)
    return {
        "sim_time_s": round(sim_time, 3),
        "wall_time_s": round(wall_time, 3),
        "real_time_factor": round(sim_time / wall_time, 4) if wall_time > 0 else None,
        "method": method,
        "episodes_run": len(episodes),
        "hardware": options.hardware is not None,
        **(summarize(episodes) if options.hardware is None else {}),
        "episodes": episodes,
    }

"""The collar grasp (Ramisa et al. 2012, Fig. 1: "Robot executing a grasp on the detected
collar"): a polo crumpled on the table, grasped where the collar detector points.

``laundry run collar-grasp [--episodes K] [--seed N]`` runs the ``grasp`` scenario of
``models/scenarios/collars.scenarios.yaml``: per episode the blue polo is dropped crumpled
onto the table by the cloth model (placement ``crumpled``, the collar dataset's drops, drawn
from the episode's seed), the Kinect-like ``table_camera`` renders it, and

``station (table_camera) → GraspSelector("collar", scenario.collar_model) → PickSequencer →
station (arm, gripper)``

picks the best reachable detection: 10 cm above it, down, close, lift 20 cm, hold 2 s (the
bin-picking motion; the scenario mounts the longer arm, which reaches the table's far half).
The model is a file of ``laundry train collars`` for this camera's focal length (525 px); a
model trained with ``--cloth-mask`` has the cloth segmented from the table by the selector.

**Scored** from the simulation's ground truth, never seen by the algorithms:

* ``on_collar``: the grasp point picked lies within ``ON_COLLAR_M`` of one of the polo's
  collar particles as it lay, measured in the table plane: the fingers come down vertically
  on it (the paper's hit: the grasp point on the collar);
* ``collar_held``: at the end of the hold the gripper pinches collar particles;
* ``lifted``: the pinched cloth rose at least 80 % of the lift (bin-picking's success).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
from pydrake.geometry import Meshcat
from tqdm import tqdm

from diagrams.bin_picking import (
    FINGER_CLEARANCE_M,
    PickOutcome,
    build_pick_diagram,
    simulate_pick,
)
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, wait_for_meshcat_viewer
from diagrams.task_run import RunOptions
from stations.cameras import camera_info, camera_pose_in_world
from stations.planning_model import make_planning_model
from stations.scenario import Scenario
from systems.camera import CameraIntrinsics
from systems.cloth.mesh import Part
from systems.grasp import GraspSelector
from systems.grasp.types import COLLAR_METHOD, METHODS
from systems.inspection.projection import project
from systems.planning.pick_plan import PickParams

CAMERA = "table_camera"
ON_COLLAR_M = 0.02  # a grasp point this close to a collar particle is on the collar
LIFT_M = 0.20  # the lift after the grasp


@dataclass(frozen=True)
class CollarGraspOutcome:
    """One collar-grasp episode: the pick (bin-picking's outcome) and the collar scores."""

    pick: PickOutcome
    grasp_m: tuple[float, float, float] | None  # the candidate picked (world, m)
    candidate_rank: int
    collar_distance_m: float | None  # to the nearest collar particle, in the table plane
    on_collar: bool | None
    collar_held: bool | None
    collar_particles_held: int | None

    def as_metrics(self) -> dict:
        d = self.collar_distance_m
        return {**self.pick.as_metrics(), "lifted": self.pick.success,
                "grasp_m": None if self.grasp_m is None else [round(v, 4) for v in self.grasp_m],
                "candidate_rank": self.candidate_rank,
                "collar_distance_m": None if d is None else round(d, 4),
                "on_collar": self.on_collar, "collar_held": self.collar_held,
                "collar_particles_held": self.collar_particles_held}


def table_pick_params(scenario: Scenario) -> PickParams:
    """The pick motion over the table: in over the pre-grasp point (10 cm above the grasp;
    no rim to clear), a ``LIFT_M`` lift, and the fingertips never lower than the table top
    plus a clearance."""
    plant = make_planning_model(scenario).plant()
    top = plant.GetFrameByName("top_center", plant.GetModelInstanceByName("table")
                               ).CalcPoseInWorld(plant.CreateDefaultContext()).translation()
    params = PickParams()
    return replace(params, clearance_z_m=None, lift_height_m=LIFT_M,
                   min_tcp_z_m=float(top[2]) + FINGER_CLEARANCE_M
                   + params.tcp_above_fingertips_m)


def build_collar_grasp(scenario: Scenario, meshcat: Meshcat | None = None,
                       method: str = COLLAR_METHOD):
    """The task diagram, its station, selector and sequencer (module docstring); with
    ``method`` another of the grasp selector's methods picks instead of the collar
    detector (a baseline: how often an uninformed grasp lands on the collar).

    Raises:
        ValueError: no ``table_camera`` in the scenario, an unknown method, no
            ``collar_model`` (method collar), or a model file the selector cannot use.
    """
    if CAMERA not in scenario.cameras:
        raise ValueError(f"collar-grasp needs a camera named '{CAMERA}' in the scenario")
    if method not in (COLLAR_METHOD, *METHODS):
        raise ValueError(f"--method {method!r}: must be one of "
                         f"{', '.join((COLLAR_METHOD, *METHODS))}")
    model = None
    if method == COLLAR_METHOD:
        if not scenario.collar_model:
            raise ValueError("collar-grasp needs the scenario's collar_model: a model file of "
                             "`laundry train collars` (--scenario-text "
                             "\"{collar_model: FILE}\")")
        model = Path(scenario.collar_model)
    selector = GraspSelector(camera_info(scenario.cameras[CAMERA]), method,
                             collar_model_path=model)
    return build_pick_diagram(scenario, selector, CAMERA, table_pick_params(scenario),
                              "collar_grasp", meshcat)


def collar_particles(station) -> np.ndarray:
    """Indices of the station cloth's collar particles (every polo's)."""
    cloth = station.GetSubsystemByName("cloth")
    return np.flatnonzero(cloth.model.mesh.part == Part.COLLAR)


def run_episode(scenario: Scenario, *, method: str = COLLAR_METHOD,
                meshcat: Meshcat | None = None, out_dir: Path | None = None
                ) -> CollarGraspOutcome:
    """Builds, simulates and scores one collar grasp; with ``out_dir`` writes what the
    selector saw and chose (``collar_grasps.png`` with the ranked detections' grasp points,
    the probability map, the windows; ``collar_truth.png`` with the collar over it;
    ``M_*.png`` for another method M)."""
    wall_start = time.perf_counter()
    built = build_collar_grasp(scenario, meshcat, method)
    collar = collar_particles(built[1])
    sim = simulate_pick(built, scenario, method, wall_start, out_dir=out_dir,
                        camera=CAMERA, picture_scale=1)
    c = sim.status.candidate
    grasp = None if c is None else tuple(float(v) for v in c.position_m)
    if out_dir is not None and sim.positions0 is not None:
        draw_collar_truth(out_dir / f"{method}_grasps.png", scenario,
                          sim.positions0[collar], out_dir / f"{method}_truth.png")
    distance = on = held = n_held = None
    if sim.truth is not None and len(collar):
        if grasp is not None:
            distance = float(np.linalg.norm(sim.positions0[collar, :2] - grasp[:2],
                                            axis=1).min())
            on = distance <= ON_COLLAR_M
        pinched = sim.truth.attached.get("gripper", np.zeros(0, dtype=int))
        n_held = int(np.isin(pinched, collar).sum())
        held = n_held > 0
    return CollarGraspOutcome(sim.outcome, grasp, sim.status.candidate_rank, distance, on,
                              held, n_held)


def draw_collar_truth(grasps_png: Path, scenario: Scenario, collar_W: np.ndarray,
                      out: Path) -> Path:
    """The selection picture (``grasps_png``: the ranked grasp points, the chosen one
    green) with the polo's collar particles as they lay drawn over it in magenta, and a
    ring of ``ON_COLLAR_M`` around each: about where a grasp point counts as on the collar
    (the rings are drawn at the particle's depth; the score is in the table plane)."""
    config = scenario.cameras[CAMERA]
    k = CameraIntrinsics.from_camera_info(camera_info(config))
    plant = make_planning_model(scenario).plant()
    X_CW = camera_pose_in_world(plant, plant.CreateDefaultContext(), config).inverse()
    p_C = np.asarray(collar_W, float) @ X_CW.rotation().matrix().T + X_CW.translation()
    p_C = p_C[p_C[:, 2] > 0]
    picture = cv2.imread(str(grasps_png))
    if picture is None:
        raise ValueError(f"{grasps_png}: missing selection picture")
    overlay = picture.copy()
    for (v, u), z in zip(project(k, p_C), p_C[:, 2], strict=True):
        radius = max(1, round(k.fx * ON_COLLAR_M / z))
        cv2.circle(overlay, (round(u), round(v)), radius, (200, 0, 200), 1, cv2.LINE_AA)
        cv2.circle(picture, (round(u), round(v)), 2, (200, 0, 200), -1)
    picture = cv2.addWeighted(overlay, 0.35, picture, 0.65, 0)
    cv2.putText(picture, f"collar particles (magenta), {ON_COLLAR_M * 100:.0f} cm rings",
                (8, picture.shape[0] - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (200, 0, 200), 1,
                cv2.LINE_AA)
    cv2.imwrite(str(out), picture)
    return out


def summarize(outcomes: list[CollarGraspOutcome]) -> dict:
    """Counts and rates over the episodes (attempted or not)."""
    n = len(outcomes)
    counts = {"on_collar": sum(bool(o.on_collar) for o in outcomes),
              "collar_held": sum(bool(o.collar_held) for o in outcomes),
              "lifted": sum(bool(o.pick.success) for o in outcomes)}
    return {"episodes_run": n, "attempted": sum(o.pick.attempted for o in outcomes),
            **counts, **{f"{k}_rate": round(v / n, 4) if n else None for k, v in counts.items()},
            "mean_selection_time_s": round(float(np.mean(
                [o.pick.selection_time_s for o in outcomes])), 4) if n else None}


def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict:
    """``laundry run collar-grasp [--episodes K] [--seed N] [--method M]``: metrics.json
    (per episode and the totals), the first episode's replay and pictures."""
    method = options.option("method") or COLLAR_METHOD
    if options.hardware is not None:
        raise ValueError("collar-grasp runs in simulation only (it is scored by the cloth's "
                         "ground truth)")
    if options.garments is not None:
        raise ValueError("--garments: collar-grasp drops the scenario's own garments")
    meshcat = make_meshcat(camera_W=(-0.4, -1.0, 1.9), target_W=(0.56, 0.0, 0.8))
    if options.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    outcomes = []
    show = options.progress and sys.stderr.isatty()
    for k in tqdm(range(options.episodes), desc="collar-grasp", unit="grasp",
                  disable=not show):
        first = k == 0
        if first:
            start_recording(meshcat, live=options.meshcat)
        outcomes.append(run_episode(replace(scenario, random_seed=options.seed + k),
                                    method=method, meshcat=meshcat if first else None,
                                    out_dir=out.out_dir if first else None))
        if first:
            out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    wait_for_meshcat_viewer(meshcat, options.meshcat)
    sim_time = sum(o.pick.sim_time_s for o in outcomes)
    wall_time = sum(o.pick.wall_time_s for o in outcomes)
    return {"sim_time_s": round(sim_time, 4), "wall_time_s": round(wall_time, 3),
            "real_time_factor": round(sim_time / wall_time, 4) if wall_time > 0 else None,
            **summarize(outcomes), "episodes": [o.as_metrics() for o in outcomes]}


__all__ = ["CollarGraspOutcome", "build_collar_grasp", "run_episode", "run_task",
           "summarize", "table_pick_params"]

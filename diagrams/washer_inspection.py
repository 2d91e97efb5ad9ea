"""The drum and floor inspectors on rendered scenes with known truth (issue 5; the
inspections of ``washing_machine_loading_mgac.md`` §2.2 and §2.3).

One scene per outcome of a loading attempt, from the named scenarios of
``models/scenarios/washer_loading.scenarios.yaml`` (see `CASES`): the garment fully inside
the drum, hanging over the door's rim, fallen on the floor, or nothing at the washer (still in
the basket). Each scene is rendered by the station's own webcams, with label images on, and
the inspectors (`DrumInspector`, `FloorInspector`) compare it with the same station rendered
without garments (the empty-drum and empty-floor references I_od, I_of). The floor
inspection looks at the floor in front of the washer only (`floor_in_front_of_washer`).

Truth comes from simulation-only outputs (label images, ``cloth.ground_truth``), used here
for scoring only: the inspectors see RGB images and camera poses.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from stations.cameras import camera_info, camera_pose_in_world
from stations.scenario import GarmentConfig, Scenario, load_scenario, scenario_file
from stations.station import hold_default_commands, make_station, station_plant
from systems.camera import CameraIntrinsics
from systems.cloth.cloth_system import CLOTH_LABEL_BASE
from systems.cloth.garments import GARMENTS
from systems.inspection import DrumInspector, DrumReport, FloorInspector, FloorReport
from systems.inspection.floor_roi import floor_in_front_of_washer, floor_roi

DRUM_CAMERA, FLOOR_CAMERA = "drum_camera", "floor_camera"
LABELS_ON = f"{{cameras: {{{DRUM_CAMERA}: {{label: true}}, {FLOOR_CAMERA}: {{label: true}}}}}}"
RENDER_TIME_S = 0.02  # the webcams' first frames (t = 0) have been taken by then


@dataclass(frozen=True)
class Case:
    """A named scenario and the right answers: an item partly outside the drum (§2.2), an
    item fallen on the floor (§2.3)."""

    scenario_name: str
    item_outside: bool
    item_fallen: bool


CASES: dict[str, Case] = {
    "inside": Case("inspect_drum_inside", item_outside=False, item_fallen=False),
    "door_rim": Case("inspect_door_rim", item_outside=True, item_fallen=False),
    "floor": Case("inspect_floor", item_outside=False, item_fallen=True),
    "nothing": Case("inspect_empty", item_outside=False, item_fallen=False),
}


def case_scenario(case: str, kind: str = "towel", seed: int = 0) -> Scenario:
    """The case's named scenario with label images on, its garment of ``kind`` and
    ``random_seed`` = ``seed`` (which draws the garment's pose)."""
    if case not in CASES:
        raise ValueError(f"unknown case '{case}' (known: {', '.join(CASES)})")
    if kind not in GARMENTS:
        raise ValueError(f"unknown garment '{kind}' (known: {', '.join(GARMENTS)})")
    scenario = load_scenario(filename=scenario_file("washer_loading"),
                             scenario_name=CASES[case].scenario_name, scenario_text=LABELS_ON)
    garments = [GarmentConfig(kind=kind, placement=g.placement) for g in scenario.garments]
    return replace(scenario, random_seed=int(seed), garments=garments)


@dataclass(frozen=True, eq=False)
class View:
    """One webcam's frame: RGB (H × W × 3), labels (H × W, or None), pose, intrinsics."""

    rgb: NDArray[np.uint8]
    label: NDArray[np.int16] | None
    X_WC: RigidTransform
    intrinsics: CameraIntrinsics


@dataclass(frozen=True, eq=False)
class InspectedScene:
    """A rendered case, its truth and what the inspectors made of it."""

    case: str
    kind: str
    seed: int
    views: dict[str, View]
    references: dict[str, NDArray[np.uint8]]
    floor_roi: NDArray[np.bool_]
    drum_report: DrumReport
    floor_report: FloorReport
    particles_W: NDArray[np.float64]  # (N, 3) the garment's particles (empty: no garment)
    garment_labels: tuple[int, ...]  # the render labels of the garments


def _views(station, context, scenario: Scenario) -> dict[str, View]:
    sc = station.GetMyContextFromRoot(context)
    out = {}
    for cam in (DRUM_CAMERA, FLOOR_CAMERA):
        rgb = np.array(station.GetOutputPort(f"{cam}.rgb_image").Eval(sc).data)[..., :3]
        if not rgb.any():
            raise RuntimeError(f"{cam} has not rendered by t = {context.get_time()} s")
        label = None
        if station.HasOutputPort(f"{cam}.label_image"):
            label = np.array(station.GetOutputPort(f"{cam}.label_image").Eval(sc).data)[..., 0]
        out[cam] = View(rgb, label, station.GetOutputPort(f"{cam}.body_pose_in_world").Eval(sc),
                        CameraIntrinsics.from_camera_info(camera_info(scenario.cameras[cam])))
    return out


def _simulate(diagram, station, until_s: float):
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    hold_default_commands(station, station.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(until_s)
    return context


@lru_cache(maxsize=4)
def _references(empty_yaml: str) -> dict[str, NDArray[np.uint8]]:
    scenario = yaml_load_typed(schema=Scenario, data=empty_yaml)
    station = make_station(scenario)
    views = _views(station, _simulate(station, station, RENDER_TIME_S), scenario)
    return {cam: v.rgb for cam, v in views.items()}


def empty_references(scenario: Scenario) -> dict[str, NDArray[np.uint8]]:
    """The webcams' images of the scenario's station without garments: I_od and I_of
    (cached per station)."""
    return _references(yaml_dump_typed(replace(scenario, garments=[], random_seed=0)))


def washer_floor_roi(plant, scenario: Scenario) -> NDArray[np.bool_]:
    """The floor camera's mask of the floor in front of the washer, from the washer model's
    ``drum_opening_center`` frame, the floor model's top face and the camera's mounting."""
    context = plant.CreateDefaultContext()
    X_WO = plant.GetFrameByName("drum_opening_center", plant.GetModelInstanceByName(
        "washer")).CalcPoseInWorld(context)
    floor_z = plant.GetFrameByName("floor", plant.GetModelInstanceByName(
        "floor")).CalcPoseInWorld(context).translation()[2]
    config = scenario.cameras[FLOOR_CAMERA]
    X_WC = camera_pose_in_world(plant, context, config)
    k = CameraIntrinsics.from_camera_info(camera_info(config))
    return floor_roi(k, X_WC, floor_in_front_of_washer(X_WO, floor_z_m=floor_z))


def inspect_scene(case: str, kind: str = "towel", seed: int = 0) -> InspectedScene:
    """Renders the case (`case_scenario`) and runs both inspectors on it against the empty
    references."""
    scenario = case_scenario(case, kind, seed)
    references = empty_references(scenario)
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario))
    plant = station_plant(station)
    roi = washer_floor_roi(plant, scenario)
    info = {cam: camera_info(scenario.cameras[cam]) for cam in (DRUM_CAMERA, FLOOR_CAMERA)}
    drum = builder.AddSystem(DrumInspector(info[DRUM_CAMERA],
                                           reference_image=references[DRUM_CAMERA]))
    floor = builder.AddSystem(FloorInspector(info[FLOOR_CAMERA], roi=roi,
                                             reference_image=references[FLOOR_CAMERA]))
    for system, cam in ((drum, DRUM_CAMERA), (floor, FLOOR_CAMERA)):
        builder.Connect(station.GetOutputPort(f"{cam}.rgb_image"),
                        system.GetInputPort("rgb_image"))
        builder.Connect(station.GetOutputPort(f"{cam}.body_pose_in_world"),
                        system.GetInputPort("X_WC"))
    diagram = builder.Build()
    context = _simulate(diagram, station, RENDER_TIME_S)
    particles = np.zeros((0, 3))
    labels: tuple[int, ...] = ()
    if station.HasOutputPort("cloth.ground_truth"):
        truth = station.GetOutputPort("cloth.ground_truth").Eval(
            station.GetMyContextFromRoot(context))
        particles = np.array(truth.positions)
        labels = tuple(CLOTH_LABEL_BASE + int(g) for g in np.unique(truth.garment_id))
    return InspectedScene(
        case, kind, int(seed), _views(station, context, scenario), references, roi,
        drum.GetOutputPort("drum_report").Eval(drum.GetMyContextFromRoot(context)),
        floor.GetOutputPort("floor_report").Eval(floor.GetMyContextFromRoot(context)),
        particles, labels)


def on_garment(view: View, rc, labels: tuple[int, ...]) -> bool:
    """Whether pixel ``rc`` (row, col; rounded) shows one of the garments in the label
    image."""
    if view.label is None:
        raise ValueError("the view has no label image (scenario label: false)")
    r, c = (round(float(v)) for v in rc)
    if not (0 <= r < view.label.shape[0] and 0 <= c < view.label.shape[1]):
        return False
    return int(view.label[r, c]) in labels


def distance_to_garment_m(p_W, particles_W: NDArray[np.float64]) -> float:
    """The distance from a point to the nearest garment particle (inf: no garment)."""
    if len(particles_W) == 0:
        return float("inf")
    return float(np.linalg.norm(particles_W - np.asarray(p_W)[None], axis=1).min())


def score(scene: InspectedScene) -> dict:
    """Per inspector: the right answer, and (when it reports an item) whether its grasp
    pixel is on the garment and how far its 3D grasp point is from the garment's particles.
    ``correct`` needs both the right answer and, for a reported item, a grasp on it."""
    truth = CASES[scene.case]
    out = {"case": scene.case, "kind": scene.kind, "seed": scene.seed}
    for name, report, cam, said, right in (
            ("drum", scene.drum_report, DRUM_CAMERA, scene.drum_report.item_outside,
             truth.item_outside),
            ("floor", scene.floor_report, FLOOR_CAMERA, scene.floor_report.item_fallen,
             truth.item_fallen)):
        row = {"status": report.status, "reported": bool(said), "truth": right,
               "answer_right": report.found and said == right}
        if said:
            row["grasp_on_garment"] = on_garment(scene.views[cam], report.grasp_rc,
                                                 scene.garment_labels)
            row["grasp_distance_m"] = distance_to_garment_m(report.grasp_W, scene.particles_W)
        row["correct"] = row["answer_right"] and row.get("grasp_on_garment", True)
        out[name] = row
    return out

"""``laundry dataset collars``: rendered RGB-D images of crumpled polo shirts on a table with
their collars' bounding boxes, in the three subsets of Ramisa et al. 2012 §III
(``../shared/papers/ramisa2012_collar_bof_wrinkledness.md``), for training and scoring the
collar detector (:mod:`systems.collar`).

* ``blue_polo``: the blue polo (``GARMENTS["polo"]``) alone, a new crumple per image;
* ``others``: one polo of another colour and size (:data:`OTHER_POLOS`) per image;
* ``mixed``: the blue polo in a pile with other garments (:data:`MIXED_PILES`), every
  visible collar annotated.

**Rendering.** The station of ``models/scenarios/collars.scenarios.yaml`` (a table, the arm
beside it and a Kinect-v1-like camera, 640 × 480 at f = 525 px) is the renderer: Drake's VTK
``RgbdSensor`` draws the station's cloth in its garments' colours and render labels. Per
image the generator sets, in a fresh context of the station: the cloth's particles to a
crumpled drop onto the table (:func:`systems.cloth.scenes.drop_on_table`, settled by the cloth
solver against the station's own colliders), the camera's pose (``RgbdSensor.SetX_PB``:
0.85–1.2 m above the table top, tilted 0–20° from the vertical at a random azimuth, turned
about its axis at random, aimed within 5 cm of the garments' centre) and its lighting (the
context's VTK render engine replaced by one with a key light from a random direction,
elevation 35–90°, and a weaker light at the camera, random intensities and a slightly warm or
cool tint). The depth is the ideal render passed through the scenario's depth-noise model
(``stations.depth_noise``, ASUS Xtion / Kinect v1), drawn from the image's own seed.

**Annotation.** The collar's box comes from the rendered label image and the particles'
labels: a pixel is "collar" when its render label is a polo's (``CLOTH_LABEL_BASE + k``) and
the surface point under it (the ideal depth back-projected into the world) is nearest to one
of that polo's ``Part.COLLAR`` particles. So only the visible collar counts, and occluding
cloth (a fold, another garment) is left out. The box is the bounding box of a polo's collar
pixels, kept when at least :data:`MIN_VISIBLE_PX` of them are visible; an image with no such
collar, or a crumple that cannot be laid out clear of the station, is drawn again (a new
crumple, up to :data:`MAX_ATTEMPTS` times).

**Files** (one folder per subset)::

    DIR/SUBSET/annotations.json
    DIR/SUBSET/NNNN_rgb.png     8-bit colour
    DIR/SUBSET/NNNN_depth.png   16-bit depth in millimetres, 0 = no return (as a Kinect's)
    DIR/SUBSET/NNNN_label.png   16-bit render labels (garment k: 100 + k; see the JSON)

``annotations.json`` holds the format and version, the subset, the seed, the camera's
intrinsics, and per image its files, the garments (name, kind, render label, whether it has
a collar), the collars (``box_px`` = [row0, row1, col0, col1], half-open pixels, and
``visible_px``), ``X_WC`` (the camera pose, 4 × 4), the drawn camera and light parameters,
the drop seed and order, and the render time. Image k of a subset is a pure function of
(seed, subset, k): the same seed gives the same images and boxes, and an interrupted run
resumes where it stopped.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from pydrake.geometry import LightParameter, MakeRenderEngineVtk, RenderEngineVtkParams, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context, Diagram
from scipy import ndimage
from scipy.spatial import cKDTree
from tqdm import tqdm

from stations.cameras import camera_info
from stations.cloth_setup import default_collider_poses
from stations.depth_noise import apply_depth_noise
from stations.scenario import GarmentConfig, Scenario, load_scenario, scenario_file
from stations.station import depth_noise_params, hold_default_commands, make_station, station_plant
from systems.camera import CameraIntrinsics
from systems.cloth.cloth_system import CLOTH_LABEL_BASE, ClothSystem
from systems.cloth.garments import GARMENTS
from systems.cloth.mesh import Part
from systems.cloth.scene_graph_colliders import colliders_from_scene_graph
from systems.cloth.scenes import Scene, drop_on_table
from systems.collar.train import CollarSample
from systems.grasp.cloud import depth_to_points

FORMAT = "laundry_station.collar_dataset"
VERSION = 1
SUBSETS = ("blue_polo", "others", "mixed")
SUBSET_CHOICES = (*SUBSETS, "all")
CAMERA = "table_camera"
BLUE_POLO = "polo"
OTHER_POLOS = ("polo_red", "polo_white", "polo_green_small", "polo_yellow_large")
MIXED_PILES = (
    ("polo", "t_shirt", "towel"),
    ("polo", "polo_red", "hand_towel"),
    ("polo", "skirt", "polo_white"),
    ("polo", "trousers"),
    ("polo", "t_shirt", "polo_green_small", "hand_towel"),
    ("polo", "towel", "skirt"),
)
MIN_VISIBLE_PX = 300  # a collar with fewer visible pixels is not annotated
MIN_BOX_SIDE_PX = 16  # ... nor one whose box is thinner than this
MAX_ATTEMPTS = 5  # crumples drawn per image before giving up on a visible collar
CAMERA_HEIGHT_M = (0.85, 1.2)  # above the table top (the Kinect's range starts at 0.8 m)
CAMERA_TILT_DEG = (0.0, 20.0)  # from the vertical
TARGET_JITTER_M = 0.05
GARMENT_SPREAD_M = 0.08  # the drop's centre, ± this from the table's centre each way
DEPTH_FORMAT = "16-bit PNG, millimetres, 0 = no return"
LABEL_FORMAT = "16-bit PNG of render labels; garment k of the image has 100 + k"
BOX_FORMAT = "[row0, row1, col0, col1], half-open pixels"
BOX_SOURCE = ("label image + particle labels: pixels of a polo's render label whose surface "
              "point (ideal depth) is nearest to a Part.COLLAR particle of that polo")
_SUBSET_ID = {name: k for k, name in enumerate(SUBSETS)}
_STATIONS_KEPT = 6  # the mixed piles, so that cycling through them does not rebuild


# --- drawing one image's set-up -----------------------------------------------------------


def look_at(p_WC: Sequence[float], target_W: Sequence[float], roll_rad: float
            ) -> RigidTransform:
    """The pose of a camera at ``p_WC`` whose optical axis (+z, Drake's camera convention:
    +x right, +y down in the image) points at ``target_W``, turned by ``roll_rad`` about that
    axis (0: the image's up direction is the world's +x as seen from above)."""
    p = np.asarray(p_WC, dtype=float)
    z = np.asarray(target_W, dtype=float) - p
    z /= np.linalg.norm(z)
    ref = np.array([-1.0, 0.0, 0.0])  # image +y (down) toward world −x
    if abs(ref @ z) > 0.95:
        ref = np.array([0.0, 1.0, 0.0])
    y0 = ref - (ref @ z) * z
    y0 /= np.linalg.norm(y0)
    x0 = np.cross(y0, z)
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    x = c * x0 + s * y0
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), p)


@dataclass(frozen=True)
class ImagePlan:
    """What image k of a subset shows, drawn from its own seed (JSON-able parts only)."""

    subset: str
    index: int
    seed: int
    garments: tuple[str, ...]  # library names, in the cloth model's order
    drop_order: tuple[int, ...]  # which garment lands first, second, ...
    drop_seeds: tuple[int, ...]  # one per attempt
    center_xy_m: tuple[float, float]
    camera: dict
    lights: tuple[dict, ...]

    @property
    def image_seed(self) -> list[int]:
        return [self.seed, _SUBSET_ID[self.subset], self.index]


def plan_image(subset: str, index: int, seed: int, table_top_W: Sequence[float]) -> ImagePlan:
    """The garments, drop, camera and lights of image ``index`` of ``subset`` (a pure
    function of its arguments)."""
    if subset not in SUBSETS:
        raise ValueError(f"subset must be one of {SUBSETS}, got {subset!r}")
    rng = np.random.default_rng([seed, _SUBSET_ID[subset], index])
    if subset == "blue_polo":
        garments: tuple[str, ...] = (BLUE_POLO,)
    elif subset == "others":
        garments = (OTHER_POLOS[int(rng.integers(len(OTHER_POLOS)))],)
    else:
        garments = MIXED_PILES[int(rng.integers(len(MIXED_PILES)))]
    order = tuple(int(k) for k in rng.permutation(len(garments)))
    drop_seeds = tuple(int(s) for s in rng.integers(0, 2**31 - 1, size=MAX_ATTEMPTS))
    top = np.asarray(table_top_W, dtype=float)
    centre = top[:2] + rng.uniform(-GARMENT_SPREAD_M, GARMENT_SPREAD_M, size=2)
    height = float(rng.uniform(*CAMERA_HEIGHT_M))
    tilt = float(rng.uniform(*CAMERA_TILT_DEG))
    azimuth = float(rng.uniform(-180.0, 180.0))
    roll = float(rng.uniform(-180.0, 180.0))
    target = np.array([*(centre + rng.uniform(-TARGET_JITTER_M, TARGET_JITTER_M, size=2)),
                       top[2]])
    camera = {"height_above_table_m": height, "tilt_deg": tilt, "azimuth_deg": azimuth,
              "roll_deg": roll, "target_W": target.tolist()}
    elevation = math.radians(rng.uniform(35.0, 90.0))
    light_azimuth = rng.uniform(-math.pi, math.pi)
    towards = [math.cos(elevation) * math.cos(light_azimuth),
               math.cos(elevation) * math.sin(light_azimuth), math.sin(elevation)]
    tint = rng.uniform(-1.0, 1.0)  # < 0 cool, > 0 warm
    colour = [1.0, 1.0 - 0.05 * abs(tint), 1.0 - 0.12 * max(tint, 0.0)] if tint > 0 else \
        [1.0 - 0.12 * abs(tint), 1.0 - 0.05 * abs(tint), 1.0]
    lights = (
        {"type": "directional", "frame": "world", "direction": [-v for v in towards],
         "intensity": float(rng.uniform(0.55, 1.0)), "color": colour},
        {"type": "directional", "frame": "camera", "direction": [0.0, 0.0, 1.0],
         "intensity": float(rng.uniform(0.15, 0.45)), "color": [1.0, 1.0, 1.0]},
    )
    return ImagePlan(subset, index, seed, garments, order, drop_seeds,
                     (float(centre[0]), float(centre[1])), camera, lights)


def camera_pose(plan: ImagePlan) -> RigidTransform:
    """X_WC of the plan's camera: ``height`` above the table top (measured along the
    vertical), tilted by ``tilt`` toward ``azimuth``, looking at ``target``."""
    c = plan.camera
    target = np.asarray(c["target_W"], dtype=float)
    tilt, az = math.radians(c["tilt_deg"]), math.radians(c["azimuth_deg"])
    h = c["height_above_table_m"]
    offset = np.array([math.tan(tilt) * math.cos(az), math.tan(tilt) * math.sin(az), 1.0]) * h
    return look_at(target + offset, target, math.radians(c["roll_deg"]))


def render_engine_params(lights: Sequence[dict]) -> RenderEngineVtkParams:
    """VTK render-engine parameters with the plan's lights."""
    return RenderEngineVtkParams(lights=[
        LightParameter(type=d["type"], frame=d["frame"], direction=d["direction"],
                       intensity=d["intensity"], color=Rgba(*d["color"], 1.0))
        for d in lights])


# --- the renderer -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RenderedImage:
    """One rendered image with what its annotation needs: ``rgb`` (H, W, 3) uint8,
    ``depth`` (H, W) float32 m, noisy (NaN = no return), ``depth_ideal``, ``label`` (H, W)
    int (render labels), ``X_WC`` (4, 4), the camera's intrinsics, and the cloth scene
    (model and settled particle positions)."""

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    depth_ideal: NDArray[np.float32]
    label: NDArray[np.int32]
    X_WC: NDArray[np.float64]
    intrinsics: CameraIntrinsics
    scene: Scene


class _Station:
    """One built station holding a given list of garments, ready to render any drop."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.diagram: Diagram = make_station(scenario)
        self.plant = station_plant(self.diagram)
        self.scene_graph = self.diagram.GetSubsystemByName("scene_graph")
        self.cloth: ClothSystem = self.diagram.GetSubsystemByName("cloth")
        config = scenario.cameras[CAMERA]
        if (config.X_PB.base_frame or "world") not in ("world", "WorldModelInstance::world"):
            raise ValueError(f"{CAMERA} must be fixed to the world (X_PB.base_frame: world)")
        self.renderer_name = config.renderer_name
        self.sensor = self.diagram.GetSubsystemByName(f"rgbd_sensor_{CAMERA}")
        self.intrinsics = CameraIntrinsics.from_camera_info(camera_info(config))
        self.noise = depth_noise_params(scenario.depth_noise.get(CAMERA))
        ids = colliders_from_scene_graph(self.scene_graph.model_inspector())
        self.colliders = ids.colliders
        self.X_WS = default_collider_poses(self.plant, self.scene_graph, ids.geometry_ids)

    def context(self, positions: NDArray[np.float64], X_WC: RigidTransform,
                lights: Sequence[dict]) -> Context:
        ctx = self.diagram.CreateDefaultContext()
        hold_default_commands(self.diagram, ctx)
        sg_ctx = self.scene_graph.GetMyMutableContextFromRoot(ctx)
        self.scene_graph.RemoveRenderer(sg_ctx, self.renderer_name)
        self.scene_graph.AddRenderer(sg_ctx, self.renderer_name,
                                     MakeRenderEngineVtk(render_engine_params(lights)))
        self.sensor.SetX_PB(self.sensor.GetMyMutableContextFromRoot(ctx), X_WC)
        n = self.cloth.model.n_particles
        self.cloth.GetMyMutableContextFromRoot(ctx).SetDiscreteState(
            0, np.concatenate([np.asarray(positions, float).ravel(), np.zeros(3 * n)]))
        return ctx

    def render(self, ctx: Context, rng: np.random.Generator
               ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """rgb, noisy depth, ideal depth, labels, X_WC of the camera in ``ctx``."""
        sc = self.sensor.GetMyContextFromRoot(ctx)
        rgb = np.array(self.sensor.color_image_output_port().Eval(sc).data[:, :, :3])
        ideal = np.array(self.sensor.depth_image_32F_output_port().Eval(sc).data[:, :, 0])
        label = np.array(self.sensor.label_image_output_port().Eval(sc).data[:, :, 0],
                         dtype=np.int32)
        X_WC = self.sensor.body_pose_in_world_output_port().Eval(sc).GetAsMatrix4()
        depth = ideal.copy()
        if self.noise is not None:
            depth = apply_depth_noise(ideal.astype(np.float32), self.intrinsics, self.noise,
                                      rng)
        depth = np.where(np.isfinite(depth) & (depth > 0), depth, np.nan).astype(np.float32)
        return rgb, depth, ideal.astype(np.float32), label, X_WC


class CollarScenes:
    """Renders the images of :func:`plan_image` through the collars station.

    The station is built once per list of garments (a few are kept): one garment starts on
    the table (placement ``table``), several in the hidden basket of the ``pile`` scenario
    (the station's only multi-garment placement); in both cases that start is replaced by
    the image's drop before rendering.
    """

    def __init__(self, seed: int = 0, scenario_path: Path | None = None) -> None:
        self.seed = int(seed)
        self.scenario_path = Path(scenario_path or scenario_file("collars"))
        self._stations: OrderedDict[tuple[str, ...], _Station] = OrderedDict()
        probe = load_scenario(filename=self.scenario_path, scenario_name="default")
        if CAMERA not in probe.cameras:
            raise ValueError(f"{self.scenario_path}: no camera named '{CAMERA}'")
        self.table_top_W = self._table_top(probe)

    @staticmethod
    def _table_top(scenario: Scenario) -> NDArray[np.float64]:
        from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
        from pydrake.multibody.plant import MultibodyPlant

        from stations.packages import make_parser

        plant = MultibodyPlant(0.0)
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                               make_parser(plant))
        plant.Finalize()
        if not plant.HasModelInstanceNamed("table"):
            raise ValueError("the collars scenario needs a model named 'table'")
        frame = plant.GetFrameByName("top_center", plant.GetModelInstanceByName("table"))
        return frame.CalcPoseInWorld(plant.CreateDefaultContext()).translation()

    def station(self, garments: tuple[str, ...]) -> _Station:
        if garments in self._stations:
            self._stations.move_to_end(garments)
            return self._stations[garments]
        for name in garments:
            if name not in GARMENTS:
                raise ValueError(f"unknown garment '{name}'")
        single = len(garments) == 1
        scenario = load_scenario(filename=self.scenario_path,
                                 scenario_name="default" if single else "pile")
        placement = "table" if single else "basket"
        scenario = replace(scenario, random_seed=self.seed,
                           garments=[GarmentConfig(kind=g, placement=placement)
                                     for g in garments])
        station = _Station(scenario)
        self._stations[garments] = station
        while len(self._stations) > _STATIONS_KEPT:
            self._stations.popitem(last=False)
        return station

    def render(self, plan: ImagePlan, attempt: int = 0) -> RenderedImage:
        """The plan's garments dropped with its ``attempt``-th drop seed, rendered."""
        station = self.station(plan.garments)
        specs = [GARMENTS[g] for g in plan.garments]
        scene = drop_on_table(specs, station.colliders, station.X_WS, float(self.table_top_W[2]),
                              plan.center_xy_m, seed=plan.drop_seeds[attempt],
                              drop_order=plan.drop_order)
        X_WC = camera_pose(plan)
        ctx = station.context(scene.state.positions, X_WC, plan.lights)
        rng = np.random.default_rng([*plan.image_seed, attempt, 1])
        rgb, depth, ideal, label, X = station.render(ctx, rng)
        return RenderedImage(rgb, depth, ideal, label, X, station.intrinsics, scene)


# --- annotation ---------------------------------------------------------------------------


def collar_pixels(image: RenderedImage, garment: int) -> NDArray[np.bool_]:
    """(H, W) mask of garment ``garment``'s visible collar: its render label, and the
    surface point under the pixel nearest to one of its ``Part.COLLAR`` particles."""
    model = image.scene.model
    on = image.label == CLOTH_LABEL_BASE + garment
    ok = on & np.isfinite(image.depth_ideal) & (image.depth_ideal > 0)
    out = np.zeros(image.label.shape, bool)
    if not ok.any():
        return out
    sl = model.garment_slice(garment)
    part = model.mesh.part[sl]
    if not (part == Part.COLLAR).any():
        return out
    points_C = depth_to_points(np.where(ok, image.depth_ideal, np.nan), image.intrinsics)[ok]
    X = image.X_WC
    points_W = points_C @ X[:3, :3].T + X[:3, 3]
    positions = image.scene.state.positions[sl]
    dist, nearest = cKDTree(positions).query(points_W)
    reach = 1.5 * model.spacing_m + float(model.thickness[sl].max())
    collar = (part[nearest] == Part.COLLAR) & (dist < reach)
    out[ok] = collar
    return out


def annotate(image: RenderedImage) -> list[dict]:
    """The visible collars of every polo in the image: ``garment``, ``name``, ``box_px``,
    ``visible_px`` (see the module docstring)."""
    collars = []
    model = image.scene.model
    for k, spec in enumerate(model.garments):
        if spec.kind != "polo":
            continue
        mask = collar_pixels(image, k)
        mask = ndimage.binary_opening(mask, np.ones((3, 3), bool))  # stray single pixels
        n = int(mask.sum())
        if n < MIN_VISIBLE_PX:
            continue
        rows, cols = np.nonzero(mask)
        box = [int(rows.min()), int(rows.max()) + 1, int(cols.min()), int(cols.max()) + 1]
        if min(box[1] - box[0], box[3] - box[2]) < MIN_BOX_SIDE_PX:
            continue
        collars.append({"garment": k, "name": spec.name, "box_px": box, "visible_px": n})
    return collars


# --- the dataset on disk ------------------------------------------------------------------


def _intrinsics_json(k: CameraIntrinsics) -> dict:
    return {"width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy, "cx": k.cx,
            "cy": k.cy}


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    tmp.replace(path)


def _depth_png(depth_m: NDArray) -> NDArray[np.uint16]:
    mm = np.where(np.isfinite(depth_m), np.round(np.asarray(depth_m, float) * 1000.0), 0.0)
    return np.clip(mm, 0, 65535).astype(np.uint16)


def generate_subset(scenes: CollarScenes, out: Path, subset: str, images: int, seed: int,
                    progress: Callable[[int, int], None] | None = None) -> dict:
    """Renders images 0 … ``images`` − 1 of ``subset`` into ``out`` (skipping those already
    there from the same seed) and writes ``annotations.json``; returns it."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "annotations.json"
    done: dict[int, dict] = {}
    if path.exists():
        old = json.loads(path.read_text())
        if old.get("format") == FORMAT and old.get("version") == VERSION and \
                old.get("seed") == seed and old.get("subset") == subset:
            done = {r["index"]: r for r in old.get("images", [])
                    if all((out / r[f]).is_file() for f in ("rgb", "depth", "label"))}
    intrinsics = None
    data = {"format": FORMAT, "version": VERSION, "subset": subset, "seed": seed,
            "camera": CAMERA, "scenario_file": str(scenes.scenario_path),
            "depth_format": DEPTH_FORMAT, "label_format": LABEL_FORMAT,
            "box_format": BOX_FORMAT, "box_source": BOX_SOURCE,
            "min_visible_px": MIN_VISIBLE_PX, "intrinsics": None, "images": []}
    for i in range(images):
        if i in done:
            data["images"].append(done[i])
        else:
            data["images"].append(_generate_image(scenes, out, subset, i, seed))
        intrinsics = intrinsics or data["images"][-1]["intrinsics"]
        data["intrinsics"] = intrinsics
        data["images"].sort(key=lambda r: r["index"])
        _write_json(path, data)
        if progress is not None:
            progress(i + 1, images)
    return data


def _generate_image(scenes: CollarScenes, out: Path, subset: str, index: int, seed: int
                    ) -> dict:
    t0 = time.perf_counter()
    plan = plan_image(subset, index, seed, scenes.table_top_W)
    last, failure = None, None
    for attempt in range(MAX_ATTEMPTS):
        try:
            image = scenes.render(plan, attempt)
        except ValueError as err:  # no drop clear of the station: draw the next crumple
            failure = err
            continue
        last = attempt, image, annotate(image)
        if last[2]:
            break
    if last is None:
        raise ValueError(f"{subset} image {index}: no drop in {MAX_ATTEMPTS} attempts "
                         f"({failure})")
    attempt, image, collars = last
    stem = f"{index:04d}"
    files = {"rgb": f"{stem}_rgb.png", "depth": f"{stem}_depth.png",
             "label": f"{stem}_label.png"}
    cv2.imwrite(str(out / files["rgb"]), cv2.cvtColor(image.rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(out / files["depth"]), _depth_png(image.depth))
    cv2.imwrite(str(out / files["label"]), np.clip(image.label, 0, 65535).astype(np.uint16))
    model = image.scene.model
    return {
        "index": index, **files, "image_seed": plan.image_seed, "attempts": attempt + 1,
        "drop_seed": plan.drop_seeds[attempt], "drop_order": list(plan.drop_order),
        "garments": [{"index": k, "name": g.name, "kind": g.kind,
                      "render_label": CLOTH_LABEL_BASE + k, "has_collar": g.kind == "polo"}
                     for k, g in enumerate(model.garments)],
        "collars": collars, "X_WC": np.asarray(image.X_WC).tolist(),
        "intrinsics": _intrinsics_json(image.intrinsics), "camera": plan.camera,
        "lights": list(plan.lights), "render_time_s": round(time.perf_counter() - t0, 3),
    }


def generate_collars(out: Path, images: int, seed: int = 0, subset: str = "all", *,
                     progress: bool = True) -> dict:
    """``laundry dataset collars``: ``images`` images of each requested subset (``all``: the
    three) under ``out/SUBSET/``; returns a summary (images, annotated collars, seconds per
    image)."""
    if subset not in SUBSET_CHOICES:
        raise ValueError(f"--subset {subset!r}: must be one of {', '.join(SUBSET_CHOICES)}")
    if isinstance(images, bool) or not isinstance(images, int) or images < 1:
        raise ValueError(f"--images {images!r}: must be at least 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"--seed {seed!r}: must be a non-negative integer")
    subsets = SUBSETS if subset == "all" else (subset,)
    scenes = CollarScenes(seed)
    summary: dict = {"dataset": "collars", "out": str(out), "seed": seed, "subsets": {}}
    t0 = time.perf_counter()
    show = progress and sys.stderr.isatty()
    for name in subsets:
        bar = tqdm(total=images, desc=name, unit="image", disable=not show, leave=False)
        data = generate_subset(scenes, Path(out) / name, name, images, seed,
                               progress=lambda done, total, b=bar: b.update(done - b.n))
        bar.close()
        times = [r["render_time_s"] for r in data["images"]]
        summary["subsets"][name] = {
            "images": len(data["images"]),
            "collars": sum(len(r["collars"]) for r in data["images"]),
            "images_without_collar": sum(not r["collars"] for r in data["images"]),
            "mean_render_time_s": round(float(np.mean(times)), 3),
        }
    summary["wall_time_s"] = round(time.perf_counter() - t0, 2)
    return summary


# --- reading it back ----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class DatasetImage:
    """One image of a collar dataset on disk (see the module docstring)."""

    folder: Path
    record: dict
    intrinsics: CameraIntrinsics
    subset: str

    @property
    def index(self) -> int:
        return int(self.record["index"])

    @property
    def boxes(self) -> NDArray[np.int64]:
        """(n, 4) annotated collar boxes [row0, row1, col0, col1]."""
        return np.array([c["box_px"] for c in self.record["collars"]],
                        dtype=np.int64).reshape(-1, 4)

    @property
    def X_WC(self) -> NDArray[np.float64]:
        return np.asarray(self.record["X_WC"], dtype=np.float64)

    def _read(self, key: str, flags: int) -> NDArray:
        path = self.folder / self.record[key]
        image = cv2.imread(str(path), flags)
        if image is None:
            raise ValueError(f"{path}: missing or unreadable image")
        return image

    def rgb(self) -> NDArray[np.uint8]:
        return cv2.cvtColor(self._read("rgb", cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)

    def depth_m(self) -> NDArray[np.float64]:
        """Depth [m], NaN where the PNG has 0."""
        mm = self._read("depth", cv2.IMREAD_ANYDEPTH)
        if mm.dtype != np.uint16:
            raise ValueError(f"{self.folder / self.record['depth']}: expected 16-bit depth")
        return np.where(mm > 0, mm.astype(np.float64) / 1000.0, np.nan)

    def label(self) -> NDArray[np.int32]:
        return self._read("label", cv2.IMREAD_ANYDEPTH).astype(np.int32)

    def cloth_mask(self) -> NDArray[np.bool_]:
        """Pixels of any garment (the paper's segmented cloth, §II), from the labels."""
        labels = self.label()
        garments = [g["render_label"] for g in self.record["garments"]]
        return np.isin(labels, garments)

    def sample(self, with_mask: bool = False) -> CollarSample:
        """The detector's training sample (rgb, depth [m], boxes[, cloth mask])."""
        return CollarSample(self.rgb(), self.depth_m(), self.boxes,
                            self.cloth_mask() if with_mask else None)


def _read_subset(folder: Path) -> list[DatasetImage]:
    path = folder / "annotations.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ValueError(f"{path}: unreadable annotations ({err})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{path}: not a collar dataset (format {data.get('format')!r})"
                         if isinstance(data, dict) else f"{path}: not a collar dataset")
    if data.get("version") != VERSION:
        raise ValueError(f"{path}: dataset version {data.get('version')!r}, this code reads "
                         f"{VERSION}")
    try:
        k = CameraIntrinsics(**data["intrinsics"])
        images = [DatasetImage(folder, r, k, str(data["subset"])) for r in data["images"]]
        for im in images:
            _ = im.boxes, im.X_WC, [im.record[f] for f in ("rgb", "depth", "label")]
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{path}: malformed annotations ({err!r})") from None
    return images


def load_collar_dataset(path: str | Path, subsets: Sequence[str] | None = None
                        ) -> dict[str, list[DatasetImage]]:
    """The images of a dataset written by :func:`generate_collars`, by subset: ``path`` is
    one subset's folder (with ``annotations.json``) or the folder above the subsets.

    Raises:
        ValueError: no dataset there, a malformed annotation file, or a requested subset
            missing (the message names the path).
    """
    path = Path(path)
    if not path.is_dir():
        raise ValueError(f"--data {path}: no such folder")
    if (path / "annotations.json").is_file():
        images = _read_subset(path)
        found = {images[0].subset if images else path.name: images}
    else:
        found = {name: _read_subset(path / name) for name in SUBSETS
                 if (path / name / "annotations.json").is_file()}
    if not found:
        raise ValueError(f"--data {path}: no collar dataset (no annotations.json in it or in "
                         f"{'/'.join(SUBSETS)} below it)")
    if subsets is not None:
        missing = [s for s in subsets if s not in found]
        if missing:
            raise ValueError(f"--data {path}: no subset {', '.join(missing)} (has "
                             f"{', '.join(found)})")
        found = {s: found[s] for s in subsets}
    return found


def iter_images(dataset: dict[str, list[DatasetImage]]) -> Iterator[DatasetImage]:
    for images in dataset.values():
        yield from images


# --- training -----------------------------------------------------------------------------


def dataset_focal_px(images: Sequence[DatasetImage]) -> float:
    """The one focal length [px] of a dataset's camera (the detector's
    ``FeatureParams.focal_px``).

    Raises:
        ValueError: images of cameras with different focal lengths, or fx ≠ fy.
    """
    focals = {(im.intrinsics.fx, im.intrinsics.fy) for im in images}
    if len(focals) != 1:
        raise ValueError(f"the images come from cameras of different focal lengths {focals}")
    fx, fy = focals.pop()
    if abs(fx - fy) > 0.01 * fx:
        raise ValueError(f"the dataset's camera has fx = {fx:g} ≠ fy = {fy:g} px; the "
                         "detector assumes square pixels")
    return float(fx)


def training_images(dataset: dict[str, list[DatasetImage]], subset: str | None
                    ) -> tuple[list[DatasetImage], list[str]]:
    """The images to train on: ``subset``'s, else the blue polo's (the paper trains on it
    alone, §III) when the dataset has them, else every image."""
    if subset is not None:
        if subset not in dataset:
            raise ValueError(f"--subset {subset}: the dataset has {', '.join(dataset)}")
        names = [subset]
    elif "blue_polo" in dataset:
        names = ["blue_polo"]
    else:
        names = list(dataset)
    return [im for n in names for im in dataset[n]], names


def train_collars(data: Path, out: Path, *, feature_set: str = "both", sift_words: int = 128,
                  gdh_words: int = 32, subset: str | None = None, cloth_mask: bool = False,
                  seed: int = 0, progress: bool = True) -> dict:
    """``laundry train collars``: trains the detector (Ramisa §II-A–C) on a dataset of
    :func:`generate_collars` and writes the model file; returns a one-line summary.

    The features' focal length is the dataset camera's. With ``cloth_mask`` the detector
    sees only the cloth (the paper's segmented garment, from the dataset's labels): its
    users must then pass a cloth mask at detection too (recorded in the model's info).
    """
    from systems.collar import (
        FEATURE_SETS,
        CollarParams,
        FeatureParams,
        TrainingParams,
        save_model,
        train_collar_detector,
    )

    if feature_set not in FEATURE_SETS:
        raise ValueError(f"--feature-set {feature_set!r}: must be one of {', '.join(FEATURE_SETS)}")
    for name, value in (("--sift-words", sift_words), ("--gdh-words", gdh_words)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 2:
            raise ValueError(f"{name} {value!r}: must be an integer ≥ 2")
    dataset = load_collar_dataset(data)
    images, names = training_images(dataset, subset)
    if not any(len(im.boxes) for im in images):
        raise ValueError(f"--data {data}: no annotated collar in {', '.join(names)}")
    params = CollarParams(
        features=FeatureParams(focal_px=dataset_focal_px(images)),
        training=TrainingParams(feature_set=feature_set, sift_vocabulary_size=sift_words,
                                gdh_vocabulary_size=gdh_words))
    t0 = time.perf_counter()
    show = progress and sys.stderr.isatty()
    bar = tqdm(total=len(images), desc="features", unit="image", disable=not show, leave=False)
    model = train_collar_detector((im.sample(cloth_mask) for im in images), params,
                                  np.random.default_rng(seed),
                                  progress=lambda _s, done, _t: bar.update(done - bar.n))
    bar.close()
    wall = time.perf_counter() - t0
    model = replace(model, info={**model.info, "dataset": str(data), "subsets": names,
                                 "cloth_mask": bool(cloth_mask), "seed": seed})
    path = save_model(out, model)
    words = {"sift": sift_words, "gdh": gdh_words}
    return {"model": str(path), "feature_set": feature_set,
            "words": {k: words[k] for k in model.kinds}, "subsets": names,
            "images": model.info["images"], "positives": model.info["positives"],
            "negatives": model.info["negatives"],
            "support_vectors": model.info["support_vectors"], "cloth_mask": bool(cloth_mask),
            "logistic_C": model.logistic.C, "svm_C": model.svm.C,
            "train_time_s": round(wall, 2)}

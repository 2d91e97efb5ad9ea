"""Scenarios: the typed description of one station, loaded from YAML.

A scenario follows Drake's ``examples/hardware_sim/hardware_sim.py``: simulation and plant
settings, Drake ``ModelDirective``\\ s, one driver per actuated model instance, cameras,
LCM buses and visualisation; plus what this project adds (force/torque sensors, depth noise,
garments). Files live in ``models/scenarios/*.scenarios.yaml``; each is a map of named
scenarios that share pieces through YAML anchors.

Loading is strict: an unknown key, a value of the wrong type, a missing scenario name or a
model file that does not exist raises :class:`ScenarioError` naming the file and the key.
"""


import dataclasses as dc
import math
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed
from pydrake.lcm import DrakeLcmParams
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.sensors import CameraConfig
from pydrake.visualization import VisualizationConfig

from stations.depth_noise import DepthNoiseParams
from stations.drivers import GripperDriver, JointPositionDriver
from stations.packages import resolve_package_url
from systems.cloth.garments import GARMENTS
from systems.cloth.grasp import GripperGeometry

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "models" / "scenarios"


class ScenarioError(ValueError):
    """A scenario file or text that cannot be turned into a station."""


@dc.dataclass
class ForceTorqueSensorConfig:
    """A 6-axis force/torque sensor at a weld between two bodies.

    The station reads Drake's reaction forces at the weld whose child frame is
    ``child_frame`` and exports them as ``{name}.wrench`` (see ``stations.wrench``).
    """

    child_frame: str = ""  # "model::frame" on the tool side of the sensor


@dc.dataclass
class DepthNoiseConfig:
    """Depth noise between one simulated depth camera and its exported port."""

    sensor: str = "kinect_v2"  # kinect_v2 | asus_xtion | pico_flexx
    enabled: bool = True


PLACEMENTS = ("basket", "table", "crumpled", "board", "hanging", "drum", "door_rim", "floor")


@dc.dataclass
class GarmentConfig:
    """Garments of the scenario's cloth scene (see ``stations.cloth_setup``).

    ``kind`` names a garment of ``systems.cloth.garments.GARMENTS``; ``placement`` is one of
    ``PLACEMENTS``: ``basket``, ``table`` (laid flat), ``crumpled`` (dropped crumpled onto
    the table; several garments pile up), ``board``, ``hanging`` (held by a gripper's
    corner), or around the washer (one garment, the outcomes of a loading attempt for the
    inspections): ``drum`` (fully inside the drum), ``door_rim`` (hanging over the door's
    lower lip, part inside and part outside) and ``floor`` (fallen on the floor in front of
    the washer). ``folds`` (table, 0–2), ``wrinkles`` (board) and ``gripper`` (hanging: the
    gripper holding it by a corner) apply to their placement only.
    """

    kind: str = "towel"
    placement: str = "basket"
    count: int = 1
    folds: int = 0
    wrinkles: int = 0
    gripper: str = ""


@dc.dataclass
class ClothPinchConfig:
    """How one gripper's pads pinch cloth (``systems.cloth.grasp.GripperGeometry``).

    ``pad_clearance_m`` is the lowest height above the fingertips at which cloth is pinched:
    5 mm by default (pads that end short of a rounded fingertip); 0 for pads flush with flat
    fingertips, which pinch a top layer that the closing fingers gather from a folded garment
    lying on a table (the unfolding gripper).
    """

    pad_clearance_m: float = GripperGeometry.pad_clearance_m


@dc.dataclass
class Scenario:
    """Everything needed to build one station (simulated or hardware)."""

    random_seed: int = 0
    simulation_duration: float = math.inf
    simulator_config: SimulatorConfig = dc.field(
        default_factory=lambda: SimulatorConfig(
            max_step_size=0.01, use_error_control=False, accuracy=1.0e-2
        )
    )
    plant_config: MultibodyPlantConfig = dc.field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=0.002, discrete_contact_approximation="lagged", contact_model="point"
        )
    )
    directives: list[ModelDirective] = dc.field(default_factory=list)
    lcm_buses: dict[str, DrakeLcmParams] = dc.field(
        default_factory=lambda: {"default": DrakeLcmParams(lcm_url="memq://null")}
    )
    model_drivers: dict[str, typing.Union[JointPositionDriver, GripperDriver]] = dc.field(  # noqa: UP007
        default_factory=dict
    )
    cameras: dict[str, CameraConfig] = dc.field(default_factory=dict)
    force_torque_sensors: dict[str, ForceTorqueSensorConfig] = dc.field(default_factory=dict)
    depth_noise: dict[str, DepthNoiseConfig] = dc.field(default_factory=dict)
    garments: list[GarmentConfig] = dc.field(default_factory=list)
    cloth_pinch: dict[str, ClothPinchConfig] = dc.field(default_factory=dict)  # per gripper
    # The collar detector's model file (`laundry train collars`) that GraspSelector's
    # method "collar" loads in the tasks that grasp by the collar (collar-grasp).
    collar_model: str = ""
    cloth_time_step: float = 0.01  # s, period of the cloth model's update
    visualization: VisualizationConfig = dc.field(default_factory=VisualizationConfig)


def scenario_file(task: str) -> Path:
    """The bundled scenario file of a task (``washer_loading`` or ``washer-loading``)."""
    return SCENARIO_DIR / f"{task.replace('-', '_')}.scenarios.yaml"


def load_scenario(
    *,
    filename: str | Path | None = None,
    scenario_name: str | None = None,
    scenario_text: str = "{}",
) -> Scenario:
    """Loads the named scenario of ``filename``, then applies ``scenario_text`` on top.

    ``scenario_text`` is a YAML map of overrides (e.g. ``"{simulation_duration: 0.1}"``),
    as in Drake's ``hardware_sim.py``. Raises :class:`ScenarioError` naming the file and key.
    """
    result = Scenario()
    if filename is not None:
        path = Path(filename)
        if not path.is_file():
            raise ScenarioError(f"scenario file not found: {path}")
        if scenario_name is None:
            raise ScenarioError(f"{path}: no --scenario-name given")
        names = scenario_names(path)
        if scenario_name not in names:
            raise ScenarioError(
                f"{path}: no scenario named '{scenario_name}' (has: {', '.join(names)})"
            )
        result = _load(path.name, filename=str(path), child_name=scenario_name, defaults=result)
    result = _load("--scenario-text", data=scenario_text, defaults=result)
    where = f"{filename}:{scenario_name}" if filename is not None else "--scenario-text"
    validate_scenario(result, where)
    return result


def _load(where: str, **kwargs) -> Scenario:
    try:
        return yaml_load_typed(schema=Scenario, retain_map_defaults=True, **kwargs)
    except RuntimeError as e:  # Drake's YAML errors name the key; add the file.
        raise ScenarioError(f"{where}: {e}") from None


def scenario_names(path: Path) -> list[str]:
    """The named scenarios of a file: its top-level keys, less the ``_``-prefixed pieces."""
    import yaml

    node = yaml.compose(Path(path).read_text())  # nodes only: Drake's !Tags need no constructor
    if not isinstance(node, yaml.MappingNode):
        raise ScenarioError(f"{path}: expected a map of named scenarios at the top level")
    return [key.value for key, _ in node.value if not str(key.value).startswith("_")]


def validate_scenario(scenario: Scenario, where: str) -> None:
    """Checks what YAML typing cannot: model files exist, drivers and sensors name models."""
    model_names = set()
    for i, directive in enumerate(scenario.directives):
        if directive.add_model is not None:
            model_names.add(directive.add_model.name)
            url = directive.add_model.file
            try:
                resolve_package_url(url)
            except FileNotFoundError as e:
                raise ScenarioError(f"{where}: directives[{i}].add_model.file: {e}") from None
    for name in scenario.model_drivers:
        if name not in model_names:
            raise ScenarioError(
                f"{where}: model_drivers.{name}: no model named '{name}' in the directives"
            )
    for name, sensor in scenario.force_torque_sensors.items():
        model = sensor.child_frame.split("::")[0]
        if model not in model_names:
            raise ScenarioError(
                f"{where}: force_torque_sensors.{name}.child_frame: no model '{model}'"
            )
    for name, noise in scenario.depth_noise.items():
        if name not in scenario.cameras:
            raise ScenarioError(f"{where}: depth_noise.{name}: no camera named '{name}'")
        if noise.sensor not in DepthNoiseParams.SENSORS:
            raise ScenarioError(
                f"{where}: depth_noise.{name}.sensor: unknown sensor '{noise.sensor}' "
                f"(known: {', '.join(DepthNoiseParams.SENSORS)})"
            )
    for name, camera in scenario.cameras.items():
        if camera.name != name:
            raise ScenarioError(
                f"{where}: cameras.{name}.name is '{camera.name}'; it must equal the key"
            )
    for i, garment in enumerate(scenario.garments):
        if garment.kind not in GARMENTS:
            raise ScenarioError(f"{where}: garments[{i}].kind: unknown garment "
                                f"'{garment.kind}' (known: {', '.join(GARMENTS)})")
        if garment.placement not in PLACEMENTS:
            raise ScenarioError(f"{where}: garments[{i}].placement: unknown placement "
                                f"'{garment.placement}' (known: {', '.join(PLACEMENTS)})")
        if garment.count < 1:
            raise ScenarioError(f"{where}: garments[{i}].count must be >= 1, got {garment.count}")
    for name, pinch in scenario.cloth_pinch.items():
        if not isinstance(scenario.model_drivers.get(name), GripperDriver):
            raise ScenarioError(f"{where}: cloth_pinch.{name}: not a gripper of the scenario "
                                f"(no GripperDriver named '{name}' in model_drivers)")
        if not pinch.pad_clearance_m >= 0:
            raise ScenarioError(f"{where}: cloth_pinch.{name}.pad_clearance_m must be >= 0, "
                                f"got {pinch.pad_clearance_m}")
    if len({g.placement for g in scenario.garments}) > 1:
        raise ScenarioError(f"{where}: garments: all garments of a scenario share one placement")
    if not scenario.simulation_duration > 0:
        raise ScenarioError(f"{where}: simulation_duration must be > 0")

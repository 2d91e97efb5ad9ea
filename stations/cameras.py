"""Simulated RGB-D cameras from Drake ``CameraConfig``\\ s, with depth noise on the way out.

Drake's ``ApplyCameraConfig`` publishes images over LCM only; a station needs them as ports
(and needs the depth to pass through a noise model first), so the sensor is built here from
the same ``CameraConfig``: ``CameraConfig.MakeCameras()`` for the intrinsics and clipping,
Drake's ``RgbdSensor`` and its VTK render engine (headless).

The sensor renders on demand: an image is drawn when a consumer evaluates the port, and is
cached until the scene's poses change. The perception systems sample their inputs in their
own periodic events (the depth averager at the camera's ``fps``, the inspectors at their
update ticks, a task state machine when it perceives), so a frame is rendered only when one
is used. ``RgbdSensorDiscrete`` would render every camera at its ``fps`` whether or not any
system looks; in washer loading that was more than half an episode's wall time. The config's ``fps``
is still the real camera's frame rate: the hardware side publishes at it and the systems
that stream images sample at it.

Exported per camera ``{name}``: ``{name}.rgb_image`` (RGBA8U), ``{name}.depth_image``
(32F metres, NaN = no return when noise is on), ``{name}.label_image`` (16I) — each only if
the config enables it — and ``{name}.body_pose_in_world`` (X_WB of the camera body).
"""

from __future__ import annotations

from pydrake.geometry import MakeRenderEngineVtk, RenderEngineVtkParams, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraConfig, CameraInfo, RgbdSensor

from stations.depth_noise import DepthNoiseParams, DepthNoiseSystem


def frame_by_scoped_name(plant: MultibodyPlant, scoped_name: str):
    """The plant frame named ``"model::frame"``; ``""`` or ``"world"`` is the world frame."""
    if scoped_name in ("", "world", "WorldModelInstance::world"):
        return plant.world_frame()
    model, sep, frame = scoped_name.rpartition("::")
    if not sep:
        raise ValueError(f"frame name '{scoped_name}' must be 'model::frame'")
    if not plant.HasModelInstanceNamed(model):
        raise ValueError(f"frame '{scoped_name}': no model instance '{model}'")
    instance = plant.GetModelInstanceByName(model)
    if not plant.HasFrameNamed(frame, instance):
        raise ValueError(f"frame '{scoped_name}': model '{model}' has no frame '{frame}'")
    return plant.GetFrameByName(frame, instance)


def camera_pose_in_world(plant: MultibodyPlant, context, config: CameraConfig) -> RigidTransform:
    """X_WC of a camera config's sensor in the plant ``context`` (its mounting frame's pose
    composed with ``X_PB``), e.g. to project model geometry into its images."""
    return frame_by_scoped_name(plant, config.X_PB.base_frame or "").CalcPoseInWorld(
        context) @ config.X_PB.GetDeterministicValue()


def camera_info(config: CameraConfig) -> CameraInfo:
    """The pinhole intrinsics of a camera config (for perception on its images)."""
    color, _ = config.MakeCameras()
    return color.core().intrinsics()


def add_camera(
    builder: DiagramBuilder,
    config: CameraConfig,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    noise: DepthNoiseParams | None,
    seed: int,
) -> RgbdSensor:
    """Adds one camera and exports its ports; ``noise`` None means ideal depth."""
    if not scene_graph.HasRenderer(config.renderer_name):
        scene_graph.AddRenderer(config.renderer_name, MakeRenderEngineVtk(RenderEngineVtkParams()))
    color, depth = config.MakeCameras()
    X_PB = config.X_PB.GetDeterministicValue()
    parent = frame_by_scoped_name(plant, config.X_PB.base_frame or "")
    body_id = plant.GetBodyFrameIdOrThrow(parent.body().index())
    X_BodyB = parent.GetFixedPoseInBodyFrame() @ X_PB
    sensor = builder.AddNamedSystem(f"rgbd_sensor_{config.name}",
                                    RgbdSensor(body_id, X_BodyB, color, depth))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    name = config.name
    if config.rgb:
        builder.ExportOutput(sensor.color_image_output_port(), f"{name}.rgb_image")
    if config.depth:
        depth_port = sensor.depth_image_32F_output_port()
        if noise is not None and noise.enabled:
            info = color.core().intrinsics()
            noisy = builder.AddNamedSystem(
                f"depth_noise_{name}",
                DepthNoiseSystem(
                    info.width(), info.height(), info.focal_x(), info.focal_y(),
                    info.center_x(), info.center_y(), noise, seed,
                ),
            )
            builder.Connect(depth_port, noisy.get_input_port())
            depth_port = noisy.get_output_port()
        builder.ExportOutput(depth_port, f"{name}.depth_image")
    if config.label:
        builder.ExportOutput(sensor.label_image_output_port(), f"{name}.label_image")
    builder.ExportOutput(sensor.body_pose_in_world_output_port(), f"{name}.body_pose_in_world")
    return sensor

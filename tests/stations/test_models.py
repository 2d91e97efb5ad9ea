"""The ``laundry_station`` models: they parse, weigh what they should, have the named frames,
joints and actuators other code relies on, and their collision geometry does what the tasks
need (a ball really falls into the washer drum, the finger camera sees the lit panel, ...)."""

from __future__ import annotations

import dataclasses as dc
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import (
    AddContactMaterial,
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    HalfSpace,
    MakeRenderEngineVtk,
    ProximityProperties,
    RenderCameraCore,
    RenderEngineVtkParams,
    Role,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    CoulombFriction,
    MultibodyPlant,
)
from pydrake.multibody.tree import (
    JointIndex,
    PrismaticJoint,
    RevoluteJoint,
    SpatialInertia,
    WeldJoint,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

MODELS = Path(__file__).resolve().parents[2] / "models"


def _parser(plant: MultibodyPlant) -> Parser:
    parser = Parser(plant)
    parser.package_map().Add("laundry_station", str(MODELS))
    return parser


@dc.dataclass(frozen=True)
class Spec:
    path: str  # under models/
    model: str
    root: str  # frame welded to the world
    mass: float  # kg
    dofs: int
    actuators: int
    frames: tuple[str, ...]


SPECS = [
    Spec("arm/cobot_a0509.sdf", "cobot_a0509", "base_link", 21.0, 6, 6,
         ("base_link", "link1", "link2", "link3", "link4", "link5", "link6", "flange")),
    Spec("arm/cobot_a0912.sdf", "cobot_a0912", "base_link", 31.0, 6, 6,
         ("base_link", "link1", "link2", "link3", "link4", "link5", "link6", "flange")),
    Spec("grippers/parallel_gripper.sdf", "parallel_gripper", "mount", 1.0, 2, 2,
         ("body", "left_finger", "right_finger", "mount", "grasp_center")),
    Spec("grippers/tracing_gripper.sdf", "tracing_gripper", "mount", 0.8, 1, 1,
         ("body", "moving_finger", "mount", "grasp_center", "finger_camera")),
    Spec("grippers/hanging_gripper.sdf", "hanging_gripper", "mount", 0.9, 2, 2,
         ("body", "left_finger", "right_finger", "mount", "grasp_center")),
    Spec("grippers/fingertip_rotator.sdf", "fingertip_rotator", "mount", 0.4, 1, 1,
         ("base", "rotor", "mount", "tool_mount")),
    Spec("iron/iron.sdf", "iron", "ft_sensor", 1.5, 0, 0,
         ("iron_body", "ft_sensor", "soleplate")),
    Spec("scene/floor.sdf", "floor", "floor", 500.0, 0, 0, ("floor",)),
    Spec("scene/table.sdf", "table", "table", 30.0, 0, 0, ("table", "top_center")),
    Spec("scene/ironing_board.sdf", "ironing_board", "ironing_board", 8.0, 0, 0,
         ("ironing_board", "top_center")),
    Spec("scene/laundry_basket.sdf", "laundry_basket", "laundry_basket", 1.5, 0, 0,
         ("laundry_basket", "inner_floor_center")),
    Spec("scene/pedestal.sdf", "pedestal", "pedestal", 40.0, 0, 0, ("pedestal", "top_center")),
    Spec("scene/bin_stand.sdf", "bin_stand", "bin_stand", 12.0, 0, 0,
         ("bin_stand", "top_center")),
    Spec("washer/washer.sdf", "washer", "washer", 70.0, 0, 0,
         ("washer", "drum_opening_center", "drum_center", "apriltag")),
]
SPEC = {spec.model: spec for spec in SPECS}


@dc.dataclass
class Station:
    """One model welded to the world by its root frame, in a diagram with a scene graph."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    instance: object
    diagram: object
    context: object

    @property
    def plant_context(self):
        return self.plant.GetMyContextFromRoot(self.context)

    def frame(self, name: str):
        return self.plant.GetFrameByName(name, self.instance)

    def X_WF(self, name: str) -> RigidTransform:
        return self.frame(name).CalcPoseInWorld(self.plant_context)

    def set_q(self, q) -> None:
        self.plant.SetPositions(self.plant_context, self.instance, np.asarray(q, float))

    def distances(self, p_WQ) -> dict[str, float]:
        """Signed distance from p_WQ to the collision geometries, by name (the nearest of
        those sharing a name, e.g. both fingers' ``pad_collision``)."""
        query = self.scene_graph.get_query_output_port().Eval(
            self.scene_graph.GetMyContextFromRoot(self.context))
        inspector = query.inspector()
        result: dict[str, float] = {}
        for d in query.ComputeSignedDistanceToPoint(np.asarray(p_WQ, float), 10.0):
            name = inspector.GetName(d.id_G)
            result[name] = min(d.distance, result.get(name, math.inf))
        return result

    def clearance(self, p_WQ) -> float:
        return min(self.distances(p_WQ).values())


def load(model: str, *, camera=None) -> Station:
    spec = SPEC[model]
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    (instance,) = _parser(plant).AddModels(url=f"package://laundry_station/{spec.path}")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(spec.root, instance))
    plant.Finalize()
    if camera is not None:
        camera(builder, plant, scene_graph)
    diagram = builder.Build()
    return Station(plant, scene_graph, instance, diagram, diagram.CreateDefaultContext())


# ---------------------------------------------------------------------------------------------
# Every model.


def test_package_xml_names_the_package():
    text = (MODELS / "package.xml").read_text()
    assert "<name>laundry_station</name>" in text
    assert 'format="2"' in text


@pytest.mark.parametrize("spec", SPECS, ids=[s.model for s in SPECS])
def test_model_parses_with_expected_structure(spec: Spec):
    plant = MultibodyPlant(time_step=0.001)
    (instance,) = _parser(plant).AddModels(url=f"package://laundry_station/{spec.path}")
    assert plant.GetModelInstanceName(instance) == spec.model
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(spec.root, instance))
    plant.Finalize()
    assert plant.num_positions() == spec.dofs
    assert plant.num_actuators() == spec.actuators
    moving = [plant.get_joint(i) for i in map(JointIndex, range(plant.num_joints()))]
    moving = [j for j in moving if not isinstance(j, WeldJoint)]
    assert len(moving) == spec.dofs
    context = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(context, [instance]) == pytest.approx(spec.mass, rel=0.03)
    for name in spec.frames:
        assert plant.HasFrameNamed(name, instance), name
    for joint in moving:
        # Limits on position, velocity and effort; an actuator on every moving joint.
        assert np.all(np.isfinite(joint.position_lower_limits()))
        assert np.all(np.isfinite(joint.position_upper_limits()))
        assert np.all(joint.position_lower_limits() < joint.position_upper_limits())
        assert np.all(np.isfinite(joint.velocity_upper_limits()))
        assert np.all(joint.velocity_upper_limits() > 0)
        assert joint.can_rotate() or joint.can_translate()
    for i in plant.GetJointActuatorIndices(instance):
        actuator = plant.get_joint_actuator(i)
        assert 0 < actuator.effort_limit() < math.inf


@pytest.mark.parametrize("spec", SPECS, ids=[s.model for s in SPECS])
def test_bodies_have_valid_inertia_and_geometry(spec: Spec):
    station = load(spec.model)
    plant, inspector = station.plant, station.scene_graph.model_inspector()
    for index in plant.GetBodyIndices(station.instance):
        body = plant.get_body(index)
        M = body.default_spatial_inertia()
        assert isinstance(M, SpatialInertia)
        assert M.IsPhysicallyValid(), body.name()
        assert body.default_mass() > 0, body.name()
        moments = np.linalg.eigvalsh(M.Shift(M.get_com()).CalcRotationalInertia()
                                     .CopyToFullMatrix3())
        assert np.all(moments > 0), body.name()
        frame_id = plant.GetBodyFrameIdOrThrow(index)
        assert inspector.GetGeometries(frame_id, Role.kProximity), f"{body.name()}: collision"
        assert inspector.GetGeometries(frame_id, Role.kIllustration), f"{body.name()}: visual"
        assert inspector.GetGeometries(frame_id, Role.kPerception), f"{body.name()}: perception"


def test_generated_files_are_up_to_date(tmp_path):
    """The committed SDF files are what models/tools/generate_models.py writes."""
    path = MODELS / "tools" / "generate_models.py"
    spec = importlib.util.spec_from_file_location("laundry_generate_models", path)
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(path.parent))
    try:
        spec.loader.exec_module(module)
        texts = module.generate(tmp_path, tag=False)
    finally:
        sys.path.remove(str(path.parent))
    assert set(texts) == {s.path for s in SPECS}
    for rel, text in texts.items():
        assert (MODELS / rel).read_text() == text, f"{rel} is stale: re-run {path.name}"


# ---------------------------------------------------------------------------------------------
# Arm.


def test_arm_kinematics_limits_and_colour():
    station = load("cobot_a0509")
    plant = station.plant
    # q = 0: straight up; the flange surface 0.1555 + 0.409 + 0.367 + 0.124 m above the base.
    X = station.X_WF("flange")
    np.testing.assert_allclose(X.translation(), [0, 0, 1.0555], atol=1e-9)
    np.testing.assert_allclose(X.rotation().matrix(), np.eye(3), atol=1e-9)
    # Shoulder at 90 deg: the arm lies horizontal, 0.9 m reach from the shoulder axis.
    station.set_q([0, math.pi / 2, 0, 0, 0, 0])
    X = station.X_WF("flange")
    np.testing.assert_allclose(X.translation(), [0.9, 0, 0.1555], atol=1e-9)
    np.testing.assert_allclose(X.rotation().col(2), [1, 0, 0], atol=1e-9)
    expected = {  # axis (in the child frame, = model frame at q = 0), limit, velocity, effort
        "joint1": ([0, 0, 1], 2 * math.pi, 3.1, 190),
        "joint2": ([0, 1, 0], 3.05, 3.1, 190),
        "joint3": ([0, 1, 0], 2.6, 3.1, 100),
        "joint4": ([0, 0, 1], 2 * math.pi, 3.9, 30),
        "joint5": ([0, 1, 0], 2 * math.pi, 3.9, 30),
        "joint6": ([0, 0, 1], 2 * math.pi, 3.9, 30),
    }
    for name, (axis, limit, velocity, effort) in expected.items():
        joint = plant.GetJointByName(name, station.instance)
        assert isinstance(joint, RevoluteJoint)
        np.testing.assert_allclose(joint.revolute_axis(), axis, atol=1e-12)
        assert joint.position_lower_limits()[0] == pytest.approx(-limit)
        assert joint.position_upper_limits()[0] == pytest.approx(limit)
        assert joint.velocity_upper_limits()[0] == pytest.approx(velocity)
        assert joint.default_damping() == pytest.approx(0.1)
        actuator = plant.GetJointActuatorByName(name, station.instance)
        assert actuator.effort_limit() == pytest.approx(effort)
    # Arm links are orange (a browser test looks for this colour); collision never
    # between two arm links.
    inspector = station.scene_graph.model_inspector()
    ids = []
    for i in range(1, 7):
        frame_id = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(f"link{i}").index())
        for g in inspector.GetGeometries(frame_id, Role.kIllustration):
            rgba = inspector.GetIllustrationProperties(g).GetProperty("phong", "diffuse")
            np.testing.assert_allclose([rgba.r(), rgba.g(), rgba.b(), rgba.a()],
                                       [0.95, 0.45, 0.05, 1.0])
    for name in ("base_link", *[f"link{i}" for i in range(1, 7)]):
        frame_id = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(name).index())
        ids += inspector.GetGeometries(frame_id, Role.kProximity)
    for a in ids:
        for b in ids:
            if a != b:
                assert inspector.CollisionFiltered(a, b)


# ---------------------------------------------------------------------------------------------
# Grippers.


@pytest.mark.parametrize("model", ["parallel_gripper", "hanging_gripper"])
def test_parallel_gripper_wsg_convention(model: str):
    station = load(model)
    plant = station.plant
    left = plant.GetJointByName("left_finger_sliding_joint", station.instance)
    right = plant.GetJointByName("right_finger_sliding_joint", station.instance)
    assert isinstance(left, PrismaticJoint) and isinstance(right, PrismaticJoint)
    np.testing.assert_allclose(left.translation_axis(), [1, 0, 0])
    np.testing.assert_allclose(right.translation_axis(), [1, 0, 0])
    assert left.position_lower_limits()[0] == pytest.approx(-0.05)
    assert left.position_upper_limits()[0] == 0.0
    assert right.position_lower_limits()[0] == 0.0
    assert right.position_upper_limits()[0] == pytest.approx(0.05)
    aperture = right.position_upper_limits()[0] - left.position_lower_limits()[0]
    assert aperture >= 0.08
    assert aperture == pytest.approx(0.10)
    for joint in (left, right):
        actuator = plant.GetJointActuatorByName(joint.name(), station.instance)
        assert actuator.effort_limit() == pytest.approx(80.0)
    # Actuators in [left, right] order, as Drake's WSG controller expects.
    names = [plant.get_joint_actuator(i).name()
             for i in plant.GetJointActuatorIndices(station.instance)]
    assert names == ["left_finger_sliding_joint", "right_finger_sliding_joint"]
    # Mount at the back face: the whole gripper lies at z >= 0 of the mount.
    assert station.clearance([0, 0, -0.001]) > 0
    assert station.clearance([0, 0, 0.003]) < 0
    # Opened to width w, the pads sit at x = -+w/2 around grasp_center, which is free.
    station.set_q([-0.03, 0.03])
    X_WG = station.X_WF("grasp_center")
    p = X_WG.translation()
    np.testing.assert_allclose(X_WG.rotation().matrix(), np.eye(3), atol=1e-12)
    assert station.clearance(p) == pytest.approx(0.03, abs=1e-6)
    assert station.clearance(p + np.array([0.031, 0, 0])) < 0  # in the right pad
    assert station.clearance(p - np.array([0.031, 0, 0])) < 0  # in the left pad
    # Closed, the pads meet at grasp_center.
    station.set_q([0, 0])
    assert station.clearance(p) == pytest.approx(0.0, abs=1e-9)
    # Finger pads grip: high friction.
    inspector = station.scene_graph.model_inspector()
    frame_id = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName("left_finger").index())
    for g in inspector.GetGeometries(frame_id, Role.kProximity):
        friction = inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction")
        assert friction.dynamic_friction() == pytest.approx(1.0)
    a = inspector.GetGeometries(frame_id, Role.kProximity)[0]
    frame_id = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName("right_finger").index())
    b = inspector.GetGeometries(frame_id, Role.kProximity)[0]
    assert inspector.CollisionFiltered(a, b)


def test_the_longer_arm_reaches_1_2_m_with_the_same_joints():
    station = load("cobot_a0912")
    # q = 0: the flange 0.1555 + 0.567 + 0.509 + 0.124 m above the base.
    np.testing.assert_allclose(station.X_WF("flange").translation(), [0, 0, 1.3555],
                               atol=1e-9)
    station.set_q([0, math.pi / 2, 0, 0, 0, 0])
    np.testing.assert_allclose(station.X_WF("flange").translation(), [1.2, 0, 0.1555],
                               atol=1e-9)
    for name, effort in (("joint2", 346), ("joint3", 163), ("joint6", 50)):
        actuator = station.plant.GetJointActuatorByName(name, station.instance)
        assert actuator.effort_limit() == pytest.approx(effort)



def _finger_camera(builder, plant, scene_graph):
    """The contour_tracing scenario's finger camera: 640 x 480, 82.78 x 46.27 deg field."""
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    w, h = 640, 480
    fx = w / 2 / math.tan(math.radians(82.78) / 2)
    fy = h / 2 / math.tan(math.radians(46.27) / 2)
    core = RenderCameraCore("vtk", CameraInfo(w, h, fx, fy, (w - 1) / 2, (h - 1) / 2),
                            ClippingRange(0.005, 0.5), RigidTransform())
    frame = plant.GetFrameByName("finger_camera")
    sensor = builder.AddNamedSystem("finger_camera", RgbdSensor(
        plant.GetBodyFrameIdOrThrow(frame.body().index()), frame.GetFixedPoseInBodyFrame(),
        ColorRenderCamera(core, False), DepthRenderCamera(core, DepthRange(0.005, 0.5))))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())


def test_tracing_gripper_stroke_camera_and_panel():
    station = load("tracing_gripper", camera=_finger_camera)
    plant = station.plant
    joint = plant.GetJointByName("finger_sliding_joint", station.instance)
    assert isinstance(joint, PrismaticJoint)
    assert joint.position_lower_limits()[0] == 0.0
    assert joint.position_upper_limits()[0] == pytest.approx(0.033)
    actuator = plant.GetJointActuatorByName("finger_sliding_joint", station.instance)
    assert actuator.effort_limit() == pytest.approx(40.0)
    # Camera: Drake convention, optical axis +z toward the panel, 55 mm working distance.
    X_WC = station.X_WF("finger_camera")
    z_C = X_WC.rotation().col(2)
    p_C = X_WC.translation()
    panel = "tracing_gripper::backlight_panel_collision"
    assert station.distances(p_C)[panel] == pytest.approx(0.055, abs=1e-9)
    p_hit = p_C + 0.055 * z_C
    assert station.distances(p_hit)[panel] == pytest.approx(0.0, abs=1e-9)
    # The image's x runs along the 100 mm side of the panel, y along the 65 mm side.
    R_WB = station.X_WF("body").rotation()
    np.testing.assert_allclose(R_WB.inverse().multiply(X_WC.rotation()).matrix(),
                               [[0, 0, -1], [-1, 0, 0], [0, 1, 0]], atol=1e-9)
    # grasp_center (pinch point) is on the panel face; the moving pad closes onto it.
    p_G = station.X_WF("grasp_center").translation()
    np.testing.assert_allclose(p_G, p_hit, atol=1e-9)
    dx = np.array([0.0005, 0, 0])
    assert station.distances(p_G - dx)[panel] < 0
    assert station.distances(p_G + dx)["tracing_gripper::glass_pad_collision"] < 0
    station.set_q([0.033])
    d = station.distances(p_G + dx)
    assert d["tracing_gripper::glass_pad_collision"] == pytest.approx(0.0325, abs=1e-9)
    # Through the moving finger's glass pad the camera sees only the white panel, at both
    # ends of the stroke.
    sensor = station.diagram.GetSubsystemByName("finger_camera")
    for q in (0.0, 0.033):
        station.set_q([q])
        image = sensor.color_image_output_port().Eval(
            sensor.GetMyContextFromRoot(station.context)).data[:, :, :3]
        assert image.min() > 200, f"q = {q}: the finger camera view is obstructed"


def test_fingertip_rotator():
    station = load("fingertip_rotator")
    plant = station.plant
    joint = plant.GetJointByName("rotator_joint", station.instance)
    assert isinstance(joint, RevoluteJoint)
    np.testing.assert_allclose(joint.revolute_axis(), [1, 0, 0])
    assert joint.position_lower_limits()[0] == pytest.approx(-math.pi / 2)
    assert joint.position_upper_limits()[0] == pytest.approx(math.pi / 2)
    assert plant.GetJointActuatorByName("rotator_joint").effort_limit() == pytest.approx(10.0)
    X0 = station.X_WF("tool_mount")
    np.testing.assert_allclose(X0.rotation().matrix(), np.eye(3), atol=1e-12)
    assert X0.translation()[2] > 0.05
    station.set_q([math.pi / 2])
    X1 = station.X_WF("tool_mount")
    np.testing.assert_allclose(X1.rotation().col(2), [0, -1, 0], atol=1e-12)  # about +x


def test_hanging_hand_clears_rotator_base_over_full_rotation():
    """Gripper body and rotator base are not adjacent bodies: they must never touch."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    parser = _parser(plant)
    (rotator,) = parser.AddModels(url="package://laundry_station/grippers/fingertip_rotator.sdf")
    (gripper,) = parser.AddModels(url="package://laundry_station/grippers/hanging_gripper.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("mount", rotator))
    plant.WeldFrames(plant.GetFrameByName("tool_mount", rotator),
                     plant.GetFrameByName("mount", gripper))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    sg_context = scene_graph.GetMyContextFromRoot(context)
    for angle in np.linspace(-math.pi / 2, math.pi / 2, 13):
        plant.SetPositions(plant_context, rotator, [angle])
        query = scene_graph.get_query_output_port().Eval(sg_context)
        assert not query.ComputePointPairPenetration(), angle


# ---------------------------------------------------------------------------------------------
# Iron and scene.


SURFACE_FRAMES = [  # (model, frame whose +z is the outward normal of a surface through it)
    ("iron", "soleplate"),
    ("floor", "floor"),
    ("table", "top_center"),
    ("ironing_board", "top_center"),
    ("laundry_basket", "inner_floor_center"),
    ("pedestal", "top_center"),
    ("bin_stand", "top_center"),
]


@pytest.mark.parametrize(("model", "frame"), SURFACE_FRAMES)
def test_surface_frames_lie_on_their_surfaces(model: str, frame: str):
    station = load(model)
    X = station.X_WF(frame)
    z = X.rotation().col(2)
    p = X.translation()
    assert station.clearance(p + 0.001 * z) == pytest.approx(0.001, abs=1e-9)
    assert station.clearance(p - 0.001 * z) < 0


def test_iron_frames():
    station = load("iron")
    X_WS = station.X_WF("ft_sensor")
    X_WP = station.X_WF("soleplate")
    X_SP = X_WS.inverse() @ X_WP
    np.testing.assert_allclose(X_SP.rotation().matrix(), np.eye(3), atol=1e-12)
    # The soleplate is 'below' the sensor along +z (flange -> iron -> board).
    assert X_SP.translation()[2] > 0.15
    # Soleplate ~0.25 x 0.12 m: its bottom is under points 0.12 m ahead/behind and 0.05 m
    # aside of its centre, not beyond.
    p, z = X_WP.translation(), X_WP.rotation().col(2)
    # The pointed front (x > 0.075): 0.012 m aside is on the soleplate 0.11 m ahead of the
    # centre, 0.025 m aside is not.
    for dx, dy, inside in ((0.12, 0, True), (-0.12, 0, True), (0, 0.055, True),
                           (0, -0.055, True), (-0.13, 0, False), (0, 0.065, False),
                           (0.11, 0.012, True), (0.11, -0.012, True), (0.11, 0.025, False),
                           (0.11, -0.025, False), (0.13, 0, False)):
        q = p + X_WP.rotation() @ np.array([dx, dy, 0]) - 0.002 * z
        assert (station.clearance(q) < 0) == inside, (dx, dy)


def test_table_board_pedestal_heights():
    assert load("table").X_WF("top_center").translation()[2] == pytest.approx(0.75)
    assert load("ironing_board").X_WF("top_center").translation()[2] == pytest.approx(0.90)
    assert load("pedestal").X_WF("top_center").translation()[2] == pytest.approx(0.60)
    assert load("bin_stand").X_WF("top_center").translation()[2] == pytest.approx(0.40)


def test_laundry_basket_is_open():
    station = load("laundry_basket")
    assert station.clearance([0, 0, 0.15]) > 0.1  # inside, free
    assert station.clearance([0, 0, 0.35]) > 0  # above the rim: no lid
    assert station.clearance([0.269, 0, 0.15]) < 0  # in the wall (0.55 / 2 - 0.012 ..)
    assert station.clearance([0, 0.194, 0.29]) < 0


# ---------------------------------------------------------------------------------------------
# Washer.


def test_washer_opening_and_drum_geometry():
    station = load("washer")
    X_O = station.X_WF("drum_opening_center")
    np.testing.assert_allclose(X_O.translation(), [0.30, 0, 0.45], atol=1e-12)
    np.testing.assert_allclose(X_O.rotation().matrix(), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(station.X_WF("drum_center").translation(), [0.105, 0, 0.45])
    # On the drum axis 0.1 m inside the door: free space.
    assert station.clearance([0.20, 0, 0.45]) > 0.14
    # The door opening is really open (r < 0.15) and the front panel really closed around it.
    for k in range(24):
        a = 2 * math.pi * k / 24 + 0.1
        direction = np.array([0, math.cos(a), math.sin(a)])
        assert station.clearance([0.29, 0, 0.45] + 0.145 * direction) > 0
        assert station.clearance([0.29, 0, 0.45] + 0.16 * direction) < 0
        assert station.clearance([0.29, 0, 0.45] + 0.27 * direction) < 0
        # Drum wall at r 0.25 .. 0.26, free inside it.
        assert station.clearance([0.1, 0, 0.45] + 0.24 * direction) > 0
        assert station.clearance([0.1, 0, 0.45] + 0.255 * direction) < 0
    # Front panel outside the ring, the back disk, the cabinet corner outside the drum.
    assert station.clearance([0.29, 0.27, 0.80]) < 0
    assert station.clearance([0.29, 0.0, 0.05]) < 0
    assert station.clearance([-0.075, 0, 0.45]) < 0
    assert station.clearance([0.0, 0.27, 0.78]) > 0  # inside the cabinet, outside the drum


def test_ball_dropped_at_the_door_ends_in_the_drum():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    (washer,) = _parser(plant).AddModels(url="package://laundry_station/washer/washer.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("washer", washer))
    props = ProximityProperties()
    AddContactMaterial(friction=CoulombFriction(0.5, 0.5), properties=props)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground",
                                    props)
    radius = 0.02  # a 4 cm, 50 g ball
    balls = []
    instance = plant.AddModelInstance("balls")
    for name in ("ball_in", "ball_out"):
        ball = plant.AddRigidBody(name, instance,
                                  SpatialInertia.SolidSphereWithMass(0.05, radius))
        plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(radius), name, props)
        balls.append(ball)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    p_open = plant.GetFrameByName("drum_opening_center").CalcPoseInWorld(context).translation()
    # One ball tossed through the door centre, one at the panel below the door.
    starts = [(p_open, [-0.5, 0, 0]), (p_open + np.array([0.1, 0, -0.22]), [-1.0, 0, 0])]
    for ball, (p, v) in zip(balls, starts, strict=True):
        plant.SetFreeBodyPose(context, ball, RigidTransform(p))
        plant.SetFreeBodySpatialVelocity(context, ball,
                                         SpatialVelocity(np.zeros(3), np.array(v, float)))
    simulator.AdvanceTo(1.5)
    p_in = plant.EvalBodyPoseInWorld(context, balls[0]).translation()
    p_out = plant.EvalBodyPoseInWorld(context, balls[1]).translation()
    axis_distance = math.hypot(p_in[1], p_in[2] - 0.45)
    assert axis_distance < 0.25 - radius + 1e-3, p_in
    assert -0.07 + radius - 1e-3 < p_in[0] < 0.28, p_in
    assert p_in[2] < 0.30  # lying on the drum floor, below the door's lower lip
    speed = np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(context, balls[0])
                           .translational())
    assert speed < 0.2
    assert p_out[0] > 0.30 + radius - 1e-3, p_out  # bounced off the front panel


# 0.5 m above the tag, looking down, tilted and turned so that the pose is not trivial.
TAG_CAMERA_X_WC = RigidTransform(RollPitchYaw(math.pi + 0.15, 0.1, 0.6), [0.13, 0.03, 1.35])


def _tag_camera(builder, plant, scene_graph):
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    core = RenderCameraCore("vtk", CameraInfo(640, 480, math.radians(45.0)),
                            ClippingRange(0.05, 3.0), RigidTransform())
    sensor = builder.AddNamedSystem("tag_camera", RgbdSensor(
        SceneGraph.world_frame_id(), TAG_CAMERA_X_WC, ColorRenderCamera(core, False),
        DepthRenderCamera(core, DepthRange(0.05, 3.0))))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())


def test_washer_apriltag_is_detected_at_its_frame():
    """tag36h11 id 0, black square 0.10 m; frame `apriltag` = the tag frame (x right,
    y up, z out of the tag, as OpenCV ArUco defines it)."""
    import cv2

    image = cv2.imread(str(MODELS / "washer" / "apriltag_36h11_0.png"), cv2.IMREAD_GRAYSCALE)
    assert image.shape == (500, 500)
    assert image[:50].min() == 255 and image[60:440, 50].max() == 0  # quiet zone, black edge

    station = load("washer", camera=_tag_camera)
    sensor = station.diagram.GetSubsystemByName("tag_camera")
    rgba = sensor.color_image_output_port().Eval(
        sensor.GetMyContextFromRoot(station.context)).data
    gray = cv2.cvtColor(np.ascontiguousarray(rgba[:, :, :3]), cv2.COLOR_RGB2GRAY)
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    detector = cv2.aruco.ArucoDetector(dictionary, cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(gray)
    assert ids is not None and ids.ravel().tolist() == [0]
    s = 0.10 / 2  # corners: top-left, top-right, bottom-right, bottom-left
    object_points = np.array([[-s, s, 0], [s, s, 0], [s, -s, 0], [-s, -s, 0]], float)
    info = sensor.default_color_render_camera().core().intrinsics()
    K = info.intrinsic_matrix()
    ok, rvec, tvec = cv2.solvePnP(object_points, corners[0].reshape(4, 2).astype(float), K,
                                  None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    assert ok
    R_CT = RotationMatrix(cv2.Rodrigues(rvec)[0])
    X_WT = TAG_CAMERA_X_WC @ RigidTransform(R_CT, tvec.ravel())
    X_expected = station.X_WF("apriltag")
    np.testing.assert_allclose(X_WT.translation(), X_expected.translation(), atol=0.005)
    angle = (X_expected.rotation().inverse() @ X_WT.rotation()).ToAngleAxis().angle()
    assert angle < math.radians(3)
    np.testing.assert_allclose(X_expected.translation(), [0.15, 0, 0.851], atol=1e-12)

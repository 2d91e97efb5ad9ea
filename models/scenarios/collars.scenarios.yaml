# Collar detection (ramisa2012_collar_bof_wrinkledness.md): polo shirts crumpled on a table
# in front of a cobot with a parallel gripper, under a Kinect (v1), the paper's sensor:
# 640 x 480 at f = 525 px, looking down at the table from about 1 m (Fig. 1: the camera
# "rigidly attached to the environment").
#
# `laundry dataset collars` renders its images through this station: the `garments` entry
# declares which garments the station's cloth holds (the renderer draws them in their colours
# and labels); the dataset generator then sets the cloth's state to a crumpled drop on the
# table (`systems.cloth.scenes.drop_on_table`), and the camera's pose and lighting, per image
# (`diagrams.collar_dataset`).
#
# World frame: origin on the floor under the arm's base, +x toward the table, +z up; the
# table (as in unfolding.scenarios.yaml) is centred at x = 0.56 m, its top at z = 0.75 m.
default: &default
  simulation_duration: 1.0
  plant_config:
    time_step: 0.002
    contact_model: point
    discrete_contact_approximation: lagged
  directives:
    - add_model: {name: floor, file: package://laundry_station/scene/floor.sdf}
    - add_weld: {parent: world, child: floor::__model__}
    - add_model: {name: pedestal, file: package://laundry_station/scene/pedestal.sdf}
    - add_weld: {parent: world, child: pedestal::__model__}
    - add_model:
        name: arm
        file: package://laundry_station/arm/cobot_a0509.sdf
        default_joint_positions:
          joint1: [0.0]
          joint2: [-0.35]
          joint3: [1.9]
          joint4: [0.0]
          joint5: [1.6]
          joint6: [0.0]
    - add_weld: {parent: pedestal::top_center, child: arm::base_link}
    - add_model: {name: gripper, file: package://laundry_station/grippers/parallel_gripper.sdf}
    - add_weld: {parent: arm::flange, child: gripper::mount}
    - add_model: {name: table, file: package://laundry_station/scene/table.sdf}
    - add_weld:
        parent: world
        child: table::__model__
        X_PC: {translation: [0.56, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 90]}}
    # An arm never collides with itself or the tool it carries.
    - add_collision_filter_group:
        name: arm_and_gripper
        members: [arm::base_link, arm::link1, arm::link2, arm::link3, arm::link4, arm::link5, arm::link6, gripper::body, gripper::left_finger, gripper::right_finger]
        ignored_collision_filter_groups: [arm_and_gripper]
  model_drivers:
    arm: !JointPositionDriver {}
    gripper: !GripperDriver {}
  cameras:
    table_camera:  # Kinect v1: 640 x 480, f = 525 px (the detector's FeatureParams.focal_px)
      name: table_camera
      width: 640
      height: 480
      focal: !FocalLength {x: 525.0, y: 525.0}
      fps: 10.0
      z_near: 0.5
      z_far: 3.5
      rgb: true
      depth: true
      label: true
      renderer_name: vtk
      X_PB:
        base_frame: world
        translation: [0.56, 0.0, 1.75]
        rotation: !Rpy {deg: [180, 0, 90]}
  depth_noise:
    table_camera: {sensor: asus_xtion}  # Kinect v1 and Xtion share the PrimeSense sensor
  garments:
    - {kind: polo, placement: table}
  visualization:
    publish_contacts: false

ideal_depth:
  <<: *default
  depth_noise:
    table_camera: {sensor: asus_xtion, enabled: false}

# The collar grasp (`laundry run collar-grasp`, Fig. 1: the robot grasping the detected
# collar): the blue polo dropped crumpled on the table, grasped by the collar detector's
# choice (the model file of `laundry train collars` in `collar_model`).
grasp:
  <<: *default
  simulation_duration: 20.0
  directives:
    - add_model: {name: floor, file: package://laundry_station/scene/floor.sdf}
    - add_weld: {parent: world, child: floor::__model__}
    - add_model: {name: pedestal, file: package://laundry_station/scene/pedestal.sdf}
    - add_weld: {parent: world, child: pedestal::__model__}
    # The family's longer arm (as unfolding.scenarios.yaml): the A0509 reaches straight down
    # to the table only within 0.70 m of its base axis, and over a pile on the table's far
    # half not at all; the A0912 reaches straight down from 0.05 to 1.0 m.
    - add_model:
        name: arm
        file: package://laundry_station/arm/cobot_a0912.sdf
        default_joint_positions:
          joint1: [0.0]
          joint2: [-0.6]
          joint3: [2.3]
          joint4: [0.0]
          joint5: [1.45]
          joint6: [0.0]
    - add_weld: {parent: pedestal::top_center, child: arm::base_link}
    - add_model: {name: gripper, file: package://laundry_station/grippers/parallel_gripper.sdf}
    - add_weld: {parent: arm::flange, child: gripper::mount}
    - add_model: {name: table, file: package://laundry_station/scene/table.sdf}
    - add_weld:
        parent: world
        child: table::__model__
        X_PC: {translation: [0.56, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 90]}}
    - add_collision_filter_group:
        name: arm_and_gripper
        members: [arm::base_link, arm::link1, arm::link2, arm::link3, arm::link4, arm::link5, arm::link6, gripper::body, gripper::left_finger, gripper::right_finger]
        ignored_collision_filter_groups: [arm_and_gripper]
  garments:
    - {kind: polo, placement: crumpled}
  collar_model: out/collar_model.npz

# Several garments in one station: the station's only multi-garment placement is `basket`,
# so a laundry basket stands on the floor under the table top (out of the camera's view)
# and the station's cloth starts in it; the dataset generator then drops the garments onto
# the table. The garment list is set per image by the generator.
pile: &pile
  <<: *default
  directives:
    - add_model: {name: floor, file: package://laundry_station/scene/floor.sdf}
    - add_weld: {parent: world, child: floor::__model__}
    - add_model: {name: pedestal, file: package://laundry_station/scene/pedestal.sdf}
    - add_weld: {parent: world, child: pedestal::__model__}
    - add_model:
        name: arm
        file: package://laundry_station/arm/cobot_a0509.sdf
        default_joint_positions:
          joint1: [0.0]
          joint2: [-0.35]
          joint3: [1.9]
          joint4: [0.0]
          joint5: [1.6]
          joint6: [0.0]
    - add_weld: {parent: pedestal::top_center, child: arm::base_link}
    - add_model: {name: gripper, file: package://laundry_station/grippers/parallel_gripper.sdf}
    - add_weld: {parent: arm::flange, child: gripper::mount}
    - add_model: {name: table, file: package://laundry_station/scene/table.sdf}
    - add_weld:
        parent: world
        child: table::__model__
        X_PC: {translation: [0.56, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 90]}}
    - add_model: {name: basket, file: package://laundry_station/scene/laundry_basket.sdf}
    - add_weld:
        parent: world
        child: basket::__model__
        X_PC: {translation: [0.56, 0.0, 0.0]}
    - add_collision_filter_group:
        name: arm_and_gripper
        members: [arm::base_link, arm::link1, arm::link2, arm::link3, arm::link4, arm::link5, arm::link6, gripper::body, gripper::left_finger, gripper::right_finger]
        ignored_collision_filter_groups: [arm_and_gripper]
  garments:
    - {kind: polo, placement: basket}
    - {kind: t_shirt, placement: basket}

# Washer loading (Shehawy et al., washing_machine_loading_mgac.md): one cobot with a wide
# parallel gripper on a pedestal, a laundry basket on a low table to its left, a front-loading
# washer in front of it, an RGB-D camera over the basket and two 2D webcams, one on the drum
# opening and one on the floor in front of the washer.
#
# World frame: origin on the floor under the arm's base, +x toward the washer, +z up.
_pieces:
  floor: &floor
    add_model: {name: floor, file: package://laundry_station/scene/floor.sdf}
  floor_weld: &floor_weld
    add_weld: {parent: world, child: floor::__model__}
  pedestal: &pedestal
    add_model: {name: pedestal, file: package://laundry_station/scene/pedestal.sdf}
  pedestal_weld: &pedestal_weld
    add_weld: {parent: world, child: pedestal::__model__}
  arm: &arm
    add_model:
      name: arm
      file: package://laundry_station/arm/cobot_a0509.sdf
      default_joint_positions:
        joint1: [0.0]
        joint2: [-0.35]
        joint3: [1.9]
        joint4: [0.0]
        joint5: [1.6]
        joint6: [0.0]
  arm_weld: &arm_weld
    add_weld: {parent: pedestal::top_center, child: arm::base_link}
  gripper: &gripper
    add_model:
      name: gripper
      file: package://laundry_station/grippers/parallel_gripper.sdf
      default_joint_positions:
        left_finger_sliding_joint: [-0.04]
        right_finger_sliding_joint: [0.04]
  gripper_weld: &gripper_weld
    add_weld: {parent: arm::flange, child: gripper::mount}
  webcam: &webcam  # Logitech C920-class 2D webcam in 4:3 mode
    width: 640
    height: 480
    focal: !FovDegrees {x: 62.0, y: 48.0}
    fps: 10.0
    rgb: true
    depth: false
    label: false
    renderer_name: vtk

default: &default
  simulation_duration: 400.0  # the episode's bound; it ends when the basket is empty
  plant_config:
    time_step: 0.002
    contact_model: point
    discrete_contact_approximation: lagged
  directives:
    - *floor
    - *floor_weld
    - *pedestal
    - *pedestal_weld
    - *arm
    - *arm_weld
    - *gripper
    - *gripper_weld
    - add_model: {name: washer, file: package://laundry_station/washer/washer.sdf}
    - add_weld:
        parent: world
        child: washer::__model__
        X_PC: {translation: [0.85, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 180]}}
    # The basket on a low table (0.40 m) to the arm's left: a top-down grasp reaches all of
    # it (on the 0.75 m table it would be beyond the 0.9 m arm's top-down reach).
    - add_model: {name: stand, file: package://laundry_station/scene/bin_stand.sdf}
    - add_weld:
        parent: world
        child: stand::__model__
        X_PC: {translation: [0.0, 0.48, 0.0]}
    - add_model: {name: basket, file: package://laundry_station/scene/laundry_basket.sdf}
    - add_weld: {parent: stand::top_center, child: basket::__model__}
    # An arm never collides with itself or the tool it carries.
    - add_collision_filter_group:
        name: arm_and_gripper
        members: [arm::base_link, arm::link1, arm::link2, arm::link3, arm::link4, arm::link5, arm::link6, gripper::body, gripper::left_finger, gripper::right_finger]
        ignored_collision_filter_groups: [arm_and_gripper]
  model_drivers:
    arm: !JointPositionDriver {}
    gripper: !GripperDriver {}
  cameras:
    overhead_camera:  # Kinect v2 depth stream: 512 x 424, 70.6 x 60 deg
      name: overhead_camera
      width: 512
      height: 424
      focal: !FovDegrees {x: 70.6, y: 60.0}
      fps: 10.0
      z_near: 0.5
      z_far: 4.5
      rgb: true
      depth: true
      label: true
      renderer_name: vtk
      X_PB:
        base_frame: world
        translation: [0.0, 0.48, 1.45]
        rotation: !Rpy {deg: [180, 0, 90]}
    drum_camera:
      <<: *webcam
      name: drum_camera
      X_PB:
        base_frame: world
        translation: [0.0, -0.5, 1.2]
        rotation: !Rpy {deg: [-127.9, 0, -51.12]}
    floor_camera:
      <<: *webcam
      name: floor_camera
      X_PB:
        base_frame: world
        translation: [0.25, -1.0, 1.3]
        rotation: !Rpy {deg: [-149.53, 0, -11.31]}
  depth_noise:
    overhead_camera: {sensor: kinect_v2}
  garments:
    - {kind: towel, placement: basket}
    - {kind: polo, placement: basket}
    - {kind: t_shirt, placement: basket}  # red, on top: the replay check looks for it
  visualization:
    publish_contacts: false

# The same station with ideal (noise-free) depth, for tests that compare against geometry.
ideal_depth:
  <<: *default
  depth_noise:
    overhead_camera: {sensor: kinect_v2, enabled: false}

# Rendered scenes with known truth for the drum and floor inspections (§2.2, §2.3), one per
# outcome of a loading attempt: the garment fully inside the drum, hanging over the door's
# lower lip, fallen on the floor in front of the washer, and nothing at the washer (the
# garment still in the basket). `random_seed` varies the garment's pose. The truth's label
# images are switched on by `diagrams.washer_inspection` with a --scenario-text override.
inspect_drum_inside:
  <<: *default
  simulation_duration: 0.2
  garments:
    - {kind: towel, placement: drum}

inspect_door_rim:
  <<: *default
  simulation_duration: 0.2
  garments:
    - {kind: towel, placement: door_rim}

inspect_floor:
  <<: *default
  simulation_duration: 0.2
  garments:
    - {kind: towel, placement: floor}

inspect_empty:
  <<: *default
  simulation_duration: 0.2
  garments:
    - {kind: towel, placement: basket}

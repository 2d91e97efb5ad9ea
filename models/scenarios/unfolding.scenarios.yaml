# Unfolding (Estevez et al., estevez_unfolding_ironing_wild.md §3): one cobot with a parallel
# gripper, a table in front of it and an ASUS Xtion above the table.
#
# World frame: origin on the floor under the arm's base, +x toward the table, +z up.
default: &default
  simulation_duration: 40.0  # upper bound: an episode ends when the garment is flat or after 3 actions
  plant_config:
    time_step: 0.002
    contact_model: point
    discrete_contact_approximation: lagged
  directives:
    - add_model: {name: floor, file: package://laundry_station/scene/floor.sdf}
    - add_weld: {parent: world, child: floor::__model__}
    - add_model: {name: pedestal, file: package://laundry_station/scene/pedestal.sdf}
    - add_weld: {parent: world, child: pedestal::__model__}
    # The longer-reach arm of the family (1.2 m; the paper's ABB IRB 2400 reaches 1.55 m):
    # a 1 m garment's far edge and the places mirrored beyond its outline lie out to 0.9 m
    # from the base axis, and the A0509 reaches straight down to the table only within
    # 0.70 m (13 of the 100 benchmark trials stopped there). The A0912 reaches straight
    # down from 0.05 to 1.0 m (an IK reach map). Its perception pose holds the gripper
    # 0.18 m out and 0.15 m above the table's near edge, out of the camera's way.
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
        # 0.56 m out: the camera above its middle sees the whole table.
        X_PC: {translation: [0.56, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 90]}}
    # The garment lies 12 cm nearer the arm than the table's middle, so that the place points
    # of its folds (mirrored beyond its outline) stay within the arm's reach.
    - add_frame:
        name: table::garment_center
        X_PF: {base_frame: table::top_center, translation: [0.0, 0.12, 0.0]}
    # An arm never collides with itself or the tool it carries.
    - add_collision_filter_group:
        name: arm_and_gripper
        members: [arm::base_link, arm::link1, arm::link2, arm::link3, arm::link4, arm::link5, arm::link6, gripper::body, gripper::left_finger, gripper::right_finger]
        ignored_collision_filter_groups: [arm_and_gripper]
  model_drivers:
    arm: !JointPositionDriver {}
    gripper: !GripperDriver {}
  # The fingertips close at the top of the picked layer and the closing fingers gather its
  # edge into the gap: pads flush with the fingertips pinch what rises there, and the
  # layer beneath, which stays below the fingertips, is left on the table.
  cloth_pinch:
    gripper: {pad_clearance_m: 0.0}
  cameras:
    overhead_camera:  # ASUS Xtion PRO Live: 640 x 480, 58 x 45 deg
      name: overhead_camera
      width: 640
      height: 480
      focal: !FovDegrees {x: 58.0, y: 45.0}
      fps: 10.0
      z_near: 0.8
      z_far: 3.5
      rgb: true
      depth: true
      label: true
      renderer_name: vtk
      X_PB:
        base_frame: world
        translation: [0.56, 0.0, 1.95]
        rotation: !Rpy {deg: [180, 0, 90]}
  depth_noise:
    overhead_camera: {sensor: asus_xtion}
  visualization:
    publish_contacts: false

ideal_depth:
  <<: *default
  depth_noise:
    overhead_camera: {sensor: asus_xtion, enabled: false}

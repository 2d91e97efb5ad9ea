# Bin picking (pointcloud_grasp_poses_entropy.md): one cobot with a parallel gripper, a
# laundry basket on a low stand in front of it (rim at 0.70 m, so that the arm reaches the
# basket floor from above everywhere), and a pmd Pico Flexx time-of-flight camera looking
# down into the basket. The garments are chosen per episode by `laundry run bin-picking`.
#
# World frame: origin on the floor under the arm's base, +x toward the basket, +z up.
default: &default
  simulation_duration: 4.0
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
    - add_model: {name: stand, file: package://laundry_station/scene/bin_stand.sdf}
    - add_weld:
        parent: world
        child: stand::__model__
        X_PC: {translation: [0.48, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 90]}}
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
    bin_camera:  # pmd CamBoard Pico Flexx: 224 x 171, 62 x 45 deg
      name: bin_camera
      width: 224
      height: 171
      focal: !FovDegrees {x: 62.0, y: 45.0}
      fps: 10.0
      z_near: 0.1
      z_far: 4.0
      rgb: true
      depth: true
      label: true
      renderer_name: vtk
      X_PB:
        base_frame: world
        translation: [0.48, 0.0, 1.20]
        rotation: !Rpy {deg: [180, 0, 90]}
  depth_noise:
    bin_camera: {sensor: pico_flexx}
  visualization:
    publish_contacts: false

ideal_depth:
  <<: *default
  depth_noise:
    bin_camera: {sensor: pico_flexx, enabled: false}

# Ironing (Estevez et al., estevez_unfolding_ironing_wild.md §4): one cobot carrying a steam
# iron through a 6-axis force/torque sensor, an ironing board in front of it with its long
# axis along y, and a Kinect v2 above the board, a second one on the board's far side: their
# depth views are fused into one cloud (TSDF, systems/ironing/fusion.py), as the paper fused
# Kinect views with Kinect Fusion.
#
# World frame: origin on the floor under the arm's base, +x toward the board, +z up.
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
        default_joint_positions:  # soleplate flat, 12 cm above the board, beside its middle
          joint1: [-0.851]
          joint2: [0.651]
          joint3: [0.181]
          joint4: [-0.003]
          joint5: [2.274]
          joint6: [0.0]
    - add_weld: {parent: pedestal::top_center, child: arm::base_link}
    - add_model: {name: iron, file: package://laundry_station/iron/iron.sdf}
    - add_weld: {parent: arm::flange, child: iron::ft_sensor}
    - add_model: {name: board, file: package://laundry_station/scene/ironing_board.sdf}
    - add_weld:
        parent: world
        child: board::__model__
        X_PC: {translation: [0.48, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, 90]}}
    # An arm never collides with itself or the tool it carries.
    - add_collision_filter_group:
        name: arm_and_iron
        members: [arm::base_link, arm::link1, arm::link2, arm::link3, arm::link4, arm::link5, arm::link6, iron::iron_body]
        ignored_collision_filter_groups: [arm_and_iron]
  model_drivers:
    arm: !JointPositionDriver {}
  force_torque_sensors:
    iron: {child_frame: iron::ft_sensor}
  cameras:
    overhead_camera: &overhead_camera  # Kinect v2 depth stream: 512 x 424, 70.6 x 60 deg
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
        translation: [0.48, 0.0, 1.95]
        rotation: !Rpy {deg: [180, 0, 90]}
    # The second view: a Kinect v2 beyond the board's far edge, 29 deg off vertical, its
    # optical axis through the board's centre (0.48, 0, 0.9); the arm parks out of its view.
    overhead_camera_2:  # Kinect v2 depth stream: 512 x 424, 70.6 x 60 deg
      name: overhead_camera_2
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
        translation: [0.95, 0.30, 1.90]
        rotation: !Rpy {deg: [155.8, -16.7, -90.0]}
  depth_noise:
    overhead_camera: {sensor: kinect_v2}
    overhead_camera_2: {sensor: kinect_v2}
  visualization:
    publish_contacts: false

ideal_depth:
  <<: *default
  depth_noise:
    overhead_camera: {sensor: kinect_v2, enabled: false}
    overhead_camera_2: {sensor: kinect_v2, enabled: false}

# One view only (the overhead Kinect v2): the fusion then resamples that view alone.
single_view:
  <<: *default
  cameras:
    overhead_camera: *overhead_camera
  depth_noise:
    overhead_camera: {sensor: kinect_v2}

# `laundry run ironing --scenario-name wrinkled`: Osawa's cotton triangle (it fits the
# board's 0.38 m width; the T-shirt and towels drape over its edges) with two wrinkles, long
# enough for the perceive → plan → iron loop of diagrams/ironing.py.
wrinkled:
  <<: *default
  simulation_duration: 150.0
  garments:
    - {kind: osawa_triangle, placement: board, wrinkles: 2}

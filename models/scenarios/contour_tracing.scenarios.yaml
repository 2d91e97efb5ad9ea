# Contour tracing (Osawa 2014, osawa2014_contour_tracing.md): two cobots side by side. The
# hanging arm holds the cloth with the hanging hand (100 mm stroke, rotating fingertip); the
# tracing arm traces its edge with the tracing hand (33 mm stroke), whose finger camera looks
# across the finger gap at the lit panel on the fixed finger. An ASUS Xtion watches the scene.
#
# World frame: origin on the floor between the two pedestals, +x toward the cloth, +z up.
default: &default
  simulation_duration: 120.0  # upper bound: a run ends when the trace closes or stops
  plant_config:
    time_step: 0.002
    contact_model: point
    discrete_contact_approximation: lagged
  directives:
    - add_model: {name: floor, file: package://laundry_station/scene/floor.sdf}
    - add_weld: {parent: world, child: floor::__model__}
    - add_model: {name: tracing_pedestal, file: package://laundry_station/scene/pedestal.sdf}
    - add_weld:
        parent: world
        child: tracing_pedestal::__model__
        X_PC: {translation: [0.0, -0.45, 0.0]}
    - add_model: {name: hanging_pedestal, file: package://laundry_station/scene/pedestal.sdf}
    - add_weld:
        parent: world
        child: hanging_pedestal::__model__
        X_PC: {translation: [0.0, 0.45, 0.0]}
    - add_model:
        name: tracing_arm
        file: package://laundry_station/arm/cobot_a0509.sdf
        default_joint_positions:
          joint1: [0.0]
          joint2: [-0.35]
          joint3: [1.9]
          joint4: [0.0]
          joint5: [1.6]
          joint6: [0.0]
    - add_weld: {parent: tracing_pedestal::top_center, child: tracing_arm::base_link}
    - add_model:
        name: hanging_arm
        file: package://laundry_station/arm/cobot_a0509.sdf
        default_joint_positions:
          joint1: [0.0]
          joint2: [-0.35]
          joint3: [1.9]
          joint4: [0.0]
          joint5: [1.6]
          joint6: [0.0]
    - add_weld: {parent: hanging_pedestal::top_center, child: hanging_arm::base_link}
    - add_model:
        name: tracing_gripper
        file: package://laundry_station/grippers/tracing_gripper.sdf
    - add_weld: {parent: tracing_arm::flange, child: tracing_gripper::mount}
    - add_model:
        name: hanging_rotator
        file: package://laundry_station/grippers/fingertip_rotator.sdf
    - add_weld: {parent: hanging_arm::flange, child: hanging_rotator::mount}
    - add_model:
        name: hanging_gripper
        file: package://laundry_station/grippers/hanging_gripper.sdf
    - add_weld: {parent: hanging_rotator::tool_mount, child: hanging_gripper::mount}
    # An arm never collides with itself or the tool it carries.
    - add_collision_filter_group:
        name: tracing_arm_and_hand
        members: [tracing_arm::base_link, tracing_arm::link1, tracing_arm::link2, tracing_arm::link3, tracing_arm::link4, tracing_arm::link5, tracing_arm::link6, tracing_gripper::body, tracing_gripper::moving_finger]
        ignored_collision_filter_groups: [tracing_arm_and_hand]
    # An arm never collides with itself or the tool it carries.
    - add_collision_filter_group:
        name: hanging_arm_and_hand
        members: [hanging_arm::base_link, hanging_arm::link1, hanging_arm::link2, hanging_arm::link3, hanging_arm::link4, hanging_arm::link5, hanging_arm::link6, hanging_rotator::base, hanging_rotator::rotor, hanging_gripper::body, hanging_gripper::left_finger, hanging_gripper::right_finger]
        ignored_collision_filter_groups: [hanging_arm_and_hand]
  model_drivers:
    tracing_arm: !JointPositionDriver {}
    hanging_arm: !JointPositionDriver {}
    hanging_rotator: !JointPositionDriver {kp: [400.0]}
    tracing_gripper: !GripperDriver {}
    hanging_gripper: !GripperDriver {}
  cameras:
    finger_camera:  # Osawa 2014 §3.1: 640 x 480, 97 x 47 mm field at 55 mm working distance
      name: finger_camera
      width: 640
      height: 480
      focal: !FovDegrees {x: 82.78, y: 46.27}
      fps: 10.0
      clipping_near: 0.005
      z_near: 0.005
      z_far: 0.5
      rgb: true
      depth: false
      label: true
      renderer_name: vtk
      X_PB:
        base_frame: tracing_gripper::finger_camera
    scene_camera:  # ASUS Xtion PRO Live: 640 x 480, 58 x 45 deg
      name: scene_camera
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
        translation: [1.9, 0.0, 1.3]
        rotation: !Rpy {deg: [-101.69, 0, 90]}
  depth_noise:
    scene_camera: {sensor: asus_xtion}
  visualization:
    publish_contacts: false

"""Generates every SDF model of the ``laundry_station`` package (and the washer's AprilTag).

Run from anywhere::

    /work/main/.venv/bin/python models/tools/generate_models.py

The generated files are committed; edit this script (dimensions are named constants next to
each model) and re-run it rather than editing the SDF by hand. Inertias come from the
geometry (see ``sdf_builder.py``). Dimensions and their sources are listed in
``models/README.md``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder
from pydrake.math import RigidTransform, RotationMatrix

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sdf_builder import (
    Frame,
    Friction,
    Joint,
    Link,
    Mesh,
    Model,
    Part,
    X,
    along_x,
    along_y,
    model_to_sdf,
    segment,
)

MODELS_DIR = Path(__file__).resolve().parent.parent

# The cloth model's gripper frame G (systems/cloth/grasp.py): origin at the fingertips, +y the
# closing axis (body x), +z from the fingertips toward the palm (body -z), x along the pad width.
R_BODY_PINCH = RotationMatrix(np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]], dtype=float))

ORANGE = (0.95, 0.45, 0.05, 1.0)  # the arm; a browser test looks for this exact colour
DARK_GREY = (0.22, 0.22, 0.24, 1.0)
MID_GREY = (0.45, 0.45, 0.47, 1.0)
LIGHT_GREY = (0.8, 0.8, 0.8, 1.0)
BLACK = (0.08, 0.08, 0.08, 1.0)
WHITE = (1.0, 1.0, 1.0, 1.0)
CABINET_WHITE = (0.94, 0.94, 0.94, 1.0)
RUBBER = Friction(mu_dynamic=1.0, mu_static=1.0)
METAL = Friction(mu_dynamic=0.4, mu_static=0.5)
PLASTIC = Friction(mu_dynamic=0.4, mu_static=0.5)
SOLEPLATE = Friction(mu_dynamic=0.2, mu_static=0.25)
WOOD = Friction(mu_dynamic=0.5, mu_static=0.6)


# =============================================================================================
# 1. Collaborative arms of one family: close to the Doosan A0509 (reach 900 mm, payload 5 kg,
#    21 kg), and a longer-reach one close to the Doosan A0912 (reach 1200 mm, payload 9 kg,
#    31 kg) for the unfolding table, where a 1 m garment and the places mirrored beyond it
#    need more than the A0509's 0.70 m straight-down reach (Estévez et al. used an ABB
#    IRB 2400, reach 1.55 m).

J1_Z = 0.075  # joint 1 sits on top of the base housing
J4_ABOVE_J3 = 0.10  # forearm roll joint, part-way up the forearm
J6_ABOVE_J5 = 0.06  # flange roll joint


class CobotSpec(NamedTuple):
    """The kinematics, masses and joint ratings of one arm of the family."""

    name: str
    d1: float  # base bottom to joint 2 (shoulder) axis
    upper_arm: float  # joint 2 to joint 3
    forearm: float  # joint 3 to joint 5 (wrist centre)
    wrist: float  # joint 5 to the tool flange surface
    masses: dict  # per link, kg
    velocities: tuple  # rad/s, joints 1–6
    efforts: tuple  # N·m, joints 1–6
    about: str  # the comment's first line


A0509 = CobotSpec(
    "cobot_a0509", d1=0.1555, upper_arm=0.409, forearm=0.367, wrist=0.124,
    masses={"base_link": 3.0, "link1": 3.7, "link2": 5.8, "link3": 2.6,  # sum 21.0 kg
            "link4": 2.6, "link5": 2.2, "link6": 1.1},
    velocities=(3.1, 3.1, 3.1, 3.9, 3.9, 3.9), efforts=(190.0, 190.0, 100.0, 30.0, 30.0, 30.0),
    about="6-DOF collaborative arm close to the Doosan A0509 (reach 0.9 m, payload 5 kg, 21 kg).")
# The A0912's reach, payload and mass are its spec sheet's; its link lengths here split the
# extra reach between upper arm and forearm as the A0509's are split (wrist unchanged), and
# the joint ratings are those of the family's 9–10 kg arms (J1–J3 150 °/s; 346/346/163 N·m).
A0912 = CobotSpec(
    "cobot_a0912", d1=0.1555, upper_arm=0.567, forearm=0.509, wrist=0.124,
    masses={"base_link": 4.0, "link1": 5.0, "link2": 9.0, "link3": 3.6,  # sum 31.0 kg
            "link4": 4.2, "link5": 3.4, "link6": 1.8},
    velocities=(2.6, 2.6, 3.1, 3.9, 3.9, 3.9), efforts=(346.0, 346.0, 163.0, 50.0, 50.0, 50.0),
    about="6-DOF collaborative arm close to the Doosan A0912 (reach 1.2 m, payload 9 kg, 31 kg).")


def cobot(spec: CobotSpec) -> Model:
    z2 = spec.d1
    z3 = z2 + spec.upper_arm
    z4 = z3 + J4_ABOVE_J3
    z5 = z3 + spec.forearm
    z6 = z5 + J6_ABOVE_J5
    z_flange = z5 + spec.wrist
    m = spec.masses
    links = [
        Link("base_link", mass=m["base_link"], parts=[
            Part("mount_plate", Cylinder(0.09, 0.02), X((0, 0, 0.01)), DARK_GREY,
                 collision=Cylinder(0.088, 0.02), friction=METAL),
            Part("housing", Cylinder(0.075, J1_Z - 0.02), X((0, 0, (J1_Z + 0.02) / 2)),
                 DARK_GREY, collision=Cylinder(0.072, J1_Z - 0.022)),
        ]),
        Link("link1", X_ML=X((0, 0, J1_Z)), mass=m["link1"], parts=[
            Part("turret", Cylinder(0.075, z2 - J1_Z), X((0, 0, (z2 - J1_Z) / 2)), ORANGE,
                 collision=Cylinder(0.071, z2 - J1_Z - 0.01)),
        ]),
        Link("link2", X_ML=X((0, 0, z2)), mass=m["link2"], parts=[
            Part("shoulder", Cylinder(0.078, 0.17), along_y((0, 0, 0)), ORANGE,
                 collision=Cylinder(0.074, 0.16)),
            # between the shoulder and elbow housings: 0.119 m shorter than the upper arm
            Part("upper_arm", Cylinder(0.058, spec.upper_arm - 0.119),
                 X((0, 0, spec.upper_arm / 2)), ORANGE,
                 collision=Capsule(0.054, spec.upper_arm - 0.189)),
        ]),
        Link("link3", X_ML=X((0, 0, z3)), mass=m["link3"], parts=[
            Part("elbow", Cylinder(0.065, 0.15), along_y((0, 0, 0)), ORANGE,
                 collision=Cylinder(0.062, 0.14)),
            Part("forearm_root", Cylinder(0.052, J4_ABOVE_J3 - 0.04),
                 X((0, 0, (J4_ABOVE_J3 + 0.04) / 2)), ORANGE,
                 collision=Cylinder(0.049, J4_ABOVE_J3 - 0.04)),
        ]),
        Link("link4", X_ML=X((0, 0, z4)), mass=m["link4"], parts=[
            Part("forearm", Cylinder(0.05, z5 - z4 - 0.05), X((0, 0, (z5 - z4 - 0.05) / 2)),
                 ORANGE, collision=Capsule(0.047, z5 - z4 - 0.05 - 2 * 0.047)),
        ]),
        Link("link5", X_ML=X((0, 0, z5)), mass=m["link5"], parts=[
            Part("wrist", Cylinder(0.05, 0.12), along_y((0, 0, 0)), ORANGE,
                 collision=Cylinder(0.047, 0.11)),
            Part("wrist_neck", Cylinder(0.045, J6_ABOVE_J5 - 0.03),
                 X((0, 0, (J6_ABOVE_J5 + 0.03) / 2)), ORANGE,
                 collision=Cylinder(0.042, J6_ABOVE_J5 - 0.03)),
        ]),
        Link("link6", X_ML=X((0, 0, z6)), mass=m["link6"], parts=[
            Part("flange", Cylinder(0.045, z_flange - z6), X((0, 0, (z_flange - z6) / 2)),
                 ORANGE, collision=Cylinder(0.042, z_flange - z6 - 0.002)),
        ]),
    ]
    two_pi = 2 * math.pi
    axes = ((0, 0, 1), (0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1))
    limits = (two_pi, 3.05, 2.6, two_pi, two_pi, two_pi)
    names = [link.name for link in links]
    joints = [
        Joint(f"joint{i + 1}", "revolute", names[i], names[i + 1], axis=axis, lower=-lim,
              upper=lim, velocity=vel, effort=eff, damping=0.1)
        for i, (axis, lim, vel, eff) in enumerate(zip(axes, limits, spec.velocities,
                                                      spec.efforts, strict=True))
    ]
    frames = [Frame("flange", "link6", X((0, 0, z_flange - z6)))]
    return Model(
        spec.name, links, joints, frames,
        collision_filter_groups={"arm": names},
        comment=f"""
{spec.about}
At q = 0 the arm points straight up (+z). Model frame = base_link frame = bottom of the base.
Shoulder (joint2) axis at z = {z2:.4f}, elbow (joint3) at z = {z3:.4f}, wrist (joint5) at
z = {z5:.4f}, tool flange surface (frame `flange`, +z out of the flange) at z = {z_flange:.4f}.
All arm links are in one collision filter group that ignores itself: no self-collision.""",
    )


# =============================================================================================
# 2./4. Parallel two-finger grippers (Schunk WSG joint convention).


def parallel_gripper(
    name: str, *, stroke_per_finger: float, body_size: tuple[float, float, float],
    finger_length: float, finger_width: float, body_mass: float, finger_mass: float,
    color, comment: str,
) -> Model:
    bx, by, bz = body_size
    plate_t, pad_t, pad_len = 0.012, 0.004, 0.04
    assert stroke_per_finger + pad_t + plate_t < bx / 2, "fingers must stay under the body"
    body = Link("body", mass=body_mass, parts=[
        Part("housing", Box(bx, by, bz), X((0, 0, bz / 2)), color,
             collision=Box(bx - 0.002, by - 0.002, bz - 0.002), friction=PLASTIC),
        Part("rail", Box(bx - 0.01, finger_width + 0.01, 0.006), X((0, 0, bz + 0.003)),
             MID_GREY, collision=False),
    ])

    def finger(side: str, sign: float) -> Link:
        # Link frame: on the finger's inner (pad) surface at the body's front face. At q = 0
        # both pad surfaces meet at x = 0: the gripper is closed.
        return Link(f"{side}_finger", X_ML=X((0, 0, bz)), mass=finger_mass, parts=[
            Part("plate", Box(plate_t, finger_width, finger_length),
                 X((sign * (pad_t + plate_t / 2), 0, finger_length / 2)), MID_GREY,
                 friction=RUBBER),
            Part("pad", Box(pad_t, finger_width, pad_len),
                 X((sign * pad_t / 2, 0, finger_length - pad_len / 2)), BLACK,
                 friction=RUBBER),
        ])

    links = [body, finger("left", -1.0), finger("right", +1.0)]
    joints = [
        Joint("left_finger_sliding_joint", "prismatic", "body", "left_finger", axis=(1, 0, 0),
              lower=-stroke_per_finger, upper=0.0, effort=80.0, velocity=0.42),
        Joint("right_finger_sliding_joint", "prismatic", "body", "right_finger",
              axis=(1, 0, 0), lower=0.0, upper=stroke_per_finger, effort=80.0, velocity=0.42),
    ]
    frames = [
        Frame("mount", "body"),
        Frame("grasp_center", "body", X((0, 0, bz + finger_length - pad_len / 2))),
        Frame("pinch", "body", RigidTransform(R_BODY_PINCH, [0, 0, bz + finger_length])),
    ]
    return Model(name, links, joints, frames,
                 collision_filter_groups={"gripper": [link.name for link in links]},
                 comment=comment)


def wide_parallel_gripper() -> Model:
    return parallel_gripper(
        "parallel_gripper", stroke_per_finger=0.05, body_size=(0.15, 0.06, 0.08),
        finger_length=0.07, finger_width=0.02, body_mass=0.8, finger_mass=0.1,
        color=DARK_GREY, comment="""
Two-finger parallel gripper, aperture 0 - 0.10 m, 1.0 kg. Frame `mount` = back face of the
body (welds to the arm flange; +z = approach). Fingers slide along body x with the Schunk WSG
convention: left q in [-0.05, 0], right q in [0, 0.05], width = q_right - q_left, q = 0 closed.
Frame `grasp_center` = midway between the finger pads (TCP), z along the approach. Frame
`pinch` = the cloth model's gripper frame: at the fingertips, +y the closing axis, +z toward the
palm.""")


def hanging_gripper() -> Model:
    return parallel_gripper(
        "hanging_gripper", stroke_per_finger=0.05, body_size=(0.16, 0.055, 0.07),
        finger_length=0.08, finger_width=0.05, body_mass=0.7, finger_mass=0.1,
        color=(0.2, 0.25, 0.4, 1.0), comment="""
Osawa 2014 "hanging hand": parallel gripper with a 100 mm maximum stroke (each finger 0 - 0.05 m,
Schunk WSG joint names and signs), 0.9 kg. Mounted on `fingertip_rotator::tool_mount`.
Frames `mount` (back face, +z approach) and `grasp_center` (between the pads).""")


# =============================================================================================
# 3. Osawa 2014 contour-tracing hand.

TRACING_STROKE = 0.033  # open/close stroke [Osawa 2014, Sec. 3]
PANEL_W, PANEL_H = 0.100, 0.065  # LCD backlight 100 x 65 mm, on the fixed finger
CAMERA_WD = 0.055  # camera working distance with the hand closed
TRACING_HOUSING_Z = 0.07
TRACING_WINDOW_Z0 = TRACING_HOUSING_Z + 0.008  # bottom of the pad window (after the top bar)
TRACING_PAD_CENTER_Z = TRACING_WINDOW_Z0 + PANEL_H / 2


def tracing_gripper() -> Model:
    zc = TRACING_PAD_CENTER_Z
    bar = 0.008  # width and thickness of the moving finger's frame bars
    finger_len = PANEL_H + 2 * bar  # fixed finger / moving frame extent along z
    housing = (0.13, 0.12, TRACING_HOUSING_Z)
    hx0 = -0.035  # housing spans x in [-0.035, 0.095]
    body = Link("body", mass=0.68, parts=[
        Part("housing", Box(*housing), X((hx0 + housing[0] / 2, 0, housing[2] / 2)), DARK_GREY,
             collision=Box(housing[0] - 0.002, housing[1] - 0.002, housing[2] - 0.002),
             friction=PLASTIC),
        # Fixed finger: a plate behind the LCD panel; the panel's face is the cloth plane x = 0.
        Part("fixed_finger", Box(0.012, 0.116, finger_len),
             X((-0.004 - 0.006, 0, TRACING_HOUSING_Z + finger_len / 2)), DARK_GREY,
             friction=RUBBER),
        Part("backlight_panel", Box(0.004, PANEL_W, PANEL_H), X((-0.002, 0, zc)), WHITE,
             friction=RUBBER),
        # Finger camera (CMOS sensor + lens) behind the moving finger, on a bracket.
        Part("camera", Box(0.02, 0.03, 0.03), X((CAMERA_WD + 0.01, 0, zc)), BLACK),
        Part("camera_bracket", Box(0.01, 0.03, zc - 0.015 - TRACING_HOUSING_Z),
             X((CAMERA_WD + 0.015, 0, (zc - 0.015 + TRACING_HOUSING_Z) / 2)), MID_GREY),
    ])
    # Moving finger: a transparent (glass) pad in a frame. The pad collides over the whole
    # window but has no visual, so the finger camera sees through it onto the panel.
    w_out = PANEL_W + 2 * bar
    bars = [
        ("bar_top", Box(bar, w_out, bar), (bar / 2, 0, -PANEL_H / 2 - bar / 2)),
        ("bar_bottom", Box(bar, w_out, bar), (bar / 2, 0, PANEL_H / 2 + bar / 2)),
        ("bar_left", Box(bar, bar, PANEL_H), (bar / 2, PANEL_W / 2 + bar / 2, 0)),
        ("bar_right", Box(bar, bar, PANEL_H), (bar / 2, -PANEL_W / 2 - bar / 2, 0)),
    ]
    carriage_h = 0.02
    moving = Link("moving_finger", X_ML=X((0, 0, zc)), mass=0.12, parts=[
        *[Part(n, s, X(p), MID_GREY, collision=False) for n, s, p in bars],
        Part("carriage", Box(bar, 0.03, carriage_h),
             X((bar / 2, 0, -PANEL_H / 2 - bar - carriage_h / 2)), MID_GREY, collision=False),
        Part("glass_pad", Box(0.004, PANEL_W, PANEL_H), X((0.002, 0, 0)), visual=False,
             friction=RUBBER),
        Part("frame_collision", Box(bar, w_out, PANEL_H + 2 * bar), X((bar / 2, 0, 0)),
             visual=False, massive=False, friction=RUBBER),
    ])
    joints = [Joint("finger_sliding_joint", "prismatic", "body", "moving_finger",
                    axis=(1, 0, 0), lower=0.0, upper=TRACING_STROKE, effort=40.0,
                    velocity=0.1)]
    # Camera: +z (optical axis) = -x of the body (toward the panel), +x = -y, +y = +z (image
    # "down" points to the fingertips, image rows run along the approach direction).
    R_BC = RotationMatrix(np.array([[0, 0, -1], [-1, 0, 0], [0, 1, 0]], dtype=float))
    frames = [
        Frame("mount", "body"),
        Frame("grasp_center", "body", X((0, 0, zc))),
        Frame("finger_camera", "body", RigidTransform(R_BC, [CAMERA_WD, 0, zc])),
        Frame("pinch", "body", RigidTransform(R_BODY_PINCH, [0, 0, zc + PANEL_H / 2])),
    ]
    return Model("tracing_gripper", [body, moving], joints, frames,
                 collision_filter_groups={"gripper": ["body", "moving_finger"]},
                 comment=f"""
Osawa 2014 contour-tracing hand: a fixed finger carrying a 100 x 65 mm uniformly lit LCD
(white panel, its face is the cloth plane x = 0 of the body) and one moving finger (glass pad
in a frame, prismatic along body +x, stroke 0 - {TRACING_STROKE} m, q = 0 closed: pad on the
panel). A CMOS camera fixed to the body behind the moving finger looks along -x at the panel:
frame `finger_camera` (Drake camera convention, +z optical axis) is {CAMERA_WD} m from the
panel surface. `grasp_center` = pinch point at the pad centre; `mount` = back face, +z approach.
The moving finger's glass pad collides but has no visual (the camera sees through it).""")


# =============================================================================================
# 4b. Rotating fingertip (DC servo wrist) of the hanging hand.


def fingertip_rotator() -> Model:
    axis_z = 0.045  # rotation axis (along x) height above the mount face
    base = Link("base", mass=0.28, parts=[
        Part("mount_plate", Box(0.07, 0.05, 0.012), X((0, 0, 0.006)), DARK_GREY,
             friction=PLASTIC),
        Part("standoff", Box(0.045, 0.02, 0.014), X((-0.0025, 0, 0.019)), DARK_GREY),
        Part("servo", Box(0.045, 0.04, 0.04), X((-0.0025, 0, axis_z)), BLACK,
             collision=Box(0.043, 0.038, 0.038)),
    ])
    front = 0.038  # tool mount face above the axis
    rotor = Link("rotor", X_ML=X((0, 0, axis_z)), mass=0.12, parts=[
        Part("horn", Cylinder(0.015, 0.006), along_x((0.023, 0, 0)), MID_GREY),
        Part("side_plate", Box(0.005, 0.03, 0.04), X((0.0285, 0, 0.01)), MID_GREY),
        Part("front_plate", Box(0.06, 0.05, 0.008), X((0, 0, front - 0.004)), MID_GREY,
             friction=PLASTIC),
    ])
    joints = [Joint("rotator_joint", "revolute", "base", "rotor", axis=(1, 0, 0),
                    lower=-math.pi / 2, upper=math.pi / 2, effort=10.0, velocity=6.0,
                    damping=0.02)]
    frames = [Frame("mount", "base"), Frame("tool_mount", "rotor", X((0, 0, front)))]
    return Model("fingertip_rotator", [base, rotor], joints, frames,
                 collision_filter_groups={"rotator": ["base", "rotor"]},
                 comment=f"""
Rotating fingertip of the Osawa 2014 hanging hand: a DC-servo 1-DOF wrist, 0.4 kg. Frame
`mount` = back face of `base` (welds to the arm flange, +z approach). `rotor` turns about the
base x axis ({axis_z} m in front of the mount), +-pi/2, 10 N m; frame `tool_mount` on the rotor
({axis_z + front:.3f} m in front of the mount at q = 0, same orientation) carries the
hanging_gripper's `mount`.""")


# =============================================================================================
# 5. Steam iron on a 6-axis F/T sensor.

IRON_MASS = 1.5
SOLE_L, SOLE_W, SOLE_T = 0.25, 0.12, 0.01


def _nose_box(tip, corner, x_base):
    """(x, y, yaw), (length, depth) of a box along the edge tip -> corner of the triangle
    (tip, corner, corner mirrored in y) that, with its mirror image, covers the triangle.
    Needs an obtuse tip angle; the part beyond x_base lies over the rectangle behind."""
    T, C = np.array(tip, float), np.array(corner, float)
    M = np.array([x_base, 0.0])  # the base's midpoint
    length = float(np.linalg.norm(C - T))
    e = (C - T) / length
    n = np.array([-e[1], e[0]])
    if np.dot(M - T, n) < 0:
        n = -n
    depth = float(np.dot(M - T, n))
    centre = (T + C) / 2 + n * depth / 2
    return (centre[0], centre[1], math.atan2(e[1], e[0])), (length, depth)


def iron() -> Model:
    # Body frame = `ft_sensor`: the sensor's mounting face (on the arm flange); +z points into
    # the iron, toward the soleplate.
    puck_h, post_top, post_bot = 0.03, 0.03, 0.08
    handle_z0, handle_z1 = post_bot, post_bot + 0.025
    shell_z0, shell_z1 = 0.14, 0.175
    sole_z0 = shell_z1
    sole_z1 = sole_z0 + SOLE_T
    blue = (0.55, 0.75, 0.95, 1.0)
    strut_h = shell_z0 - handle_z1
    tip = 0.05  # length of the pointed front
    parts = [
        Part("ft_sensor", Cylinder(0.04, puck_h), X((0, 0, puck_h / 2)), MID_GREY,
             density=2700.0, collision=Cylinder(0.039, puck_h - 0.002)),
        Part("post", Cylinder(0.015, post_bot - post_top),
             X((0, 0, (post_top + post_bot) / 2)), MID_GREY, density=2700.0),
        Part("handle", Box(0.14, 0.03, handle_z1 - handle_z0),
             X((0, 0, (handle_z0 + handle_z1) / 2)), DARK_GREY, density=1200.0),
        Part("strut_front", Box(0.02, 0.03, strut_h),
             X((0.06, 0, (handle_z1 + shell_z0) / 2)), DARK_GREY, density=1200.0),
        Part("strut_back", Box(0.02, 0.03, strut_h),
             X((-0.06, 0, (handle_z1 + shell_z0) / 2)), DARK_GREY, density=1200.0),
        Part("shell", Box(SOLE_L - tip - 0.01, SOLE_W - 0.01, shell_z1 - shell_z0),
             X((-tip / 2, 0, (shell_z0 + shell_z1) / 2)), blue, density=600.0),
        Part("soleplate", Box(SOLE_L - tip, SOLE_W, SOLE_T),
             X((-tip / 2, 0, (sole_z0 + sole_z1) / 2)), LIGHT_GREY, density=2700.0,
             friction=SOLEPLATE),
    ]
    # Pointed front: the triangle in front of the rectangular soleplate (and shell) is
    # covered by two boxes, one along each slanted edge (their bottoms are coplanar with
    # the soleplate's).
    sole_zc, shell_zc = (sole_z0 + sole_z1) / 2, (shell_z0 + shell_z1) / 2
    x_rect = SOLE_L / 2 - tip
    for side, label in ((1, "left"), (-1, "right")):
        pose, size = _nose_box((SOLE_L / 2, 0), (x_rect, side * SOLE_W / 2), x_rect)
        parts.append(Part(f"nose_{label}", Box(*size, SOLE_T),
                          X((*pose[:2], sole_zc), (0, 0, pose[2])), LIGHT_GREY,
                          density=2700.0, friction=SOLEPLATE))
        pose, size = _nose_box((SOLE_L / 2 - 0.012, 0),
                               (x_rect - 0.005, side * (SOLE_W - 0.01) / 2), x_rect - 0.005)
        parts.append(Part(f"nose_shell_{label}", Box(*size, shell_z1 - shell_z0),
                          X((*pose[:2], shell_zc), (0, 0, pose[2])), blue, density=600.0,
                          collision=False))
    body = Link("iron_body", mass=IRON_MASS, parts=parts)
    frames = [
        Frame("ft_sensor", "iron_body"),
        Frame("soleplate", "iron_body", X((0, 0, sole_z1))),
    ]
    return Model("iron", [body], [], frames, comment=f"""
Steam iron (1.5 kg including the sensor's tool side) mounted through a 6-axis force/torque
sensor. One body `iron_body`; its frame = frame `ft_sensor`: the sensor's mounting face, welded
to the arm flange, +z pointing from the flange into the iron (toward the soleplate). Frame
`soleplate` = centre of the soleplate's bottom surface, {sole_z1:.3f} m along +z, +z pointing
out of the soleplate, x along the iron's long axis (pointed front at +x). Soleplate
{SOLE_L} x {SOLE_W} m.""")


# =============================================================================================
# 6. Scene.


def floor() -> Model:
    return Model("floor", [Link("floor", mass=500.0, parts=[
        Part("slab", Box(8.0, 8.0, 0.1), X((0, 0, -0.05)), LIGHT_GREY, friction=WOOD),
    ])], comment="Floor slab 8 x 8 x 0.1 m; top surface at z = 0 of the model/link frame. "
                 "Nominal mass; weld `floor::floor` to the world.")


def table() -> Model:
    top_z, top_t = 0.75, 0.04
    lx, ly = 1.2, 0.8
    leg = 0.05
    wood = (0.62, 0.47, 0.32, 1.0)
    parts = [Part("top", Box(lx, ly, top_t), X((0, 0, top_z - top_t / 2)), wood,
                  density=650.0, friction=WOOD)]
    leg_h = top_z - top_t
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        parts.append(Part(f"leg{i + 1}", Box(leg, leg, leg_h),
                          X((sx * (lx / 2 - 0.05), sy * (ly / 2 - 0.05), leg_h / 2)), MID_GREY,
                          density=1500.0, friction=METAL))  # hollow steel square tube
    return Model("table", [Link("table", mass=30.0, parts=parts)],
                 frames=[Frame("top_center", "table", X((0, 0, top_z)))],
                 comment=f"Table: top {lx} x {ly} x {top_t} m, top surface at z = {top_z} m; "
                         "frame `top_center`; model/link frame at the floor, centred.")


def ironing_board() -> Model:
    lx, ly, t = 1.22, 0.38, 0.03
    top_z = 0.90
    r = 0.012
    cover = (0.78, 0.82, 0.9, 1.0)
    parts = [Part("board", Box(lx, ly, t), X((0, 0, top_z - t / 2)), cover, density=350.0,
                  friction=Friction(0.6, 0.7))]
    z_under = top_z - t - r
    for yi, y in enumerate((0.13, -0.13)):
        for li, (x0, x1) in enumerate(((-0.35, 0.30), (0.35, -0.30))):
            pose, length = segment((x0, y, r), (x1, y, z_under))
            parts.append(Part(f"leg{yi}{li}", Cylinder(r, length), pose, MID_GREY,
                              density=1200.0, friction=METAL))  # hollow steel tube
    for xi, x in enumerate((0.35, -0.35)):
        parts.append(Part(f"foot{xi}", Cylinder(r + 0.003, 0.30), along_y((x, 0, r)), BLACK,
                          density=1200.0, friction=RUBBER))
    for xi, x in enumerate((0.30, -0.30)):
        parts.append(Part(f"crossbar{xi}", Cylinder(r, 0.30), along_y((x, 0, z_under)),
                          MID_GREY, density=1200.0))
    return Model("ironing_board", [Link("ironing_board", mass=8.0, parts=parts)],
                 frames=[Frame("top_center", "ironing_board", X((0, 0, top_z)))],
                 comment=f"Ironing board {lx} x {ly} x {t} m, top at z = {top_z} m on crossed "
                         "tube legs; frame `top_center`; model/link frame at the floor.")


BASKET_OUTER = (0.55, 0.40, 0.30)
BASKET_WALL = 0.012
BASKET_BOTTOM = 0.012


def laundry_basket() -> Model:
    lx, ly, h = BASKET_OUTER
    w, b = BASKET_WALL, BASKET_BOTTOM
    blue = (0.1, 0.35, 0.8, 1.0)
    wall_h = h - b
    zc = b + wall_h / 2
    parts = [
        Part("bottom", Box(lx, ly, b), X((0, 0, b / 2)), blue, friction=PLASTIC),
        Part("wall_front", Box(w, ly, wall_h), X((lx / 2 - w / 2, 0, zc)), blue,
             friction=PLASTIC),
        Part("wall_back", Box(w, ly, wall_h), X((-lx / 2 + w / 2, 0, zc)), blue,
             friction=PLASTIC),
        Part("wall_left", Box(lx - 2 * w, w, wall_h), X((0, ly / 2 - w / 2, zc)), blue,
             friction=PLASTIC),
        Part("wall_right", Box(lx - 2 * w, w, wall_h), X((0, -ly / 2 + w / 2, zc)), blue,
             friction=PLASTIC),
    ]
    return Model("laundry_basket", [Link("laundry_basket", mass=1.5, parts=parts)],
                 frames=[Frame("inner_floor_center", "laundry_basket", X((0, 0, b))),
                         Frame("rim_inner_min", "laundry_basket", X((-lx / 2 + w, -ly / 2 + w, h))),
                         Frame("rim_inner_max", "laundry_basket", X((lx / 2 - w, ly / 2 - w, h)))],
                 comment=f"Open plastic laundry basket, outer {lx} x {ly} x {h} m, walls {w} m, "
                         f"bottom {b} m, 1.5 kg. Model/link frame at the bottom centre; frame "
                         "`inner_floor_center` on the inner floor surface; frames "
                         "`rim_inner_min` / `rim_inner_max` at opposite inner corners of the rim "
                         "(the opening).")


def bin_stand() -> Model:
    top_z, lx, ly = 0.40, 0.60, 0.45
    return Model("bin_stand", [Link("bin_stand", mass=12.0, parts=[
        Part("block", Box(lx, ly, top_z), X((0, 0, top_z / 2)), MID_GREY, friction=PLASTIC),
    ])], frames=[Frame("top_center", "bin_stand", X((0, 0, top_z)))],
        comment=f"Low stand for the bin-picking basket, {lx} x {ly} x {top_z} m (12 kg), so "
                "that the arm reaches its floor from above; model/link frame at the bottom "
                "centre, frame `top_center` on top.")


def pedestal() -> Model:
    h = 0.60
    return Model("pedestal", [Link("pedestal", mass=40.0, parts=[
        Part("column", Box(0.3, 0.3, h), X((0, 0, h / 2)), DARK_GREY, friction=METAL),
    ])], frames=[Frame("top_center", "pedestal", X((0, 0, h)))],
        comment="Robot pedestal 0.3 x 0.3 x 0.6 m (steel, 40 kg); model/link frame at the "
                "bottom centre; frame `top_center` on top (the arm's base welds here).")


# =============================================================================================
# 7. Front-loading washing machine (one rigid body, welded).

WASHER_W, WASHER_D, WASHER_H = 0.60, 0.60, 0.85
WASHER_T = 0.02  # panel thickness
DOOR_R = 0.15  # door opening radius (diameter 0.30 m)
DOOR_Z = 0.45  # door centre height
DRUM_R = 0.25  # drum inner radius (diameter 0.50 m)
DRUM_DEPTH = 0.35
DRUM_WALL = 0.01
N_SEGMENTS = 24
RING_SQUARE = 0.20  # the front framing boxes leave a square of this half-width open
RING_R_OUT = 0.29  # annular ring outer (inscribed) radius, >= RING_SQUARE * sqrt(2)
TAG_BLACK = 0.10  # AprilTag black square side
TAG_CELLS = 8  # tag36h11: 6 x 6 data + 1 black border cell on each side
TAG_TOTAL = TAG_BLACK * (TAG_CELLS + 2) / TAG_CELLS  # plus one white cell of quiet zone
TAG_X = 0.15
TAG_LIFT = 0.001


def washer() -> Model:
    hw, hd, H, t = WASHER_W / 2, WASHER_D / 2, WASHER_H, WASHER_T
    x_front_in = hd - t  # inner face of the front panel
    x_back_drum = x_front_in - DRUM_DEPTH
    dark = (0.3, 0.3, 0.32, 1.0)
    seal = (0.55, 0.55, 0.57, 1.0)
    parts: list[Part] = []

    def cabinet(name, size, xyz):
        parts.append(Part(name, Box(*size), X(xyz), CABINET_WHITE, friction=METAL))

    inner_h = H - 2 * t
    cabinet("bottom", (WASHER_D, WASHER_W, t), (0, 0, t / 2))
    cabinet("top", (WASHER_D, WASHER_W, t), (0, 0, H - t / 2))
    cabinet("side_left", (WASHER_D, t, inner_h), (0, hw - t / 2, H / 2))
    cabinet("side_right", (WASHER_D, t, inner_h), (0, -hw + t / 2, H / 2))
    cabinet("back", (t, WASHER_W - 2 * t, inner_h), (-hd + t / 2, 0, H / 2))
    # Front panel: framing boxes around a square opening, then an annular ring of boxes.
    xf = hd - t / 2
    a = RING_SQUARE
    inner_w = hw - t  # between the side panels
    cabinet("front_left", (t, inner_w - a, inner_h), (xf, (a + inner_w) / 2, H / 2))
    cabinet("front_right", (t, inner_w - a, inner_h), (xf, -(a + inner_w) / 2, H / 2))
    z_lo, z_hi = DOOR_Z - a, DOOR_Z + a
    cabinet("front_bottom", (t, 2 * a, z_lo - t), (xf, 0, (t + z_lo) / 2))
    cabinet("front_top", (t, 2 * a, H - t - z_hi), (xf, 0, (z_hi + H - t) / 2))
    assert a * math.sqrt(2) + 1e-3 <= RING_R_OUT
    ring_tangential = 2 * RING_R_OUT * math.tan(math.pi / N_SEGMENTS) + 0.002
    assert math.hypot(RING_R_OUT, ring_tangential / 2) < hw, "ring must stay inside"
    r_mid = (DOOR_R + RING_R_OUT) / 2
    step = 2 * math.pi / N_SEGMENTS
    for k in range(N_SEGMENTS):
        th = k * step - math.pi / 2  # k = 0: straight down (the door's lower lip)
        parts.append(Part(
            f"ring{k:02d}", Box(t, RING_R_OUT - DOOR_R, ring_tangential),
            X((xf, r_mid * math.cos(th), DOOR_Z + r_mid * math.sin(th)), (th, 0, 0)),
            CABINET_WHITE, friction=METAL))
    # Door seal: a grey gasket ring standing 4 mm proud of the front face around the opening.
    # It collides (cloth hanging over the lip lies on it, not inside it), but adds no mass.
    seal_out = DOOR_R + 0.035
    for k in range(N_SEGMENTS):
        th = k * step - math.pi / 2
        rm = (DOOR_R + seal_out) / 2
        parts.append(Part(
            f"seal{k:02d}", Box(0.004, seal_out - DOOR_R,
                                2 * seal_out * math.tan(math.pi / N_SEGMENTS) + 0.001),
            X((hd + 0.002, rm * math.cos(th), DOOR_Z + rm * math.sin(th)), (th, 0, 0)),
            seal, friction=RUBBER, massive=False))
    # Drum: staves tangent to the drum cylinder (inner faces at DRUM_R), and a back disk.
    r_stave = DRUM_R + DRUM_WALL / 2
    stave_w = 2 * (DRUM_R + DRUM_WALL) * math.tan(math.pi / N_SEGMENTS) + 0.001
    x_drum_mid = (x_front_in + x_back_drum) / 2
    for k in range(N_SEGMENTS):
        th = k * step - math.pi / 2  # k = 0: the drum floor, flat at z = DOOR_Z - DRUM_R
        parts.append(Part(
            f"stave{k:02d}", Box(DRUM_DEPTH, DRUM_WALL, stave_w),
            X((x_drum_mid, r_stave * math.cos(th), DOOR_Z + r_stave * math.sin(th)),
              (th, 0, 0)),
            dark, friction=METAL))
    parts.append(Part("drum_back", Cylinder(DRUM_R + DRUM_WALL, DRUM_WALL),
                      along_x((x_back_drum - DRUM_WALL / 2, 0, DOOR_Z)), dark, friction=METAL))
    # Control panel strip (visual only) and the AprilTag on the top panel.
    parts.append(Part("control_panel", Box(0.003, WASHER_W - 0.06, 0.06),
                      X((hd + 0.0015, 0, H - t - 0.045)), DARK_GREY, collision=False,
                      massive=False))
    parts.append(Part("apriltag", Mesh("apriltag_quad.obj"), X((TAG_X, 0, H + TAG_LIFT)),
                      collision=False, massive=False))
    link = Link("washer", mass=70.0, parts=parts)
    frames = [
        Frame("drum_opening_center", "washer", X((hd, 0, DOOR_Z))),
        Frame("drum_center", "washer", X((x_drum_mid, 0, DOOR_Z))),
        Frame("apriltag", "washer", X((TAG_X, 0, H + TAG_LIFT))),
    ]
    return Model("washer", [link], [], frames, comment=f"""
Front-loading washing machine {WASHER_W} (W, y) x {WASHER_D} (D, x) x {WASHER_H} (H) m, one
rigid body `washer` (weld it to the world). Model/link frame at the bottom centre of the
cabinet footprint; the FRONT face is at x = +{hd} (the door looks along +x).
Door opening: diameter {2 * DOOR_R} m (a {N_SEGMENTS}-gon with inscribed radius {DOOR_R}),
centre at z = {DOOR_Z} m. Drum: inner diameter {2 * DRUM_R} m x {DRUM_DEPTH} m deep, coaxial
(axis along x), from x = {x_back_drum:.3f} (back disk) to x = {x_front_in:.3f} (front panel);
drum floor at z = {DOOR_Z - DRUM_R:.3f}, below the door's lower lip at z = {DOOR_Z - DOOR_R:.3f}.
Hollow shapes are built from boxes: the front panel from framing boxes and a ring of
{N_SEGMENTS} boxes (r {DOOR_R} .. {RING_R_OUT}), the drum from {N_SEGMENTS} staves and a back disk.
Frames: `drum_opening_center` (centre of the opening on the front face, +x out of the washer,
+z up), `drum_center` (centre of the drum volume), `apriltag` (tag centre, z up, x to the
front). AprilTag tag36h11 id 0, black square {TAG_BLACK} m ({TAG_TOTAL} m with its white
border), {TAG_LIFT * 1000:.0f} mm above the top panel at x = {TAG_X}, y = 0.""")


def write_apriltag(directory: Path) -> None:
    """tag36h11 id 0 as a PNG (one white cell of quiet zone) and a textured OBJ quad.

    Texture orientation: image columns (u, left to right) run along the washer's +x (toward
    the front), image rows upward (v) along +y. So the frame `apriltag` (x to the front, y to
    the washer's left, z up) is the tag's conventional frame (x right, y up, z out of the tag),
    as OpenCV's ArUco and the AprilTag ROS conventions use.
    """
    import cv2

    cell_px = 50
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    marker = cv2.aruco.generateImageMarker(dictionary, 0, TAG_CELLS * cell_px)
    image = cv2.copyMakeBorder(marker, cell_px, cell_px, cell_px, cell_px,
                               cv2.BORDER_CONSTANT, value=255)
    cv2.imwrite(str(directory / "apriltag_36h11_0.png"), image)
    h = TAG_TOTAL / 2
    obj = f"""# AprilTag tag36h11 id 0 quad, GENERATED by models/tools/generate_models.py
# {TAG_TOTAL} m square (black square {TAG_BLACK} m), in its own xy plane, normal +z.
mtllib apriltag_quad.mtl
o apriltag
v {-h} {-h} 0
v {h} {-h} 0
v {h} {h} 0
v {-h} {h} 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl apriltag
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""
    mtl = """# GENERATED by models/tools/generate_models.py
newmtl apriltag
Ka 1 1 1
Kd 1 1 1
Ks 0 0 0
d 1
illum 1
map_Kd apriltag_36h11_0.png
"""
    (directory / "apriltag_quad.obj").write_text(obj)
    (directory / "apriltag_quad.mtl").write_text(mtl)


# =============================================================================================

MODELS = {
    "arm/cobot_a0509.sdf": lambda: cobot(A0509),
    "arm/cobot_a0912.sdf": lambda: cobot(A0912),
    "grippers/parallel_gripper.sdf": wide_parallel_gripper,
    "grippers/tracing_gripper.sdf": tracing_gripper,
    "grippers/hanging_gripper.sdf": hanging_gripper,
    "grippers/fingertip_rotator.sdf": fingertip_rotator,
    "iron/iron.sdf": iron,
    "scene/floor.sdf": floor,
    "scene/table.sdf": table,
    "scene/ironing_board.sdf": ironing_board,
    "scene/laundry_basket.sdf": laundry_basket,
    "scene/pedestal.sdf": pedestal,
    "scene/bin_stand.sdf": bin_stand,
    "washer/washer.sdf": washer,
}


def generate(out_dir: Path = MODELS_DIR, *, tag: bool = True) -> dict[str, str]:
    """Writes every model under ``out_dir``; returns {relative path: SDF text}."""
    texts = {}
    for rel, make in MODELS.items():
        path = out_dir / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        text = model_to_sdf(make())
        path.write_text(text)
        texts[rel] = text
    if tag:
        write_apriltag(out_dir / "washer")
    return texts


if __name__ == "__main__":
    for rel in generate():
        print("wrote", MODELS_DIR / rel)

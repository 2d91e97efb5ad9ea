"""A tiny SDFormat writer for rigid models built from primitive shapes.

Each link is a list of :class:`Part` s (box, cylinder, sphere, capsule or a visual-only mesh)
posed in the link frame. A part can be drawn, collide, and carry mass. The link's inertia is
the sum of its massive parts' solid inertias (Drake's ``CalcSpatialInertia``), shifted and
re-expressed into the link frame and scaled to the link's mass, so the mass, centre of mass
and inertia written to the SDF are consistent with the geometry by construction.

Used by ``generate_models.py``; not imported at run time by anything else.
"""

from __future__ import annotations

import dataclasses as dc
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Shape, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import CalcSpatialInertia, SpatialInertia

Rgba = tuple[float, float, float, float]


@dc.dataclass
class Friction:
    """Coulomb friction for Drake point contact (mu_static >= mu_dynamic)."""

    mu_dynamic: float
    mu_static: float


@dc.dataclass
class Mesh:
    """A visual-only mesh (OBJ) referenced by a URI relative to the SDF file."""

    uri: str
    scale: float = 1.0


@dc.dataclass
class Part:
    """One primitive of a link, posed in the link frame.

    ``collision`` may be ``True`` (collide with the same shape), ``False``, or a different
    (usually slightly smaller) shape used for collision at the same pose.
    """

    name: str
    shape: Shape | Mesh
    X: RigidTransform = dc.field(default_factory=RigidTransform)
    color: Rgba | None = None
    visual: bool = True
    collision: bool | Shape = True
    massive: bool = True
    density: float = 1.0  # relative (or absolute, if the link gives no mass)
    friction: Friction | None = None


@dc.dataclass
class Link:
    name: str
    parts: list[Part]
    X_ML: RigidTransform = dc.field(default_factory=RigidTransform)  # pose in the model frame
    mass: float | None = None  # None: densities are absolute (kg/m^3)


@dc.dataclass
class Joint:
    name: str
    type: str  # revolute | prismatic | fixed
    parent: str
    child: str
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0
    damping: float = 0.0


@dc.dataclass
class Frame:
    name: str
    attached_to: str
    X: RigidTransform = dc.field(default_factory=RigidTransform)


@dc.dataclass
class Model:
    name: str
    links: list[Link]
    joints: list[Joint] = dc.field(default_factory=list)
    frames: list[Frame] = dc.field(default_factory=list)
    collision_filter_groups: dict[str, Sequence[str]] = dc.field(default_factory=dict)
    comment: str = ""


# ---------------------------------------------------------------------------------------------
# Poses and shapes.


def X(xyz: Sequence[float] = (0, 0, 0), rpy: Sequence[float] = (0, 0, 0)) -> RigidTransform:
    return RigidTransform(RollPitchYaw(np.asarray(rpy, float)), np.asarray(xyz, float))


def along_x(xyz: Sequence[float]) -> RigidTransform:
    """Pose that turns a cylinder/capsule (axis z) to lie along x."""
    return RigidTransform(RotationMatrix.MakeYRotation(math.pi / 2), np.asarray(xyz, float))


def along_y(xyz: Sequence[float]) -> RigidTransform:
    """Pose that turns a cylinder/capsule (axis z) to lie along y."""
    return RigidTransform(RotationMatrix.MakeXRotation(math.pi / 2), np.asarray(xyz, float))


def segment(a: Sequence[float], b: Sequence[float]) -> tuple[RigidTransform, float]:
    """Pose and length of a cylinder (axis z) from point a to point b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.linalg.norm(d))
    z = d / length
    # Any frame whose z is the segment direction.
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = RotationMatrix(np.column_stack([x, y, z]))
    return RigidTransform(R, (a + b) / 2), length


def _num(v: float) -> str:
    if abs(v) < 1e-13:
        return "0"
    s = f"{v:.12f}".rstrip("0").rstrip(".")
    return s if s not in ("-0", "") else "0"


def _sig(v: float) -> str:
    """Inertia values: six significant digits (they span 1e-6 .. 1e2)."""
    return "0" if abs(v) < 1e-15 else f"{v:.6g}"


def pose_text(Xp: RigidTransform) -> str:
    p = Xp.translation()
    rpy = RollPitchYaw(Xp.rotation()).vector()
    return " ".join(_num(v) for v in (*p, *rpy))


def _shape_element(parent: ET.Element, shape: Shape | Mesh) -> None:
    g = ET.SubElement(parent, "geometry")
    if isinstance(shape, Box):
        e = ET.SubElement(g, "box")
        ET.SubElement(e, "size").text = " ".join(
            _num(v) for v in (shape.width(), shape.depth(), shape.height())
        )
    elif isinstance(shape, Cylinder):
        e = ET.SubElement(g, "cylinder")
        ET.SubElement(e, "radius").text = _num(shape.radius())
        ET.SubElement(e, "length").text = _num(shape.length())
    elif isinstance(shape, Capsule):
        e = ET.SubElement(g, "capsule")
        ET.SubElement(e, "radius").text = _num(shape.radius())
        ET.SubElement(e, "length").text = _num(shape.length())
    elif isinstance(shape, Sphere):
        e = ET.SubElement(g, "sphere")
        ET.SubElement(e, "radius").text = _num(shape.radius())
    elif isinstance(shape, Mesh):
        e = ET.SubElement(g, "mesh")
        ET.SubElement(e, "uri").text = shape.uri
        ET.SubElement(e, "scale").text = " ".join([_num(shape.scale)] * 3)
    else:
        raise TypeError(f"unsupported shape {shape!r}")


# ---------------------------------------------------------------------------------------------
# Inertia.


def link_inertia(link: Link) -> SpatialInertia:
    """M_LLo_L: the link's spatial inertia about its origin, expressed in the link frame."""
    total = SpatialInertia.Zero()
    for part in link.parts:
        if not part.massive:
            continue
        if isinstance(part.shape, Mesh):
            raise ValueError(f"{link.name}/{part.name}: a mesh part cannot carry mass here")
        M_SSo_S = CalcSpatialInertia(part.shape, part.density)
        M_SSo_L = M_SSo_S.ReExpress(part.X.rotation())
        M_SLo_L = M_SSo_L.Shift(-part.X.translation())
        total += M_SLo_L
    if total.get_mass() <= 0:
        raise ValueError(f"link {link.name} has no massive part")
    if link.mass is None:
        return total
    return SpatialInertia(link.mass, total.get_com(), total.get_unit_inertia())


def central_inertia(link: Link) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, p_LoLcm_L, I_Lcm_L as a 3x3) of a link."""
    M = link_inertia(link)
    p = M.get_com()
    I_cm = M.Shift(p).CalcRotationalInertia().CopyToFullMatrix3()
    return M.get_mass(), p, I_cm


# ---------------------------------------------------------------------------------------------
# XML.


def _material(parent: ET.Element, rgba: Rgba) -> None:
    m = ET.SubElement(parent, "material")
    text = " ".join(_num(v) for v in rgba)
    ET.SubElement(m, "diffuse").text = text


def _link_element(model_el: ET.Element, link: Link) -> None:
    el = ET.SubElement(model_el, "link", name=link.name)
    ET.SubElement(el, "pose").text = pose_text(link.X_ML)
    mass, p, inertia_cm = central_inertia(link)
    inertial = ET.SubElement(el, "inertial")
    ET.SubElement(inertial, "pose").text = " ".join(_num(v) for v in (*p, 0, 0, 0))
    ET.SubElement(inertial, "mass").text = _num(round(mass, 6))
    inertia = ET.SubElement(inertial, "inertia")
    for tag, (i, j) in (("ixx", (0, 0)), ("ixy", (0, 1)), ("ixz", (0, 2)),
                        ("iyy", (1, 1)), ("iyz", (1, 2)), ("izz", (2, 2))):
        ET.SubElement(inertia, tag).text = _sig(inertia_cm[i, j])
    for part in link.parts:
        if part.visual:
            v = ET.SubElement(el, "visual", name=f"{part.name}_visual")
            ET.SubElement(v, "pose").text = pose_text(part.X)
            _shape_element(v, part.shape)
            if part.color is not None:
                _material(v, part.color)
        if part.collision is not False:
            shape = part.shape if part.collision is True else part.collision
            c = ET.SubElement(el, "collision", name=f"{part.name}_collision")
            ET.SubElement(c, "pose").text = pose_text(part.X)
            _shape_element(c, shape)
            if part.friction is not None:
                props = ET.SubElement(c, "drake:proximity_properties")
                ET.SubElement(props, "drake:mu_dynamic").text = _num(part.friction.mu_dynamic)
                ET.SubElement(props, "drake:mu_static").text = _num(part.friction.mu_static)


def _joint_element(model_el: ET.Element, joint: Joint) -> None:
    el = ET.SubElement(model_el, "joint", name=joint.name, type=joint.type)
    ET.SubElement(el, "parent").text = joint.parent
    ET.SubElement(el, "child").text = joint.child
    if joint.type == "fixed":
        return
    axis = ET.SubElement(el, "axis")
    ET.SubElement(axis, "xyz").text = " ".join(_num(v) for v in joint.axis)
    limit = ET.SubElement(axis, "limit")
    ET.SubElement(limit, "lower").text = _num(joint.lower)
    ET.SubElement(limit, "upper").text = _num(joint.upper)
    # Drake adds a JointActuator for every joint whose effort limit is non-zero.
    ET.SubElement(limit, "effort").text = _num(joint.effort)
    ET.SubElement(limit, "velocity").text = _num(joint.velocity)
    dynamics = ET.SubElement(axis, "dynamics")
    ET.SubElement(dynamics, "damping").text = _num(joint.damping)


def model_to_sdf(model: Model) -> str:
    root = ET.Element("sdf", {"version": "1.9", "xmlns:drake": "http://drake.mit.edu"})
    model_el = ET.SubElement(root, "model", name=model.name)
    for link in model.links:
        _link_element(model_el, link)
    for joint in model.joints:
        _joint_element(model_el, joint)
    for frame in model.frames:
        f = ET.SubElement(model_el, "frame", name=frame.name, attached_to=frame.attached_to)
        ET.SubElement(f, "pose", relative_to=frame.attached_to).text = pose_text(frame.X)
    for group, members in model.collision_filter_groups.items():
        g = ET.SubElement(model_el, "drake:collision_filter_group", name=group)
        for member in members:
            ET.SubElement(g, "drake:member").text = member
        ET.SubElement(g, "drake:ignored_collision_filter_group").text = group
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    header = '<?xml version="1.0"?>\n'
    header += "<!-- GENERATED by models/tools/generate_models.py: edit that, not this file. -->\n"
    if model.comment:
        header += "<!--\n" + model.comment.strip("\n") + "\n-->\n"
    return header + body + "\n"

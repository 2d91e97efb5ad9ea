"""The cloth's rigid colliders, read from a Drake scene graph.

Shapes are read once from the ``SceneGraphInspector`` (every geometry with the proximity role,
so the models in ``models/`` stay the single source of truth) and their poses every step from
a ``QueryObject``. Friction comes from each geometry's ``("material", "coulomb_friction")``
proximity property, as Drake's own contact uses it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pydrake.geometry as drake_geometry
from pydrake.geometry import GeometryId, QueryObject, Role, SceneGraphInspector

from systems.cloth.colliders import (
    Box,
    Capsule,
    Colliders,
    Convex,
    Cylinder,
    HalfSpace,
    Shape,
    Sphere,
)

DEFAULT_FRICTION = (0.6, 0.5)  # (static, kinetic) where a geometry declares none


@dataclass(frozen=True)
class SceneColliders:
    """Colliders packed for the solver and the scene-graph geometry behind each shape."""

    colliders: Colliders
    geometry_ids: tuple[GeometryId, ...]


def _friction(inspector: SceneGraphInspector, gid: GeometryId) -> tuple[float, float]:
    props = inspector.GetProximityProperties(gid)
    if props is not None and props.HasProperty("material", "coulomb_friction"):
        friction = props.GetProperty("material", "coulomb_friction")
        return friction.static_friction(), friction.dynamic_friction()
    return DEFAULT_FRICTION


def cloth_shape(shape, name: str, mu_static: float, mu_kinetic: float) -> Shape:
    """The cloth collider of one Drake shape; a mesh counts as its convex hull, as in
    Drake's own point contact."""
    mu = {"name": name, "mu_static": mu_static, "mu_kinetic": mu_kinetic}
    g = drake_geometry
    if isinstance(shape, g.Box):
        return Box((shape.width(), shape.depth(), shape.height()), **mu)
    if isinstance(shape, g.Sphere):
        return Sphere(shape.radius(), **mu)
    if isinstance(shape, g.Cylinder):
        return Cylinder(shape.radius(), shape.length(), **mu)
    if isinstance(shape, g.Capsule):
        return Capsule(shape.radius(), shape.length(), **mu)
    if isinstance(shape, g.HalfSpace):
        return HalfSpace(**mu)
    if isinstance(shape, g.Convex | g.Mesh):
        hull = shape.GetConvexHull()
        return Convex(np.array([hull.vertex(i) for i in range(hull.num_vertices())]), **mu)
    if isinstance(shape, g.Ellipsoid):
        u, v = np.meshgrid(np.linspace(0, np.pi, 7), np.linspace(0, 2 * np.pi, 13))
        unit = np.column_stack([(np.sin(u) * np.cos(v)).ravel(), (np.sin(u) * np.sin(v)).ravel(),
                                np.cos(u).ravel()])
        return Convex(unit * np.array([shape.a(), shape.b(), shape.c()]), **mu)
    raise ValueError(f"cloth colliders: geometry '{name}' has an unsupported shape {shape}")


def colliders_from_scene_graph(inspector: SceneGraphInspector) -> SceneColliders:
    """Every proximity geometry of the scene graph as a cloth collider."""
    shapes, ids = [], []
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        if inspector.IsDeformableGeometry(gid):
            continue
        shapes.append(cloth_shape(inspector.GetShape(gid), inspector.GetName(gid),
                                  *_friction(inspector, gid)))
        ids.append(gid)
    return SceneColliders(Colliders.from_shapes(shapes), tuple(ids))


def collider_poses(query_object: QueryObject, geometry_ids: tuple[GeometryId, ...]) -> np.ndarray:
    """(S, 4, 4) poses X_WS of the colliders' geometries now."""
    X = np.empty((len(geometry_ids), 4, 4))
    for k, gid in enumerate(geometry_ids):
        X[k] = query_object.GetPoseInWorld(gid).GetAsMatrix4()
    return X


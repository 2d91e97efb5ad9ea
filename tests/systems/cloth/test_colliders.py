"""Signed distances of the collision shapes."""

import numpy as np
import pytest

from systems.cloth.colliders import (
    Box,
    Capsule,
    Colliders,
    Convex,
    Cylinder,
    HalfSpace,
    Sphere,
    signed_distance,
)

from .station_geometry import pose, rot_x


def sd(shape, points, X=None):
    col = Colliders.from_shapes([shape])
    X = np.eye(4) if X is None else X
    return signed_distance(col, X[None], np.asarray(points, dtype=float))


def test_halfspace_and_posed_box():
    assert sd(HalfSpace(), [[0, 0, 0.1], [5, 5, -0.2]]) == pytest.approx([0.1, -0.2])
    X = pose((1.0, 0.0, 0.0), rot_x(np.pi / 2))
    d = sd(Box((0.2, 0.4, 0.6)), [[1.0, 0.0, 0.0], [1.0, 0.5, 0.0], [1.0, 0.0, 0.3]], X)
    # rotated 90° about x: the box's z (0.3 half) now lies along world y
    assert d == pytest.approx([-0.1, 0.2, 0.1])


def test_sphere_capsule_convex():
    assert sd(Sphere(0.1), [[0.3, 0, 0], [0, 0, 0.05]]) == pytest.approx([0.2, -0.05])
    assert sd(Capsule(0.05, 0.2), [[0, 0, 0.25], [0.1, 0, 0.0]]) == pytest.approx([0.1, 0.05])
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.1
    assert sd(Convex(cube), [[0, 0, 0], [0.3, 0, 0]]) == pytest.approx([-0.1, 0.2])


def test_solid_and_hollow_cylinder():
    solid = Cylinder(0.2, 0.4)
    assert sd(solid, [[0, 0, 0], [0.3, 0, 0], [0, 0, 0.3]]) == pytest.approx([-0.2, 0.1, 0.1])
    drum = Cylinder(0.2, 0.4, inside=True, wall_m=0.02)
    # inside the drum is free space: positive distance to the wall or the back
    d = sd(drum, [[0, 0, 0], [0.15, 0, 0], [0, 0, -0.15], [0, 0, 0.5], [0.25, 0, 0]])
    assert d == pytest.approx([0.2, 0.05, 0.05, np.hypot(0.2, 0.3), 0.03])
    assert sd(drum, [[0.21, 0, 0]])[0] < 0, "inside the wall"


def test_bad_shape_sizes_fail_with_the_name():
    with pytest.raises(ValueError, match=r"lid\.size_m"):
        Colliders.from_shapes([Box((0.1, -0.2, 0.1), name="lid")])
    with pytest.raises(ValueError, match=r"drum\.radius_m"):
        Colliders.from_shapes([Cylinder(0.0, 0.3, name="drum")])

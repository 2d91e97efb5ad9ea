"""Hand-built rigid colliders matching the station's furniture (what the Drake wrapper will
read from the scene graph), for the cloth tests."""

from __future__ import annotations

import numpy as np

from systems.cloth.colliders import Box, Colliders, Cylinder, HalfSpace, Shape

TABLE_TOP_Z = 0.75
BOARD_TOP_Z = 0.90
BASKET_OUTER = (0.55, 0.40, 0.30)
BASKET_WALL = 0.012
DRUM_RADIUS = 0.25
DRUM_DEPTH = 0.35
DOOR_CENTRE_Z = 0.45


def pose(xyz=(0.0, 0.0, 0.0), R=None) -> np.ndarray:
    X = np.eye(4)
    if R is not None:
        X[:3, :3] = R
    X[:3, 3] = xyz
    return X


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def build(shapes_and_poses: list[tuple[Shape, np.ndarray]]) -> tuple[Colliders, np.ndarray]:
    shapes = [s for s, _ in shapes_and_poses]
    return Colliders.from_shapes(shapes), np.array([X for _, X in shapes_and_poses])


def floor() -> list[tuple[Shape, np.ndarray]]:
    return [(HalfSpace(name="floor"), pose())]


def table(tilt_rad: float = 0.0, mu: float = 0.6) -> list[tuple[Shape, np.ndarray]]:
    """Table top 1.2 × 0.8 × 0.04 m, top face at z = 0.75 (tilted about x through its top
    centre)."""
    R = rot_x(tilt_rad)
    centre = np.array([0.0, 0.0, TABLE_TOP_Z]) + R @ np.array([0.0, 0.0, -0.02])
    return [(Box((1.2, 0.8, 0.04), name="table", mu_static=mu, mu_kinetic=mu), pose(centre, R))]


def ironing_board() -> list[tuple[Shape, np.ndarray]]:
    return [(Box((1.22, 0.38, 0.03), name="board"), pose((0.0, 0.0, BOARD_TOP_Z - 0.015)))]


def basket(centre_xy=(0.0, 0.0)) -> list[tuple[Shape, np.ndarray]]:
    """Open box, outer 0.55 × 0.40 × 0.30 m, walls 0.012 m, standing on the floor."""
    L, W, H = BASKET_OUTER
    t = BASKET_WALL
    cx, cy = centre_xy
    return [
        (Box((L, W, t), name="basket_bottom"), pose((cx, cy, t / 2))),
        (Box((L, t, H), name="basket_wall_py"), pose((cx, cy + W / 2 - t / 2, H / 2))),
        (Box((L, t, H), name="basket_wall_ny"), pose((cx, cy - W / 2 + t / 2, H / 2))),
        (Box((t, W - 2 * t, H), name="basket_wall_px"), pose((cx + L / 2 - t / 2, cy, H / 2))),
        (Box((t, W - 2 * t, H), name="basket_wall_nx"), pose((cx - L / 2 + t / 2, cy, H / 2))),
    ]


def washer() -> list[tuple[Shape, np.ndarray]]:
    """Front panel in x ∈ [−0.02, 0] with a 0.27 m square door opening centred at
    z = 0.45 (inscribed in the Ø 0.30 m door); drum Ø 0.50 × 0.35 m behind it, axis along
    +x, open towards the door."""
    h = 0.135
    zc = DOOR_CENTRE_Z
    panel = [
        (Box((0.02, 0.60, zc - h), name="panel_low"), pose((-0.01, 0.0, (zc - h) / 2))),
        (Box((0.02, 0.60, 0.85 - zc - h), name="panel_high"),
         pose((-0.01, 0.0, (0.85 + zc + h) / 2))),
        (Box((0.02, 0.30 - h, 2 * h), name="panel_left"), pose((-0.01, (0.30 + h) / 2, zc))),
        (Box((0.02, 0.30 - h, 2 * h), name="panel_right"), pose((-0.01, -(0.30 + h) / 2, zc))),
    ]
    drum = (Cylinder(DRUM_RADIUS, DRUM_DEPTH, inside=True, wall_m=0.02, name="drum"),
            pose((DRUM_DEPTH / 2, 0.0, zc), rot_y(-np.pi / 2)))
    return [*panel, drum]


def drum_local(points: np.ndarray) -> np.ndarray:
    """Points in the drum's frame (z along the drum axis, out of the door)."""
    X = washer()[-1][1]
    return (points - X[:3, 3]) @ X[:3, :3]

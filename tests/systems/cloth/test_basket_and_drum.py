"""Garments dropped into the basket, and thrown through the washer door, end inside."""

import numpy as np

from systems.cloth.folding import fold_layout
from systems.cloth.garments import GARMENTS
from systems.cloth.model import build_model
from systems.cloth.scenes import drop_into_basket
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

from .station_geometry import (
    BASKET_OUTER,
    BASKET_WALL,
    DOOR_CENTRE_Z,
    DRUM_DEPTH,
    DRUM_RADIUS,
    basket,
    build,
    drum_local,
    floor,
    washer,
)


def test_garment_dropped_into_basket_ends_inside():
    colliders, X_WS = build(floor() + basket())
    L, W, H = BASKET_OUTER
    inner = np.array([L, W]) - 2 * BASKET_WALL
    scene = drop_into_basket([GARMENTS["t_shirt"]], colliders, X_WS, (0.0, 0.0, H), inner,
                             seed=4, settle_s=2.0)
    x = scene.state.positions
    assert np.all(np.abs(x[:, 0]) < inner[0] / 2)
    assert np.all(np.abs(x[:, 1]) < inner[1] / 2)
    assert np.all(x[:, 2] > BASKET_WALL) and np.all(x[:, 2] < H)
    assert np.linalg.norm(scene.state.velocities, axis=1).max() < 0.2


def test_towel_thrown_through_the_washer_door_ends_inside_the_drum():
    colliders, X_WS = build(floor() + washer())
    model = build_model([GARMENTS["towel"]])
    xy, z = model.mesh.uv.copy(), np.zeros(model.n_particles)
    xy, z, _ = fold_layout(xy, z, np.zeros(2), np.array([1.0, 0.0]), 0.005)
    xy, z, _ = fold_layout(xy, z, np.zeros(2), np.array([0.0, 1.0]), 0.005)
    xy -= 0.5 * (xy.min(0) + xy.max(0))
    x = np.column_stack([xy[:, 0] - 0.17, xy[:, 1], DOOR_CENTRE_Z + z - 0.01])
    state = ClothState.at_rest(model, x)
    state = ClothState(state.positions, np.tile([2.2, 0.0, 0.6], (model.n_particles, 1)),
                       state.rest_length, state.rest_angle)
    params = ClothParams(self_collision=True)
    for _ in range(200):
        state = step(model, state, params, colliders, X_WS, 0.01).state
    p = drum_local(state.positions)
    rho = np.hypot(p[:, 0], p[:, 1])
    assert np.all(rho < DRUM_RADIUS)
    assert np.all(np.abs(p[:, 2]) < DRUM_DEPTH / 2)

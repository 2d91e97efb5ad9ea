"""Shapes that move between steps drag the cloth lying on them by friction."""

import numpy as np
import pytest

from systems.cloth.colliders import Box
from systems.cloth.garments import GARMENTS
from systems.cloth.model import build_model
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

from .station_geometry import build, pose, rot_x


@pytest.mark.parametrize("mu, carried", [(0.6, True), (0.0, False)])
def test_a_sliding_tray_carries_the_cloth_by_friction(mu, carried):
    colliders, _ = build([(Box((1.0, 1.0, 0.02), name="tray", mu_static=mu, mu_kinetic=mu),
                           pose())])
    model = build_model([GARMENTS["osawa_rectangle"]])
    t = model.thickness.max()
    state = ClothState.at_rest(model, model.mesh.rest_positions + np.array([0, 0, 0.01 + t / 2]))
    params = ClothParams()
    start = state.positions.mean(axis=0)
    X_prev = pose()
    for k in range(1, 101):  # 0.2 m/s along x for 1 s, gently accelerated
        s = min(1.0, k / 20)
        X = pose((X_prev[0, 3] + 0.002 * s, 0.0, 0.0))
        state = step(model, state, params, colliders, X[None], 0.01, X_WS_prev=X_prev[None]).state
        X_prev = X
    moved = state.positions.mean(axis=0)[0] - start[0]
    if carried:
        assert moved == pytest.approx(X_prev[0, 3], abs=0.01)
    else:
        assert abs(moved) < 0.01


def test_a_tilting_box_keeps_the_cloth_out():
    colliders, _ = build([(Box((0.6, 0.6, 0.05), name="lid"), pose())])
    model = build_model([GARMENTS["osawa_circle"]])
    t = model.thickness.max()
    state = ClothState.at_rest(model, model.mesh.rest_positions + np.array([0, 0, 0.025 + t / 2]))
    params = ClothParams()
    X_prev = pose()
    for k in range(1, 51):  # tilt to 10° in 0.5 s
        X = pose(R=rot_x(np.radians(10.0) * k / 50))
        state = step(model, state, params, colliders, X[None], 0.01, X_WS_prev=X_prev[None]).state
        X_prev = X
        p = (state.positions - X[:3, 3]) @ X[:3, :3]
        inside = (np.abs(p[:, 0]) < 0.3) & (np.abs(p[:, 1]) < 0.3) & (p[:, 2] < 0.025 - t)
        assert not inside.any()

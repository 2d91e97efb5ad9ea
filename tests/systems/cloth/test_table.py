"""A towel dropped on the table settles above it; friction holds it on a 10° slope."""

import numpy as np

from systems.cloth.garments import GARMENTS
from systems.cloth.model import build_model
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

from .station_geometry import TABLE_TOP_Z, build, floor, rot_x, table


def test_towel_dropped_on_table_comes_to_rest_above_it():
    colliders, X_WS = build(floor() + table())
    model = build_model([GARMENTS["towel"]])
    R = rot_x(0.3)
    x = model.mesh.rest_positions @ R.T + [0.05, 0.0, TABLE_TOP_Z + 0.25]
    state = ClothState.at_rest(model, x)
    params = ClothParams()
    lowest = np.inf
    for _ in range(500):  # 5 s
        state = step(model, state, params, colliders, X_WS, 0.01).state
        lowest = min(lowest, state.positions[:, 2].min())
    t = model.thickness.max()
    assert lowest > TABLE_TOP_Z - t, "no particle below the table top by more than t"
    assert np.linalg.norm(state.velocities, axis=1).max() < 0.01, "at rest within 5 s"
    assert np.all(state.positions[:, 2] < TABLE_TOP_Z + 0.05), "lying on the table"


def _slide_on_slope(mu: float, seconds: float) -> float:
    tilt = np.radians(10.0)
    colliders, X_WS = build(table(tilt_rad=tilt, mu=mu))
    model = build_model([GARMENTS["towel"]])
    R = rot_x(tilt)
    t = model.thickness.max()
    x = (model.mesh.rest_positions + np.array([0, 0, 0.5 * t])) @ R.T + [0, 0, TABLE_TOP_Z]
    state = ClothState.at_rest(model, x)
    start = state.positions.mean(axis=0)
    params = ClothParams()
    for _ in range(round(seconds / 0.01)):
        state = step(model, state, params, colliders, X_WS, 0.01).state
    return float(np.linalg.norm(state.positions.mean(axis=0) - start))


def test_friction_holds_the_towel_on_a_10_degree_slope():
    assert _slide_on_slope(mu=0.6, seconds=2.0) < 0.005


def test_a_slippery_slope_lets_it_slide():
    # μ = 2·0.6·0.05/(0.6 + 0.05) ≈ 0.09 < tan 10° ≈ 0.18: it slides ~ 0.4 m/s² · t² / 2
    assert _slide_on_slope(mu=0.05, seconds=1.0) > 0.1

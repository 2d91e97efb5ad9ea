"""Ironing along one of two wrinkles removes it and leaves the other."""

import numpy as np
import pytest

from systems.cloth.garments import GARMENTS
from systems.cloth.ironing import Soleplate, iron_press
from systems.cloth.scenes import wrinkled_on_board
from systems.cloth.solver import step

from .station_geometry import BOARD_TOP_Z, build, floor, ironing_board, pose


def _heights(scene, state):
    wid = scene.ground_truth["wrinkle_id"]
    z = state.positions[:, 2] - BOARD_TOP_Z - 0.5 * scene.model.thickness
    return np.array([z[wid == k].max() for k in range(wid.max() + 1)])


def _iron_pose(p, tangent, z):
    x = np.array([tangent[0], tangent[1], 0.0]) / np.linalg.norm(tangent)
    y = np.cross([0.0, 0.0, 1.0], x)
    return pose((p[0], p[1], z), np.column_stack([x, y, [0.0, 0.0, 1.0]]))


def test_ironing_one_wrinkle_leaves_the_other():
    colliders, X_WS = build(floor() + ironing_board())
    scene = wrinkled_on_board(GARMENTS["t_shirt"], BOARD_TOP_Z, (0.0, 0.0), wrinkles=2, seed=3,
                              colliders=colliders, X_WS=X_WS)
    model, state, params = scene.model, scene.state, scene.params
    before = _heights(scene, state)
    assert before == pytest.approx(scene.ground_truth["ridge_heights_m"])
    for _ in range(50):
        state = step(model, state, params, colliders, X_WS, 0.01).state
    assert _heights(scene, state) == pytest.approx(before, rel=0.1), "wrinkles persist"
    assert np.all(before >= 0.005)
    X_WB = pose((0.0, 0.0, BOARD_TOP_Z))
    path = scene.ground_truth["ridge_paths_W"][0][:, :2]
    ext = np.concatenate([[2 * path[0] - path[1]], path, [2 * path[-1] - path[-2]]])
    sole_z = BOARD_TOP_Z + model.thickness.max()
    for k in range(1, len(ext)):  # one station step per path point
        X_WI = _iron_pose(ext[k], ext[k] - ext[k - 1], sole_z)
        state = iron_press(model, state, X_WI, X_WB, force_N=40.0).state
        state = step(model, state, params, colliders, X_WS, 0.01).state
    for _ in range(50):
        state = step(model, state, params, colliders, X_WS, 0.01).state
    after = _heights(scene, state)
    assert after[0] < 0.002, "the ironed wrinkle is gone"
    assert after[1] > 0.7 * before[1], "the other one stays"


def test_pressing_too_lightly_or_above_the_board_does_nothing():
    scene = wrinkled_on_board(GARMENTS["towel"], BOARD_TOP_Z, (0.0, 0.0), wrinkles=1, seed=0)
    X_WB = pose((0.0, 0.0, BOARD_TOP_Z))
    on_board = pose((0.0, 0.0, BOARD_TOP_Z + 0.005))
    light = iron_press(scene.model, scene.state, on_board, X_WB, force_N=10.0)
    assert not light.pressed.any() and light.pressure_Pa < Soleplate().pressure_threshold_Pa
    lifted = iron_press(scene.model, scene.state, pose((0, 0, BOARD_TOP_Z + 0.1)), X_WB, 60.0)
    assert not lifted.pressed.any()
    hard = iron_press(scene.model, scene.state, on_board, X_WB, force_N=60.0)
    assert hard.pressed.any()
    z = hard.state.positions[hard.pressed, 2]
    assert np.allclose(z, BOARD_TOP_Z + 0.5 * scene.model.thickness[hard.pressed])

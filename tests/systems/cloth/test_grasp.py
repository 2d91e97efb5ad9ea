"""Gripper closing on a towel: catches only cloth that rises into the gap, lifts, drops,
slips when the pinch is too shallow for the weight."""

from dataclasses import replace

import numpy as np

from systems.cloth.constraints import dihedral_angles
from systems.cloth.garments import GARMENTS
from systems.cloth.grasp import (
    GripperGeometry,
    close_gripper,
    fingertips_inside,
    open_gripper,
    particles_in_gripper_gap,
)
from systems.cloth.model import build_model
from systems.cloth.scenes import hang_by_corner
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

from .station_geometry import TABLE_TOP_Z, build, floor, pose, table

GRIPPER = GripperGeometry()


def _gripper_pose(x: float, y: float, z_tips: float) -> np.ndarray:
    """Fingertips down at height z_tips, closing along world x."""
    R = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # columns x_G, y_G, z_G
    return pose((x, y, z_tips), R)


def _towel_with_a_ridge(colliders, X_WS):
    """A towel on the table with one 3 cm high wrinkle along y through its middle."""
    model = build_model([GARMENTS["towel"]])
    uv = model.mesh.uv
    t = model.thickness.max()
    lift = 0.03 * np.exp(-0.5 * (uv[:, 0] / 0.012) ** 2)
    x = np.column_stack([uv, TABLE_TOP_Z + 0.5 * t + lift])
    state = ClothState.at_rest(model, x)
    d = model.distance
    state = replace(state, rest_length=np.linalg.norm(x[d.i] - x[d.j], axis=1),
                    rest_angle=dihedral_angles(x, model.bending.quads))
    params = ClothParams()
    for _ in range(30):
        state = step(model, state, params, colliders, X_WS, 0.01).state
    return model, state, params


def test_closing_on_flat_cloth_catches_nothing():
    colliders, X_WS = build(floor() + table())
    model, state, _ = _towel_with_a_ridge(colliders, X_WS)
    X_WG = _gripper_pose(-0.12, 0.0, TABLE_TOP_Z)  # fingertips on the table, flat cloth
    assert close_gripper(model, state, X_WG, GRIPPER, 0.08, 40.0).empty
    assert len(particles_in_gripper_gap(state.positions, _gripper_pose(0.0, 0.0, TABLE_TOP_Z),
                                        GRIPPER, 0.08)) > 0
    assert fingertips_inside(colliders, X_WS, X_WG, 0.08) == []
    below = _gripper_pose(-0.12, 0.0, TABLE_TOP_Z - 0.01)
    assert fingertips_inside(colliders, X_WS, below, 0.08) == ["table"]


def test_grasp_a_wrinkle_lift_and_drop():
    colliders, X_WS = build(floor() + table())
    model, state, params = _towel_with_a_ridge(colliders, X_WS)
    X0 = _gripper_pose(0.0, 0.0, TABLE_TOP_Z)
    com = state.positions.mean(axis=0)
    pinch = close_gripper(model, state, X0, GRIPPER, 0.08, 40.0)
    assert not pinch.empty
    pinches = (pinch,)
    X_prev = X0
    for k in range(150):  # lift 0.3 m in 1 s (smooth), hold 0.5 s
        s = min(1.0, (k + 1) / 100)
        X = X0.copy()
        X[2, 3] += 0.3 * (3 * s**2 - 2 * s**3)
        res = step(model, state, params, colliders, X_WS, 0.01, pinches=pinches,
                   X_WF=X[None], X_WF_prev=X_prev[None])
        state, pinches, X_prev = res.state, res.pinches, X
    assert len(pinches) == 1, "the pinch held"
    z = state.positions[:, 2]
    print(z.min(), state.positions.mean(axis=0) - com)
    assert np.mean(z > TABLE_TOP_Z + 0.02) > 0.9, "the towel is off the table"
    assert state.positions.mean(axis=0)[2] - com[2] > 0.12
    pinches = open_gripper(pinches, frame=0)
    assert pinches == ()
    for _ in range(100):  # open: the towel drops back onto the table
        state = step(model, state, params, colliders, X_WS, 0.01, pinches=pinches).state
    assert state.positions[:, 2].max() < TABLE_TOP_Z + 0.08


def test_a_one_particle_pinch_on_a_heavy_towel_slips():
    colliders, X_WS = build(floor())
    wet = replace(GARMENTS["bath_towel"].fabric, mass_per_area_kg_m2=1.5)  # soaked terry
    heavy = replace(GARMENTS["bath_towel"], fabric=wet)
    X_WG = _gripper_pose(0.0, 0.0, 1.8)
    scene = hang_by_corner(heavy, X_WG, colliders, X_WS, grip_force_N=40.0, settle_s=0.3)
    assert len(scene.ground_truth["pinched_indices"]) == 1
    assert scene.ground_truth["slipped"] and scene.pinches == ()
    light = hang_by_corner(GARMENTS["towel"], X_WG, colliders, X_WS, grip_force_N=40.0,
                           settle_s=0.3)
    assert not light.ground_truth["slipped"] and len(light.pinches) == 1


FLUSH = replace(GRIPPER, pad_clearance_m=0.0)  # pads flush with the fingertips


def _flat_towel():
    model = build_model([GARMENTS["towel"]])
    t = float(model.thickness.max())
    x = np.column_stack([model.mesh.uv, np.full(model.n_particles, TABLE_TOP_Z + 0.5 * t)])
    return model, ClothState.at_rest(model, x), t


def test_a_sheet_crossing_the_gap_between_its_particles_is_pinched_where_it_lies():
    model, state, t = _flat_towel()
    tri = model.mesh.triangles[len(model.mesh.triangles) // 2]
    c = state.positions[tri].mean(axis=0)
    X_WG = _gripper_pose(c[0], c[1], TABLE_TOP_Z)  # fingertips on the table
    opening = 0.004  # narrower than the particle spacing: no particle between the pads
    assert len(particles_in_gripper_gap(state.positions, X_WG, FLUSH, opening,
                                        0.5 * model.thickness)) == 0
    pinch = close_gripper(model, state, X_WG, FLUSH, opening, 40.0)
    assert set(tri) <= set(pinch.indices.tolist())
    # Not squeezed onto the mid-plane: the corners stay where they lie.
    p_W = pinch.offsets_F @ X_WG[:3, :3].T + X_WG[:3, 3]
    assert np.allclose(p_W, state.positions[pinch.indices])
    # The same sheet one thickness under the fingertips does not reach into the gap.
    lifted = _gripper_pose(c[0], c[1], TABLE_TOP_Z + 1.01 * t)
    assert close_gripper(model, state, lifted, FLUSH, opening, 40.0).empty


def test_a_particle_the_pad_pushed_ahead_of_it_is_in_the_gap():
    """The collision keeps a particle t/2 off the pad face: it is touching the pad."""
    X_WG = _gripper_pose(0.0, 0.0, TABLE_TOP_Z)
    opening, r = 0.012, 0.002
    # Closing along world x: the pad faces lie at x = ±opening/2.
    on_face = np.array([[0.5 * opening + r, 0.0, TABLE_TOP_Z + 0.01]])
    beyond = on_face + np.array([[1.1 * r, 0.0, 0.0]])
    assert particles_in_gripper_gap(on_face, X_WG, FLUSH, opening, r).tolist() == [0]
    assert particles_in_gripper_gap(beyond, X_WG, FLUSH, opening, r).tolist() == []
    assert particles_in_gripper_gap(on_face, X_WG, FLUSH, opening).tolist() == []


def test_of_a_triangle_rising_through_the_gap_only_the_corner_at_the_pads_is_held():
    """A wrinkle's top corner above, the layer it rises from below the fingertips: the
    triangles between them cross the gap, but the low corners are not pinched."""
    model, state, t = _flat_towel()
    p = state.positions.copy()
    d = model.distance
    along_x = np.abs(p[d.i, 1] - p[d.j, 1]) < 1e-6  # an edge along world x (the closing axis)
    middle = np.argmin(np.linalg.norm(p[d.i, :2] - p[:, :2].mean(axis=0), axis=1)
                       + 1e3 * ~along_x)
    j, k = int(d.i[middle]), int(d.j[middle])
    p[k, 2] = TABLE_TOP_Z + 0.02  # the wrinkle's top
    state = replace(state, positions=p)
    c = 0.5 * (p[j] + p[k])
    X_WG = _gripper_pose(c[0], c[1], TABLE_TOP_Z + 1.01 * t)  # the sheet below the tips
    pinch = close_gripper(model, state, X_WG, FLUSH, 0.004, 40.0)
    assert pinch.indices.tolist() == [k]

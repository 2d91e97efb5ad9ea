"""Scene generators: seeded, and their ground truth matches the cloth."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from systems.cloth.garments import GARMENTS
from systems.cloth.mesh import Part
from systems.cloth.scenes import hang_by_corner, lay_flat, wrinkled_on_board
from systems.cloth.solver import step

from .station_geometry import BOARD_TOP_Z, TABLE_TOP_Z, build, floor, ironing_board, pose, table


@pytest.mark.parametrize("folds", [0, 1, 2])
def test_lay_flat_with_folds(folds):
    scene = lay_flat(GARMENTS["towel"], TABLE_TOP_Z, (0.1, 0.0), folds=folds, seed=5)
    gt = scene.ground_truth
    assert len(gt["fold_edges_W"]) == folds
    assert gt["layers"].max() == folds
    assert len(gt["flap_shares"]) == folds
    if folds == 1:  # the share of the towel the fold turned over
        assert gt["flap_shares"][0] == pytest.approx(np.mean(gt["layers"] == 1))
    assert all(0.3 < share < 0.7 for share in gt["flap_shares"])  # folds near the middle
    x = scene.state.positions
    t = scene.model.thickness
    assert np.all(x[:, 2] >= TABLE_TOP_Z + 0.5 * t - 1e-12)
    footprint = ConvexHull(x[:, :2]).volume
    assert footprint < 0.25 * 0.65**folds + 0.01
    colliders, X_WS = build(floor() + table())
    state = scene.state
    for _ in range(50):
        state = step(scene.model, state, scene.params, colliders, X_WS, 0.01).state
    if folds:
        top = gt["layers"] > 0
        gap = np.median(state.positions[top, 2]) - np.median(state.positions[~top, 2])
        assert gap > 0.5 * scene.params.self_collision_distance_m, "the folded part stays on top"
        for edge in gt["fold_edges_W"]:
            assert edge.shape == (2, 3) and np.linalg.norm(edge[1] - edge[0]) > 0.2


def test_lay_flat_is_seeded():
    a = lay_flat(GARMENTS["t_shirt"], TABLE_TOP_Z, (0, 0), folds=1, seed=7)
    b = lay_flat(GARMENTS["t_shirt"], TABLE_TOP_Z, (0, 0), folds=1, seed=7)
    c = lay_flat(GARMENTS["t_shirt"], TABLE_TOP_Z, (0, 0), folds=1, seed=8)
    assert np.array_equal(a.state.positions, b.state.positions)
    assert not np.array_equal(a.state.positions, c.state.positions)


def test_wrinkle_ground_truth_matches_the_cloth():
    colliders, X_WS = build(floor() + ironing_board())
    scene = wrinkled_on_board(GARMENTS["t_shirt"], BOARD_TOP_Z, (0.0, 0.0), wrinkles=3, seed=2,
                              yaw_rad=np.pi / 2, colliders=colliders, X_WS=X_WS)
    gt = scene.ground_truth
    assert len(gt["ridge_paths_W"]) == 3
    assert np.all(gt["ridge_heights_m"] >= 0.005)
    mask = gt["wrinkle_mask"]
    assert set(np.unique(mask)) == {-2, -1, 0, 1, 2}
    z = scene.state.positions[:, 2] - BOARD_TOP_Z - 0.5 * scene.model.thickness
    wid = gt["wrinkle_id"]
    assert z[wid >= 0].min() > 0.1 * gt["ridge_heights_m"].min()
    assert np.median(z[wid < 0]) < 0.003
    # the raster agrees with the particles: pixels at particles carry their labels
    ij = np.round((scene.state.positions[:, [1, 0]] - gt["mask_origin_xy_m"][[1, 0]])
                  / gt["mask_pixel_m"]).astype(int)
    agree = mask[ij[:, 0], ij[:, 1]] == np.where(wid >= 0, wid, -1)
    assert agree.mean() > 0.9


def test_hang_by_corner_holds_a_towel_corner_highest():
    colliders, X_WS = build(floor())
    X_WG = pose((0.0, 0.0, 1.5))
    scene = hang_by_corner(GARMENTS["towel"], X_WG, colliders, X_WS, seed=1, settle_s=1.0)
    corner = scene.ground_truth["corner_index"]
    assert not scene.ground_truth["slipped"]
    z = scene.state.positions[:, 2]
    assert z[corner] >= z.max() - 1e-3
    assert z.min() < 1.5 - 0.6, "hangs along its diagonal (0.71 m)"


def test_hang_by_corner_pinches_a_patch_and_hangs_in_the_pad_plane():
    """The corner goes deep between the pads, so a wedge of cloth is pinched (not one
    particle, or a vertical pair of them, about which the piece would turn): after the hand
    swings 10 cm sideways and back and the piece settles, it hangs in the pad plane again
    (x–z of G, normal y). (With 20 mm pads the same piece hangs from two particles and
    settles turned by 80° or more about them.)"""
    from dataclasses import replace as dc_replace

    from systems.cloth.grasp import GripperGeometry

    colliders, X_WS = build(floor())
    X_WG = pose((0.0, 0.0, 1.0))
    hand = GripperGeometry(pad_width_m=0.05, pad_length_m=0.04, max_opening_m=0.1)
    scene = hang_by_corner(GARMENTS["osawa_rectangle"], X_WG, colliders, X_WS, seed=0,
                           gripper=hand, settle_s=0.1)
    (pinch,) = scene.pinches
    patch = scene.state.positions[pinch.indices]
    assert len(patch) >= 3
    assert np.linalg.svd(patch - patch.mean(0), compute_uv=False)[1] > 1e-3, "not a line"
    rng = np.random.default_rng(1)
    state = dc_replace(scene.state, positions=scene.state.positions
                       + np.outer(rng.normal(0.0, 0.002, scene.model.n_particles), [0, 1, 0]))
    pinches = scene.pinches
    for k in range(900):
        X = X_WG.copy()
        X[0, 3] += 0.1 * np.sin(np.pi * min(k, 200) / 100)
        result = step(scene.model, state, scene.params, colliders, X_WS, 0.01,
                      pinches=pinches, X_WF=X[None])
        state, pinches = result.state, result.pinches
    x = state.positions
    normal = np.linalg.svd(x - x.mean(0))[2][2]
    assert abs(normal[1]) > np.cos(np.radians(5)), f"plane normal {normal.round(2)}"


def test_polo_collar_ground_truth():
    scene = lay_flat(GARMENTS["polo"], TABLE_TOP_Z, (0.0, 0.0), seed=0)
    collar = scene.ground_truth["collar_indices"]
    assert len(collar) > 20
    assert np.all(scene.model.mesh.part[collar] == Part.COLLAR)


def test_the_fold_edge_is_the_hinge_of_the_fold():
    """Unsettled, the fold edge runs along the fold line across the whole towel (0.55 m
    wide); settled on a table, it still has the folded-over layer on one side of it."""
    laid = lay_flat(GARMENTS["towel"], TABLE_TOP_Z, (0.0, 0.0), folds=1, seed=3)
    (edge,) = laid.ground_truth["fold_edges_W"]
    flap = laid.ground_truth["layers"] > 0
    t = (edge[1, :2] - edge[0, :2]) / np.linalg.norm(edge[1, :2] - edge[0, :2])
    n = np.array([-t[1], t[0]])

    def sides(positions):
        return (positions[:, :2] - edge[0, :2]) @ n

    assert np.linalg.norm(edge[1] - edge[0]) > 0.3
    colliders, X_WS = build(floor() + table())
    settled = lay_flat(GARMENTS["towel"], TABLE_TOP_Z, (0.0, 0.0), folds=1, seed=3,
                       colliders=colliders, X_WS=X_WS)
    assert settled.state.time_s == 0.0
    assert not np.allclose(settled.state.positions, laid.state.positions)
    (edge,) = settled.ground_truth["fold_edges_W"]
    t = (edge[1, :2] - edge[0, :2]) / np.linalg.norm(edge[1, :2] - edge[0, :2])
    n = np.array([-t[1], t[0]])
    s = sides(settled.state.positions)
    side = np.sign(np.median(s[flap]))
    assert np.mean(side * s[flap] > -0.01) > 0.97, "the flap lies on one side of its hinge"
    assert np.mean(side * s[~flap] > -0.01) > 0.97, "and over the layer it was folded onto"


def test_the_fold_edge_is_where_the_cloth_turns_over_not_the_material_line():
    """A settled fold's bend need not stay in the cloth it was laid in. Labelling the first
    5 cm of the flap (measured in the cloth) as left in place moves the material line > 3 cm
    (half a mesh spacing less) onto the flap; the fold edge stays at the bend, within 1 cm."""
    from scipy.spatial import cKDTree

    from systems.cloth.scenes import hinge_segment

    laid = lay_flat(GARMENTS["towel"], TABLE_TOP_Z, (0.0, 0.0), folds=1, seed=3)
    (edge,) = laid.ground_truth["fold_edges_W"]
    lifted = laid.ground_truth["layers"] > 0
    rest = laid.model.mesh.rest_positions
    into_flap, _ = cKDTree(rest[~lifted]).query(rest[lifted])
    shifted = lifted.copy()
    shifted[np.flatnonzero(lifted)[into_flap < 0.05]] = False
    moved = hinge_segment(laid.model, laid.state.positions, shifted)
    t = (edge[1, :2] - edge[0, :2]) / np.linalg.norm(edge[1, :2] - edge[0, :2])
    n = np.array([-t[1], t[0]])
    d = laid.model.distance
    cross = shifted[d.i] != shifted[d.j]
    material = 0.5 * (laid.state.positions[d.i[cross]] + laid.state.positions[d.j[cross]])
    assert np.median(np.abs((material[:, :2] - edge[0, :2]) @ n)) > 0.03
    assert np.all(np.abs((moved[:, :2] - edge[0, :2]) @ n) < 0.01)


def _rigid_2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(2, 3) [R | t] of the rotation and translation taking points a onto b (Kabsch)."""
    ca, cb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    R = (u @ vt).T
    if np.linalg.det(R) < 0:
        vt[-1] *= -1
        R = (u @ vt).T
    return np.column_stack([R, cb - ca @ R.T])


def test_lay_flat_keeps_the_garment_on_the_table():
    """Trousers a metre long, 12 cm off the middle of a table 0.8 m deep: laid at the yaw
    their seed draws, some hang over its edge; on the table (colliders) each is turned (or
    failing that moved) until it lies 2 cm inside the top face's edges, and would still
    when unfolded (the spread garment turned and moved likewise). A small cloth, which fits
    at any yaw, keeps its drawn yaw and place."""
    colliders, X_WS = build(floor() + table())
    centre = (0.0, -0.12)
    overhung = 0
    for seed in range(4):
        free = lay_flat(GARMENTS["trousers"], TABLE_TOP_Z, centre, folds=1, seed=seed)
        xy = free.state.positions[:, :2]
        overhung += bool(np.any(np.abs(xy[:, 0]) > 0.58) or np.any(np.abs(xy[:, 1]) > 0.38))
        on = lay_flat(GARMENTS["trousers"], TABLE_TOP_Z, centre, folds=1, seed=seed,
                      colliders=colliders, X_WS=X_WS, settle_s=0.0)
        xy = on.state.positions[:, :2]
        # Spread out again: the cloth that was never folded over lies where the flat
        # pattern does, so the rigid motion from the pattern to the table is theirs.
        still = on.ground_truth["layers"] == 0
        uv = on.model.mesh.uv
        motion = _rigid_2d(uv[still], xy[still])
        spread = uv @ motion[:, :2].T + motion[:, 2]
        np.testing.assert_allclose(spread[still], xy[still], atol=1e-6)
        for p in (xy, spread):
            assert np.abs(p[:, 0]).max() <= 0.58 + 1e-6 and np.abs(p[:, 1]).max() <= 0.38 + 1e-6
        np.testing.assert_array_equal(on.ground_truth["layers"], free.ground_truth["layers"])
    assert overhung >= 1
    small = [lay_flat(GARMENTS["osawa_rectangle"], TABLE_TOP_Z, (0.0, 0.0), folds=1, seed=3, **kw)
             for kw in ({}, {"colliders": colliders, "X_WS": X_WS, "settle_s": 0.0})]
    assert small[0].ground_truth["yaw_rad"] == small[1].ground_truth["yaw_rad"]
    np.testing.assert_array_equal(small[0].state.positions, small[1].state.positions)

"""Self-collision: closest points, the spatial hash against brute force, layered piles."""

import numpy as np
import pytest

from systems.cloth.garments import GARMENTS
from systems.cloth.mesh import grid_mesh
from systems.cloth.model import build_model
from systems.cloth.self_collision import (
    MAX_SKIN_M,
    closest_point_on_triangle,
    find_pairs,
    update_pairs,
)
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

from .station_geometry import TABLE_TOP_Z, build, table


def test_closest_point_on_triangle():
    x = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    assert closest_point_on_triangle(0.2, 0.2, 0.5, x, 0, 1, 2) == pytest.approx((0.6, 0.2, 0.2))
    assert closest_point_on_triangle(-1, -1, 0, x, 0, 1, 2) == pytest.approx((1, 0, 0))
    assert closest_point_on_triangle(0.5, -1, 0, x, 0, 1, 2) == pytest.approx((0.5, 0.5, 0))
    assert closest_point_on_triangle(1, 1, 0, x, 0, 1, 2) == pytest.approx((0, 0.5, 0.5))


def _brute_force(x, tri, reach):
    """(particle, triangle) pairs closer than reach (one, or per particle: the larger of
    the particle's and the largest of the triangle's vertices')."""
    r = np.broadcast_to(np.asarray(reach, float), (len(x),))
    out = set()
    for t, (a, b, c) in enumerate(tri):
        for p in range(len(x)):
            if p in (a, b, c):
                continue
            u, v, w = closest_point_on_triangle(*x[p], x, a, b, c)
            if np.linalg.norm(x[p] - (u * x[a] + v * x[b] + w * x[c])) < max(
                    r[p], r[[a, b, c]].max()):
                out.add((p, t))
    return out


def test_hash_finds_every_close_particle_triangle_pair():
    rng = np.random.default_rng(3)
    mesh = grid_mesh(0.2, 0.2, 8, 8)
    x = mesh.rest_positions + rng.normal(scale=0.01, size=(64, 3))
    rest = rng.uniform(0, 10, size=(64, 3))  # far apart at rest: nothing excluded
    garment = np.zeros(64, dtype=np.int64)
    pp, pt = find_pairs(x, mesh.triangles, rest, garment, 0.0, 0.02, 0.02)
    assert set(zip(pp.tolist(), pt.tolist(), strict=True)) == _brute_force(x, mesh.triangles,
                                                                           0.02)


def test_per_particle_reaches_find_every_pair_in_triangle_then_particle_order():
    rng = np.random.default_rng(4)
    mesh = grid_mesh(0.2, 0.2, 8, 8)
    x = mesh.rest_positions + rng.normal(scale=0.01, size=(64, 3))
    rest = rng.uniform(0, 10, size=(64, 3))
    garment = np.zeros(64, dtype=np.int64)
    reach = rng.uniform(0.005, 0.04, size=64)  # a few long reaches among short ones
    pp, pt = find_pairs(x, mesh.triangles, rest, garment, 0.0, reach, 0.02,
                        pairs_per_particle=1)  # the buffer has to grow
    pairs = list(zip(pp.tolist(), pt.tolist(), strict=True))
    assert set(pairs) == _brute_force(x, mesh.triangles, reach)
    assert len(set(pairs)) == len(pairs)
    assert pairs == sorted(pairs, key=lambda q: (q[1], q[0]))
    # the same list whatever the cell size
    qq, qt = find_pairs(x, mesh.triangles, rest, garment, 0.0, reach, 0.05)
    assert np.array_equal(pp, qq) and np.array_equal(pt, qt)


def test_mesh_neighbours_are_excluded():
    mesh = grid_mesh(0.2, 0.2, 8, 8)
    x = mesh.rest_positions
    garment = np.zeros(64, dtype=np.int64)
    pp, _ = find_pairs(x, mesh.triangles, x, garment, 1.5 * 0.2 / 7, 0.02, 0.03)
    assert len(pp) == 0


def test_verlet_list_is_reused_until_particles_move_half_the_skin():
    mesh = grid_mesh(0.2, 0.2, 8, 8)
    x = mesh.rest_positions.copy()
    rest = x + np.array([0, 0, 5.0])
    v = np.zeros_like(x)
    garment = np.zeros(64, dtype=np.int64)
    args = (mesh.triangles, rest, garment, 0.004, 0.01, 0.03)
    first = update_pairs(None, x, v, *args)
    assert update_pairs(first, x + np.array([0.0005, 0, 0]), v, *args) is first
    moved = x.copy()
    moved[0] += 0.005
    assert update_pairs(first, moved, v, *args) is not first


def test_a_fast_particle_widens_only_its_own_reach():
    mesh = grid_mesh(0.2, 0.2, 8, 8)
    x = mesh.rest_positions.copy()
    rest = x + np.array([0, 0, 5.0])
    garment = np.zeros(64, dtype=np.int64)
    dt, dist = 0.01, 0.004
    v = np.zeros_like(x)
    v[10] = [0.0, 0.0, 1.5]  # 15 mm a step
    pairs = update_pairs(None, x, v, mesh.triangles, rest, garment, dist, dt, 0.03)
    assert pairs.skin[10] == pytest.approx(MAX_SKIN_M)
    assert np.all(np.delete(pairs.skin, 10) < 0.5 * MAX_SKIN_M)
    # and the list is rebuilt once that particle has moved half its skin
    x2 = x.copy()
    x2[10, 2] += 0.5 * MAX_SKIN_M
    assert update_pairs(pairs, x2, np.zeros_like(v), mesh.triangles, rest, garment, dist, dt,
                        0.03) is not pairs


def test_two_pieces_dropped_on_each_other_stay_layered():
    colliders, X_WS = build(table())
    piece = GARMENTS["osawa_rectangle"]
    model = build_model([piece, piece])
    x = model.mesh.rest_positions + np.array([0.0, 0.0, TABLE_TOP_Z + 0.05])
    x[model.garment_slice(1), 2] += 0.03
    x[model.garment_slice(1), 0] += 0.05
    state = ClothState.at_rest(model, x)
    params = ClothParams(self_collision=True)
    for _ in range(100):
        state = step(model, state, params, colliders, X_WS, 0.01).state
    lower, upper = state.positions[model.garment_slice(0)], state.positions[model.garment_slice(1)]
    over = upper[upper[:, 0] < lower[:, 0].max() - 0.02]
    assert len(over) > 50
    assert over[:, 2].min() > lower[:, 2].max() + 0.5 * params.self_collision_distance_m


def test_without_self_collision_they_pass_through():
    colliders, X_WS = build(table())
    piece = GARMENTS["osawa_rectangle"]
    model = build_model([piece, piece])
    x = model.mesh.rest_positions + np.array([0.0, 0.0, TABLE_TOP_Z + 0.05])
    x[model.garment_slice(1), 2] += 0.03
    state = ClothState.at_rest(model, x)
    for _ in range(100):
        state = step(model, state, ClothParams(), colliders, X_WS, 0.01).state
    assert np.ptp(state.positions[:, 2]) < 0.002

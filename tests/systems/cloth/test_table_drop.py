"""`drop_on_table` (the collar dataset's crumpled garments) and `buckle_layout`."""

import numpy as np
import pytest

from systems.cloth.garments import GARMENTS
from systems.cloth.mesh import Part
from systems.cloth.scenes import buckle_layout, drop_on_table
from systems.cloth.solver import simulate

from .station_geometry import TABLE_TOP_Z, build, floor, table


def test_buckle_keeps_lengths_to_second_order():
    s = np.linspace(-0.2, 0.2, 2001)
    xy = np.column_stack([s, np.zeros_like(s)])
    new_xy, z = buckle_layout(xy, np.zeros_like(s), np.array([1.0, 0.0]), 0.8, 0.1, 0.3)
    extent = np.ptp(new_xy[:, 0])
    assert extent == pytest.approx(0.8 * 0.4)
    arc = np.sum(np.hypot(np.diff(new_xy[:, 0]), np.diff(z)))
    assert arc == pytest.approx(0.4, rel=0.03)  # the pattern's own length
    with pytest.raises(ValueError, match="compression"):
        buckle_layout(xy, z, np.array([1.0, 0.0]), 1.5, 0.1, 0.0)


def _still(scene, colliders, X_WS) -> bool:
    """Whether the pile has come to rest: over the next 0.2 s half its particles move less
    than 3 mm and 95 % less than 2.5 cm. Not the largest speed: a few particles in tight
    creases, where self-collision and stretch push against each other, keep vibrating at up
    to ~0.5 m/s with millimetre amplitude (over 12 draws of this drop perturbed by 1e-12 m,
    the median moved <= 1.5 mm and the 95th percentile <= 16 mm)."""
    later = simulate(scene.model, scene.state, scene.params, colliders, X_WS, 0.2)
    moved = np.linalg.norm(later.positions - scene.state.positions, axis=1)
    return bool(np.median(moved) < 0.003 and np.percentile(moved, 95) < 0.025)


def test_polo_dropped_on_the_table_is_crumpled_on_it_and_seeded():
    colliders, X_WS = build(floor() + table())
    polo = GARMENTS["polo"]
    scene = drop_on_table([polo], colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=4)
    x = scene.state.positions
    t = scene.model.thickness.max()
    assert x[:, 2].min() > TABLE_TOP_Z - t, "on the table, not through it"
    assert _still(scene, colliders, X_WS), "settled: it no longer slides or slumps"
    height = x[:, 2] - TABLE_TOP_Z
    assert np.percentile(height, 95) > 0.01, "crumpled: folds and wrinkles stand up"
    footprint = np.ptp(x[:, :2], axis=0)
    assert footprint.max() < max(polo.size_m), "crumpled: smaller than the flat shirt"
    collar = scene.ground_truth["collar_indices"]
    assert len(collar) and np.all(scene.model.mesh.part[collar] == Part.COLLAR)
    again = drop_on_table([polo], colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=4,
                          settle_s=0.0)
    other = drop_on_table([polo], colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=5,
                          settle_s=0.0)
    first = drop_on_table([polo], colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=4,
                          settle_s=0.0)
    assert np.array_equal(again.state.positions, first.state.positions)
    assert not _still(first, colliders, X_WS), "released in the air, it falls"
    assert not np.allclose(other.state.positions, first.state.positions)


def test_pile_in_drop_order():
    colliders, X_WS = build(floor() + table())
    garments = [GARMENTS["polo"], GARMENTS["hand_towel"]]
    scene = drop_on_table(garments, colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=1,
                          drop_order=(1, 0), settle_s=0.0)
    z = scene.state.positions[:, 2]
    gid = scene.model.mesh.garment_id
    assert z[gid == 0].min() > z[gid == 1].max(), "the polo released above the towel"
    assert scene.ground_truth["drop_order"] == [1, 0]
    with pytest.raises(ValueError, match="drop_order"):
        drop_on_table(garments, colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), drop_order=(0, 0))


def test_a_drop_that_blows_up_is_drawn_again(monkeypatch):
    """A settled pile whose particles still move at metres per second (a tangled layout the
    constraints fight) is not returned: the next draw of the same seed's generator is, and
    with every draw blown up the drop says so."""
    from systems.cloth import scenes

    colliders, X_WS = build(floor() + table())
    towel = [GARMENTS["hand_towel"]]
    first = drop_on_table(towel, colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=2,
                          settle_s=0.05)
    calls = []

    def blown_up_once(state):
        calls.append(state)
        return len(calls) == 1

    monkeypatch.setattr(scenes, "_blown_up", blown_up_once)
    second = drop_on_table(towel, colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=2,
                           settle_s=0.05)
    assert len(calls) == 2
    np.testing.assert_array_equal(calls[0].positions, first.state.positions)
    assert not np.allclose(second.state.positions, first.state.positions)
    monkeypatch.setattr(scenes, "_blown_up", lambda state: True)
    with pytest.raises(ValueError, match="that settles in 6 draws"):
        drop_on_table(towel, colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0), seed=2, settle_s=0.05)


def test_blown_up_is_the_median_speed():
    from systems.cloth.scenes import _BLOWN_UP_MEDIAN_SPEED_M_S, _blown_up
    from systems.cloth.state import ClothState

    model_state = drop_on_table([GARMENTS["hand_towel"]], *build(floor() + table()),
                                TABLE_TOP_Z, (0.0, 0.0), seed=0, settle_s=0.0).state
    n = len(model_state.positions)
    v = np.zeros((n, 3))
    v[: n // 2 + 1, 0] = _BLOWN_UP_MEDIAN_SPEED_M_S  # just over half the particles
    assert _blown_up(ClothState(model_state.positions, v, model_state.rest_length,
                                model_state.rest_angle))
    v[: n // 2 - 1, 0] = 10.0 * _BLOWN_UP_MEDIAN_SPEED_M_S  # a few fast ones: not the median
    v[n // 2 - 1:, 0] = 0.001
    assert not _blown_up(ClothState(model_state.positions, v, model_state.rest_length,
                                    model_state.rest_angle))

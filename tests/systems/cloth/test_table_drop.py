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

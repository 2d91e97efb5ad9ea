"""Voxel WiLD (eq. 7 at voxel resolution) against the exact per-point descriptor."""

from __future__ import annotations

import numpy as np
import pytest

from systems.ironing import wild_voxel as mut
from systems.ironing.wild import wild_descriptor


def _garment(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xy = rng.uniform([-0.15, -0.1], [0.15, 0.1], size=(n, 2))
    z = 0.9 + 0.015 * np.exp(-0.5 * (xy[:, 0] / 0.012) ** 2)
    return np.column_stack([xy, z])


def test_a_plane_has_voxel_wild_one():
    rng = np.random.default_rng(1)
    plane = np.column_stack([rng.uniform(0, 0.2, (5000, 2)), np.full(5000, 0.9)])
    w = mut.voxel_wild(plane).wild
    np.testing.assert_allclose(w[np.isfinite(w)], 1.0, atol=1e-6)
    assert np.isfinite(w).mean() > 0.99


def test_agrees_with_the_exact_descriptor_and_drops_on_the_ridge():
    pts = _garment(40_000)
    v = mut.voxel_wild(pts).wild
    e = wild_descriptor(pts).wild
    ok = np.isfinite(v) & np.isfinite(e)
    assert ok.mean() > 0.98
    assert np.mean(np.abs(v[ok] - e[ok])) < 0.01
    on_ridge = np.abs(pts[:, 0]) < 0.015
    far = np.abs(pts[:, 0]) > 0.08
    assert np.nanmean(v[on_ridge]) < np.nanmean(v[far]) - 0.02


def test_empty_cloud_and_bad_parameters():
    assert mut.voxel_wild(np.zeros((0, 3))).wild.shape == (0,)
    with pytest.raises(ValueError, match="voxel_m"):
        mut.VoxelWildParams(voxel_m=0.02)
    with pytest.raises(ValueError, match="NaN"):
        mut.voxel_wild(np.full((3, 3), np.nan))

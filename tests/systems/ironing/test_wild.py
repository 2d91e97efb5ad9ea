"""WiLD (eq. 7) and the normals it is computed from."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.ironing import wild as mut
from systems.ironing.neighbours import build_grid, cell_rows
from tests.systems.ironing.reference import open3d_normals, reference_wild
from tests.systems.ironing.scenes import Ridge, garment_scene


def _frame(normal: np.ndarray) -> np.ndarray:
    n = normal / np.linalg.norm(normal)
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(n, u), n])


@settings(max_examples=25, deadline=None)
@given(
    normal=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.2),
    offset=st.tuples(*[st.floats(-5, 5)] * 3),
    n_points=st.integers(50, 3000),
    density=st.floats(8000, 100000),
    seed=st.integers(0, 2**31),
)
def test_wild_is_one_on_any_plane(normal, offset, n_points, density, seed):
    rng = np.random.default_rng(seed)
    size = np.sqrt(n_points / density)  # points per m²
    R = _frame(np.asarray(normal))
    ab = rng.uniform(-size / 2, size / 2, (n_points, 2))
    pts = ab @ R[:2] + np.asarray(offset)
    res = mut.wild_descriptor(pts, up=R[2])
    has_neighbour = res.neighbour_counts > 0
    assert has_neighbour.sum() > n_points // 2
    np.testing.assert_allclose(res.wild[has_neighbour], 1.0, atol=1e-6)
    assert np.all(np.isnan(res.wild[~has_neighbour]))
    # Normals are the plane's, oriented to "up".
    ok = np.all(np.isfinite(res.normals), axis=1)
    np.testing.assert_allclose(res.normals[ok] @ R[2], 1.0, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31), n_points=st.integers(2, 1500),
       radius=st.floats(0.01, 0.08))
def test_wild_matches_brute_force_eq7(seed, n_points, radius):
    """Eq. 7 against an independent pairwise implementation, with arbitrary unit normals
    (some undefined) on a random cloud."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, 0.2, (n_points, 3)) * [1.0, 1.0, 0.3]
    normals = rng.normal(size=(n_points, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    bad = rng.random(n_points) < 0.1
    normals[bad] = np.nan
    wild, phi = mut.compute_wild(pts, normals, radius)
    good = ~bad
    ref, ref_count = reference_wild(pts[good], normals[good], radius)
    np.testing.assert_array_equal(phi[good], ref_count)
    np.testing.assert_allclose(wild[good], ref, atol=1e-9, equal_nan=True)
    assert np.all(np.isnan(wild[bad]))
    assert np.all(phi[bad] == 0)
    finite = np.isfinite(wild)
    assert np.all(np.abs(wild[finite]) <= 1.0 + 1e-12)


def test_normals_match_open3d_radius_normals():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 0.3, (20000, 2))
    z = 0.02 * np.sin(xy[:, 0] / 0.03) * np.cos(xy[:, 1] / 0.05)
    pts = np.c_[xy, z]
    mine, counts = mut.estimate_normals(pts, 0.02)
    ref = open3d_normals(pts, 0.02)
    np.testing.assert_allclose(np.einsum("ij,ij->i", mine, ref), 1.0, atol=1e-9)
    assert np.all(mine[:, 2] >= 0)
    assert counts.min() >= 3


def test_wild_drops_along_a_ridge_and_is_one_far_from_it():
    ridge = Ridge((-0.15, 0.0), (0.15, 0.0), height_m=0.03, width_m=0.06)
    sc = garment_scene(ridges=(ridge,), floor=False)
    g = sc.points[sc.is_garment]
    res = mut.wild_descriptor(g)
    rel = g[:, :2] - sc.garment_center
    middle = np.abs(rel[:, 0]) < 0.1
    crest = middle & (np.abs(rel[:, 1]) < 0.004)
    far = np.abs(rel[:, 1]) > 0.09
    assert np.nanmax(res.wild[crest]) < 0.95
    np.testing.assert_allclose(res.wild[far], 1.0, atol=1e-6)
    # Along the cross-section WiLD falls monotonically (binned) from the flat towards the
    # crest.
    sel = middle & (rel[:, 1] >= 0)
    bins = np.digitize(rel[sel, 1], np.arange(0.0, 0.1, 0.01))
    means = np.array([np.mean(res.wild[sel][bins == b]) for b in range(1, 11)])
    assert np.all(np.diff(means) >= -1e-3), means
    assert means[0] < means[-1] - 0.05


@pytest.mark.parametrize("R", [0.04, 0.06, 0.1])
def test_wild_on_a_cylinder_matches_quadrature_of_eq7(R):
    """On a cylinder of radius R sampled uniformly, with exact normals, eq. 7 at an
    interior point is the mean of cos(s / R) over the neighbourhood {(s, a): a² +
    (2R sin(s / 2R))² ≤ r²} (s arc length, a axial offset)."""
    r = 0.03
    rng = np.random.default_rng(0)
    n = 20000
    s = rng.uniform(-0.1, 0.1, n)
    a = rng.uniform(-0.1, 0.1, n)
    th = s / R
    pts = np.c_[a, R * np.sin(th), R * np.cos(th)]
    normals = np.c_[np.zeros(n), np.sin(th), np.cos(th)]
    wild, _ = mut.compute_wild(pts, normals, r)
    inner = (np.abs(s) < 0.02) & (np.abs(a) < 0.02)
    gs, ga = np.meshgrid(np.linspace(-0.05, 0.05, 501), np.linspace(-r, r, 301))
    inside = ga**2 + (2 * R * np.sin(gs / (2 * R))) ** 2 <= r**2
    expected = np.mean(np.cos(gs[inside] / R))
    assert abs(np.median(wild[inner]) - expected) < 2e-3
    assert abs(np.median(wild[inner]) - (1 - r**2 / (8 * R**2))) < 0.01 + 0.3 * (r / R) ** 4


def test_cell_rows_cover_every_neighbour():
    """The grid's cell rows reach every point within the radius (checked by brute force
    on a dense random cloud for several cell sizes)."""
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 0.1, (3000, 3))
    normals = np.tile([0.0, 0.0, 1.0], (3000, 1))
    _, ref = reference_wild(pts, normals, 0.03)
    for cell in (0.005, 0.01, 0.017, 0.03, 0.05):
        grid = build_grid(pts, cell)
        assert len(cell_rows(cell, 0.03)) > 0
        _, phi = mut.compute_wild(pts, normals, 0.03, grid=grid)
        np.testing.assert_array_equal(phi, ref)


def test_bad_input_is_rejected_and_empty_input_is_empty():
    with pytest.raises(ValueError, match="NaN"):
        mut.wild_descriptor(np.array([[0.0, 0.0, np.nan], [0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        mut.wild_descriptor(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="normals"):
        mut.compute_wild(np.zeros((4, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="up"):
        mut.estimate_normals(np.zeros((4, 3)), up=(0, 0, 0))
    with pytest.raises(ValueError):
        mut.WildParams(wild_radius_m=0.0)
    res = mut.wild_descriptor(np.zeros((0, 3)))
    assert res.wild.shape == (0,) and res.normals.shape == (0, 3)
    # A lone point has no normal and no neighbours: NaN, not an error.
    res = mut.wild_descriptor(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]))
    assert np.all(np.isnan(res.wild))

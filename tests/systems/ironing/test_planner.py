"""The §4.1 planner end to end on synthetic boards and garments."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from systems.ironing import planner as mut
from systems.ironing.clouds import to_open3d
from systems.ironing.projection import ProjectionParams
from tests.systems.ironing.reference import open3d_normals, reference_wild_at
from tests.systems.ironing.scenes import Ridge, garment_scene

ONE_RIDGE = (Ridge((-0.15, -0.05), (0.1, 0.08), height_m=0.015, width_m=0.06),)


def _segment_distance(xy: np.ndarray, a, b) -> np.ndarray:
    a, b = np.asarray(a, float), np.asarray(b, float)
    t = np.clip(((xy - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    return np.linalg.norm(xy - (a + t[:, None] * (b - a)), axis=1)


def test_plan_follows_the_ridge_from_the_end_nearer_the_garment_contour():
    sc = garment_scene(ridges=ONE_RIDGE, noise_m=0.0005)
    plan = mut.plan_ironing(to_open3d(sc.points, sc.colors))
    assert not plan.is_empty, plan.reason
    rel = plan.path_W[:, :2] - sc.garment_center
    r = ONE_RIDGE[0]
    # Along the crest (the region's rounded ends reach past the segment's ends).
    dist = _segment_distance(rel, r.start, r.end)
    assert np.median(dist) < 0.003 and dist.max() < 0.02
    # It spans most of the ridge (minus the closing's border and the skeleton's ends).
    length = np.linalg.norm(np.subtract(r.end, r.start))
    assert np.linalg.norm(rel[-1] - rel[0]) > 0.7 * length
    # Start: the ridge end nearer the garment's outer contour (the (0.1, 0.08) end is 8 cm
    # from the top edge; the other one 10 cm from the left edge).
    assert np.linalg.norm(rel[0] - r.end) < np.linalg.norm(rel[0] - r.start)
    # Waypoints lie on the garment surface (the crest), in the world frame.
    crest = sc.board_z + 0.003 + r.height(rel)
    np.testing.assert_allclose(plan.path_W[:, 2], crest, atol=0.003)
    assert 0 < plan.wrinkleness < 0.5
    assert plan.wrinkle_mask[plan.region_mask].all()
    assert not plan.wrinkle_mask[~plan.garment_mask].any()
    assert np.all(plan.skeleton[plan.path_px[:, 0], plan.path_px[:, 1]])
    # The waypoints are the path pixels mapped back to the world.
    np.testing.assert_allclose(plan.projection.world_to_pixel(plan.path_W), plan.path_px,
                               atol=1e-6)
    # Each waypoint's input point is a garment point right under it.
    src = sc.points[plan.path_input_index]
    assert np.max(np.linalg.norm(src[:, :2] - plan.path_W[:, :2], axis=1)) < 0.005
    assert sc.is_garment[plan.path_input_index].all()
    for arr in (plan.path_W, plan.wrinkle_mask, plan.wild_image):
        assert not arr.flags.writeable


def test_mask_width_across_a_ridge_matches_the_band_of_eq7():
    """Across a straight ridge, the eq. 8 mask is as wide as the strip where eq. 7
    (computed independently: Open3D normals, pairwise sums) lies in (L_t, H_t), within one
    cell (plus the 2 mm sampling of the reference)."""
    ridge = Ridge((-0.15, 0.0), (0.15, 0.0), height_m=0.03, width_m=0.06)
    sc = garment_scene(ridges=(ridge,), spacing=0.002, floor=False)
    params = mut.PlannerParams()
    plan = mut.plan_ironing(to_open3d(sc.points, sc.colors), params)
    assert not plan.is_empty, plan.reason
    g = sc.points[sc.is_garment]
    rel = g[:, :2] - sc.garment_center
    lo, hi = params.band
    cells = params.projection.cell_m
    widths = []
    for x in (-0.06, 0.0, 0.06):
        near = np.abs(rel[:, 0] - x) < 0.06  # enough around the column for eq. 7's inputs
        gn, reln = g[near], rel[near]
        query = np.flatnonzero((np.abs(reln[:, 0] - x) < 0.0011) & (np.abs(reln[:, 1]) < 0.1))
        wild = reference_wild_at(gn, open3d_normals(gn, 0.02), query, 0.03)
        in_band = (wild > lo) & (wild < hi)
        ref_width = np.ptp(reln[query[in_band], 1]) + 0.002
        col = int(np.round(plan.projection.world_to_pixel(
            np.r_[sc.garment_center + np.array([x, 0.0]), sc.board_z])[0, 1]))
        widths.append(plan.wrinkle_mask[:, col].sum())
        assert abs(widths[-1] - ref_width / cells) <= 1.0 + 0.002 / cells, (widths,
                                                                          ref_width)
    assert min(widths) >= 4  # a real strip, not a line


def test_the_larger_of_two_ridges_is_ironed():
    big = Ridge((-0.15, -0.08), (0.12, -0.08), height_m=0.02, width_m=0.06)
    small = Ridge((-0.05, 0.07), (0.05, 0.07), height_m=0.02, width_m=0.06)
    sc = garment_scene(ridges=(big, small))
    plan = mut.plan_ironing(to_open3d(sc.points, sc.colors))
    rel = plan.path_W[:, :2] - sc.garment_center
    assert np.max(_segment_distance(rel, big.start, big.end)) < 0.01
    # Both ridges are wrinkles (eq. 11 counts them both).
    only_big = mut.plan_ironing(to_open3d(*_cloud(garment_scene(ridges=(big,)))))
    assert plan.wrinkleness > only_big.wrinkleness * 1.2


def _cloud(sc):
    return sc.points, sc.colors


@pytest.mark.parametrize(
    ("scene", "reason"),
    [(garment_scene(garment_size=None), "no garment"),
     (garment_scene(), "no wrinkle"),
     (garment_scene(noise_m=0.0007), "no wrinkle")],
    ids=["bare board", "flat garment", "flat noisy garment"],
)
def test_nothing_to_iron_gives_an_empty_plan_with_the_reason(scene, reason):
    plan = mut.plan_ironing(to_open3d(scene.points, scene.colors))
    assert plan.is_empty and plan.reason.startswith(reason), plan.reason
    assert plan.path_W.shape == (0, 3) and plan.path_px.shape == (0, 2)
    if reason == "no wrinkle":
        assert plan.wrinkleness == 0.0
        assert plan.garment_mask.sum() > 1000 and not plan.wrinkle_mask.any()
        finite = np.isfinite(plan.wild_image)
        assert np.all(plan.wild_image[finite & plan.garment_mask] > 0.95)
    else:
        assert np.isnan(plan.wrinkleness)


def test_empty_and_all_nan_clouds():
    for cloud in (np.zeros((0, 3)), np.full((500, 3), np.nan), to_open3d(np.zeros((0, 3)))):
        plan = mut.plan_ironing(cloud)
        assert plan.is_empty and plan.reason.startswith("empty cloud")
    with pytest.raises(ValueError, match="shape"):
        mut.plan_ironing(np.zeros((10, 4)))
    with pytest.raises(ValueError, match="reason"):
        mut.IroningPlan.empty("")
    with pytest.raises(ValueError, match="descriptor"):
        mut.PlannerParams(descriptor="sift")


def test_nan_points_are_dropped_without_changing_the_plan():
    sc = garment_scene(ridges=ONE_RIDGE)
    ref = mut.plan_ironing(to_open3d(sc.points, sc.colors))
    rng = np.random.default_rng(0)
    n_nan = 5000
    at = np.sort(rng.choice(len(sc.points) + n_nan, n_nan, replace=False))
    pts = np.insert(sc.points, at - np.arange(n_nan), np.nan, axis=0)
    cols = np.insert(sc.colors, at - np.arange(n_nan), 0.5, axis=0)
    assert np.isnan(pts).any(axis=1).sum() == n_nan
    plan = mut.plan_ironing(to_open3d(pts, cols))
    np.testing.assert_allclose(plan.path_W, ref.path_W)
    assert plan.wrinkleness == ref.wrinkleness
    np.testing.assert_array_equal(plan.wrinkle_mask, ref.wrinkle_mask)
    # The input indices refer to the cloud with its NaN rows.
    assert np.all(np.isfinite(pts[plan.path_input_index]))
    np.testing.assert_allclose(pts[plan.path_input_index], sc.points[ref.path_input_index])


def test_rsd_baseline_runs_through_the_same_stages():
    sc = garment_scene(ridges=ONE_RIDGE)
    plan = mut.plan_ironing(to_open3d(sc.points, sc.colors),
                            mut.PlannerParams(descriptor="rsd"))
    assert plan.descriptor == "rsd" and not plan.is_empty, plan.reason
    rel = plan.path_W[:, :2] - sc.garment_center
    r = ONE_RIDGE[0]
    assert np.max(_segment_distance(rel, r.start, r.end)) < 0.02
    finite = np.isfinite(plan.wild_image)
    assert np.all((plan.wild_image[finite] > 0) & (plan.wild_image[finite] <= 0.2))


def test_a_tiny_garment_is_eroded_away():
    sc = garment_scene(garment_size=(0.04, 0.04))
    params = mut.PlannerParams(projection=ProjectionParams(erosion_px=15))
    plan = mut.plan_ironing(to_open3d(sc.points, sc.colors), params)
    assert plan.is_empty and plan.reason.startswith(("garment too small", "no garment"))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(0, 3000), nan_frac=st.floats(0, 1),
       spread=st.floats(0.01, 3.0), colored=st.booleans())
def test_any_cloud_gives_a_plan_or_a_reason(seed, n, nan_frac, spread, colored):
    rng = np.random.default_rng(seed)
    pts = rng.normal(0, spread, (n, 3)) * [1, 1, 0.1]
    pts[rng.random(n) < nan_frac] = np.nan
    cols = rng.random((n, 3)) if colored else None
    plan = mut.plan_ironing(to_open3d(pts, cols))
    assert isinstance(plan, mut.IroningPlan)
    assert plan.is_empty == bool(plan.reason)
    finite = np.isfinite(plan.wild_image)
    assert np.all(np.abs(plan.wild_image[finite]) <= 1.0 + 1e-9)
    assert np.all(np.isfinite(plan.path_W))

"""``plan_unfold`` on constructed scenes whose answer is known by construction, and on the
inputs a user or a simulator may give it (empty, NaN-filled, badly shaped)."""

from __future__ import annotations

import cv2
import numpy as np
import open3d as o3d
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from systems.unfolding import (
    ALREADY_UNFOLDED,
    FAILED,
    NO_GARMENT,
    OK,
    UnfoldParams,
    plan_unfold,
    write_pictures,
)
from systems.unfolding.planner import STATUSES
from tests.systems.unfolding import scenes


@pytest.fixture(scope="module")
def edge_scene():
    return scenes.edge_flap()


@pytest.fixture(scope="module")
def edge_plan(edge_scene):
    return plan_unfold(edge_scene.grid_W)


def _check_unfold(scene: scenes.Scene, plan, tol_cells: float = 1.0,
                  pick_height_m: float = 2 * scenes.LAYER_M) -> None:
    """The issue's test: the fold edge is the folded edge, the pick point lies on the flap,
    the place point is its mirror (about that edge) within one cell, off the garment."""
    cell = plan.frame.cell_m
    assert plan.status == OK, plan.reason
    assert plan.stages == {"segmentation": True, "clustering": True, "pick_place": True}
    # The fold edge lies on the true edge's line and spans it.
    ends = plan.fold_edge_W[:, :2]
    assert scenes.point_line_distance(ends, scene.fold_a, scene.fold_b).max() < tol_cells * cell
    true_len = np.linalg.norm(scene.flap[1] - scene.flap[0])
    assert np.linalg.norm(ends[1] - ends[0]) > true_len - 2 * cell
    # The pick lies on the flap, pick_inset_m in from its tip (where the line from the
    # flap's centroid to the fold edge's midpoint meets the flap's contour), up on the
    # upper layer.
    pick, place = plan.pick_W[:2], plan.place_W[:2]
    assert scenes.inside(pick, scene.flap, tol=tol_cells * cell)
    inset = UnfoldParams().pick_inset_m
    assert abs(np.linalg.norm(pick - scene.flap[2]) - inset) < 1.5 * cell
    assert plan.pick_W[2] == pytest.approx(pick_height_m, abs=0.002)
    # The fingertips close half a layer down: into the flap, above the layer beneath.
    assert plan.pick_depth_m == pytest.approx(0.5 * scenes.LAYER_M, abs=0.001)
    # The place point is the pick's mirror about the true fold edge, on the table, off the
    # garment.
    mirrored = scenes.mirror(pick, scene.fold_a, scene.fold_b)
    assert np.linalg.norm(place - mirrored) < tol_cells * cell
    assert abs(plan.place_W[2]) < 0.002
    assert not scenes.inside(place, scene.outline, tol=0.01)
    # The map pixels and the world points agree (the transformations reverted).
    for px, p_W in ((plan.pick_px, plan.pick_W), (plan.place_px, plan.place_W)):
        np.testing.assert_allclose(plan.frame.to_map(p_W)[0][0], px, atol=1e-9)
    np.testing.assert_allclose(plan.frame.to_map(plan.fold_edge_W)[0], plan.fold_edge_px,
                               atol=1e-9)


def test_the_pick_height_is_the_top_layers_surface_not_its_buckets_highest_samples():
    """With 2 mm depth noise the per-bucket maxima sit ~2 mm above the flap's surface (16
    mm); the pick height, the median of the region's raw points, does not."""
    plan = plan_unfold(scenes.edge_flap(noise_m=0.002, seed=1).grid_W)
    assert plan.status == OK, plan.reason
    assert plan.info["highest_median_m"] > 2 * scenes.LAYER_M + 0.0015
    assert plan.pick_W[2] == pytest.approx(2 * scenes.LAYER_M, abs=0.0005)
    assert plan.info["pick_surface_m"] == pytest.approx(2 * scenes.LAYER_M, abs=0.0005)


def test_the_pick_height_and_depth_are_the_layers_at_the_pick_not_the_whole_regions():
    """A flap whose hinge bulges (a rounded fold rising 30 mm at the hinge, flat 10 cm from
    it, as a skirt's): over the whole region the top layer lies far above the flap's tip,
    where the pick is; the fingertips must close there, half a layer into the flap."""
    scene = scenes.edge_flap()
    grid = scene.grid_W.copy()
    on_flap = (scenes._in_triangle(grid[..., :2].reshape(-1, 2), scene.flap)
               .reshape(grid.shape[:2]) & (grid[..., 2] > 1.5 * scenes.LAYER_M))
    bulge = 0.03 * np.clip(1.0 - (scenes.RECT[1] - grid[..., 1]) / 0.10, 0.0, 1.0)
    grid[..., 2] += np.where(on_flap, bulge, 0.0)
    plan = plan_unfold(grid)
    assert plan.status == OK, plan.reason
    assert plan.info["highest_median_m"] > 2 * scenes.LAYER_M + 0.01  # the bulge counts
    assert scenes.inside(plan.pick_W[:2], scene.flap, tol=plan.frame.cell_m)
    assert plan.pick_W[2] == pytest.approx(2 * scenes.LAYER_M, abs=0.001)
    assert plan.pick_depth_m == pytest.approx(0.5 * scenes.LAYER_M, abs=0.001)


def test_flap_folded_over_an_edge(edge_scene, edge_plan):
    _check_unfold(edge_scene, edge_plan)
    # One fold candidate per side of the rectangle; the chosen one is flat (B = 0), every
    # other path climbs down from the flap (B ≈ one layer).
    assert len(edge_plan.polygon_px) == 4
    chosen = edge_plan.paths[edge_plan.chosen_path]
    assert abs(chosen.B) < 1e-4
    others = [p.B for p in edge_plan.paths if p is not chosen]
    assert min(others) == pytest.approx(scenes.LAYER_M, abs=0.002)


def test_corner_folded_over_a_diagonal():
    """Like ``towel01_1_fold``: the fold edge is a new, oblique outline edge. A 45° edge on
    the bucket grid is a staircase, so it is placed to within one cell."""
    scene = scenes.corner_fold()
    _check_unfold(scene, plan_unfold(scene.grid_W))


def test_unorganized_and_open3d_clouds_give_the_same_plan(edge_scene, edge_plan):
    pts = edge_scene.grid_W.reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    shuffled = pts[np.random.default_rng(0).permutation(len(pts))]
    plan = plan_unfold(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(shuffled)))
    assert plan.status == OK
    np.testing.assert_allclose(plan.pick_W, edge_plan.pick_W, atol=0.004)
    np.testing.assert_allclose(plan.place_W, edge_plan.place_W, atol=0.004)


def test_colour_segmentation_finds_the_same_fold(edge_scene, edge_plan):
    """A dark garment on a white table: the colour k-means segmentation (auto mode)."""
    grid = edge_scene.grid_W
    inside = np.zeros(grid.shape[:2], bool)
    outline = edge_scene.outline.astype(np.float32)[:, None, :]
    for r, c in zip(*np.nonzero(np.isfinite(grid).all(axis=2)), strict=True):
        inside[r, c] = cv2.pointPolygonTest(outline, tuple(map(float, grid[r, c, :2])),
                                            True) >= -0.004
    colors = np.where(inside[..., None], np.uint8(40), np.uint8(235)).repeat(3, axis=2)
    plan = plan_unfold(grid, colors=colors)
    assert plan.method == "color k-means"
    _check_unfold(edge_scene, plan)


def test_holes_in_the_depth_do_not_move_the_answer(edge_scene, edge_plan):
    """30 % of the pixels without a return (NaN) and a blind stripe across the flap."""
    grid = edge_scene.grid_W.copy()
    rng = np.random.default_rng(5)
    grid[rng.random(grid.shape[:2]) < 0.3] = np.nan
    grid[100:104] = np.nan
    plan = plan_unfold(grid)
    _check_unfold(edge_scene, plan)


def test_flat_garment_is_already_unfolded():
    plan = plan_unfold(scenes.flat_rectangle())
    assert plan.status == ALREADY_UNFOLDED
    assert "rises" in plan.reason
    assert plan.stages == {"segmentation": True, "clustering": True, "pick_place": False}
    assert np.isnan(plan.pick_W).all() and np.isnan(plan.place_W).all()
    assert len(plan.polygon_px) == 4
    assert plan.segmentation_image.size and plan.clusters_image.size
    assert plan.paths_image.size == 0
    assert abs(plan.info["rise_m"]) < plan.info["height_range_m"][1]


def test_a_heap_without_a_layer_step_is_not_already_unfolded():
    """A garment crumpled into a smooth heap (6 cm high) shows no layer step; it is not flat,
    so the plan fails at clustering and says why, instead of "already unfolded"."""
    grid = scenes.flat_rectangle()
    on = grid[..., 2] > 0.5 * scenes.LAYER_M
    r2 = (grid[..., 0] - 0.2) ** 2 + (grid[..., 1] - 0.15) ** 2
    grid[..., 2][on] += 0.06 * np.exp(-r2[on] / (2 * 0.06**2))
    plan = plan_unfold(grid)
    assert plan.status == FAILED, plan.reason
    assert plan.reason.startswith("clustering:") and "not flat" in plan.reason
    assert plan.stages == {"segmentation": True, "clustering": False, "pick_place": False}
    assert plan.info["relief_m"] > UnfoldParams().flat_relief_m
    assert np.isnan(plan.pick_W).all()
    flat = plan_unfold(scenes.flat_rectangle())
    assert flat.info["relief_m"] < 0.1 * UnfoldParams().flat_relief_m


def test_a_flat_garment_with_a_low_bump_is_still_unfolded():
    """A bump lower than one thin layer (a seam, a wrinkle) is no fold; nor is a bump
    within the depth noise; a real flap is."""
    grid = scenes.flat_rectangle()
    bump = (np.abs(grid[..., 0] - 0.2) < 0.05) & (np.abs(grid[..., 1] - 0.15) < 0.05)
    low = grid.copy()
    low[bump, 2] += 0.5 * UnfoldParams().min_layer_m
    assert plan_unfold(low).status == ALREADY_UNFOLDED
    noisy = scenes.flat_rectangle(noise_m=0.002)
    noisy[bump, 2] += 0.003
    plan = plan_unfold(noisy)
    assert plan.status == ALREADY_UNFOLDED and plan.info["layer_threshold_m"] > 0.004
    high = grid.copy()
    high[bump, 2] += scenes.LAYER_M
    assert plan_unfold(high).status == OK


def _sloped(grid_W: np.ndarray, slope: float) -> np.ndarray:
    """The garment's cells (above the table) raised by ``slope`` × x: a stack whose layers
    all slope, as a flap draped over a hinge's roll does."""
    out = grid_W.copy()
    on = out[..., 2] > 0.5 * scenes.LAYER_M
    out[..., 2][on] += slope * out[..., 0][on]
    return out


def test_sloping_layers_are_clustered_with_relaxed_seeds():
    """On a 12 % slope no area of the flap or of the layer beneath is flat enough to seed a
    basin at the strict bound (one basin: "already unfolded"); relaxed, the seeds find both
    layers and the plan is the flat scene's. The sloping flat garment stays unfolded."""
    scene = scenes.edge_flap()
    strict = plan_unfold(_sloped(scene.grid_W, 0.12), UnfoldParams(marker_relax_factors=()))
    assert strict.status == ALREADY_UNFOLDED and strict.info["n_basins"] == 1
    plan = plan_unfold(_sloped(scene.grid_W, 0.12))
    assert plan.info["marker_step_factor"] > 1
    # The pick's height is the flap's median, raised by the slope at the flap's middle.
    _check_unfold(scene, plan, tol_cells=1.5,
                  pick_height_m=2 * scenes.LAYER_M + 0.12 * scene.flap[:, 0].mean())
    flat = plan_unfold(_sloped(scenes.flat_rectangle(), 0.12))
    assert flat.status == ALREADY_UNFOLDED


def test_empty_table_has_no_garment():
    plan = plan_unfold(scenes.empty_table())
    assert plan.status == NO_GARMENT and "no garment" in plan.reason
    assert plan.stages == {"segmentation": False, "clustering": False, "pick_place": False}
    assert plan.segmentation_image.size == 0


@pytest.mark.parametrize("cloud", [
    np.full((48, 64, 3), np.nan),  # an all-NaN depth image
    np.zeros((0, 3)),
    np.zeros((0,)),
    np.full((10, 3), np.inf),
    np.ones((5, 3)),  # too few points
])
def test_empty_or_nan_clouds_have_no_garment(cloud):
    plan = plan_unfold(cloud)
    assert plan.status == NO_GARMENT
    assert "finite points" in plan.reason


def test_a_garment_without_a_table_has_no_working_plane():
    """A wall (nothing horizontal) in view."""
    y, z = np.meshgrid(np.linspace(0, 1, 60), np.linspace(0, 1, 60))
    wall = np.column_stack([np.zeros(y.size), y.ravel(), z.ravel()])
    plan = plan_unfold(wall)
    assert plan.status == NO_GARMENT and "working plane" in plan.reason


@pytest.mark.parametrize(("cloud", "kwargs", "words"), [
    (np.zeros((10, 2)), {}, "shape (N, 3) or (H, W, 3)"),
    (np.zeros((4, 5, 4)), {}, "shape (N, 3) or (H, W, 3)"),
    (np.array([["a", "b", "c"]]), {}, "real numbers"),
    (np.zeros((10, 3), complex), {}, "real numbers"),
    (np.zeros((10, 3)), {"colors": np.zeros((9, 3))}, "colors must have"),
    (np.zeros((10, 3)), {"colors": np.full((10, 3), 2.0)}, "uint8 or floats in [0, 1]"),
])
def test_bad_inputs_raise_a_clear_value_error(cloud, kwargs, words):
    with pytest.raises(ValueError) as err:
        plan_unfold(cloud, **kwargs)
    assert words in str(err.value)


def test_colour_segmentation_needs_colours(edge_scene):
    with pytest.raises(ValueError, match="needs a cloud with colours"):
        plan_unfold(edge_scene.grid_W, UnfoldParams(segmentation="color"))


@pytest.mark.parametrize(("field", "value"), [
    ("sample_spacing_m", 0.0), ("min_layer_m", -1.0), ("noise_sigma_factor", -1.0),
    ("segmentation", "magic"),
    ("max_plane_tilt_deg", 90.0), ("plane_threshold_m", float("nan")), ("up_W", (0, 0, 0)),
])
def test_bad_parameters_are_refused(field, value):
    with pytest.raises(ValueError, match=field):
        UnfoldParams(**{field: value})


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hnp.arrays(np.float64, st.tuples(st.integers(0, 400), st.just(3)),
                  elements=st.one_of(st.floats(-2, 2), st.just(np.nan), st.just(np.inf))))
def test_any_cloud_gives_a_defined_plan(points):
    plan = plan_unfold(points)
    assert plan.status in STATUSES
    assert (plan.status == OK) == plan.pick_place
    assert plan.is_ok == bool(np.isfinite(plan.pick_W).all())


def test_pictures_are_written_like_the_papers_figures(edge_plan, tmp_path):
    written = write_pictures(edge_plan, tmp_path, prefix="edge_")
    assert [p.name for p in written] == ["edge_segmentation.png", "edge_clusters.png",
                                         "edge_paths.png"]
    for path in written:
        image = cv2.imread(str(path))
        assert image is not None and image.ndim == 3 and min(image.shape[:2]) > 100
    # Fig. 4's arrow: the blue pick → place arrow is drawn.
    paths = edge_plan.paths_image
    blue = (paths[..., 0] > 200) & (paths[..., 1] < 120) & (paths[..., 2] < 60)
    assert blue.sum() > 100
    flat = plan_unfold(scenes.flat_rectangle())
    assert [p.name for p in write_pictures(flat, tmp_path)] == ["segmentation.png",
                                                                 "clusters.png"]


def test_the_plan_carries_the_table_top_it_saw(edge_scene, edge_plan):
    """The working plane's visible extent (`support_xy_W`): the constructed table, 0.15 m
    around the garment, under it too."""
    lo, hi = edge_plan.support_xy_W.min(axis=0), edge_plan.support_xy_W.max(axis=0)
    np.testing.assert_allclose(lo, [-0.15, -0.15], atol=2 * scenes.SPACING_M)
    np.testing.assert_allclose(hi, [scenes.RECT[0] + 0.15, scenes.FLAP_APEX[1] + 0.12],
                               atol=2 * scenes.SPACING_M)

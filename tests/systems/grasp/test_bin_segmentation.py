"""Step 1 (bin segmentation) on constructed bins whose corners and walls are known."""

import math

import numpy as np
import pytest

from systems.grasp import bin_segmentation as mut
from systems.grasp.cloud import depth_to_points
from tests.systems.grasp import scenes

D = 0.8  # camera height above the ground [m]
UP_C = np.array([0.0, 0.0, -1.0])  # world +z in the (downward-looking) camera frame


def _world(points_C):
    X = scenes.X_WC(D)
    return points_C @ X[:3, :3].T + X[:3, 3]


def _box_grid(box, spacing=0.0035, cloth=None, noise=0.0, seed=0):
    return scenes.grid_from_heights(
        box.height_fn(cloth), half_x=0.31, half_y=0.23, spacing=spacing, distance_m=D,
        noise_m=noise, seed=seed,
    )


@pytest.mark.parametrize("yaw_deg", [0.0, 20.0, -35.0])
def test_box_corners_and_crop(yaw_deg):
    box = scenes.Box(size_x=0.45, size_y=0.32, yaw_rad=math.radians(yaw_deg))
    grid = _box_grid(box)
    params = mut.BinParams()
    seg = mut.segment_bin(grid, UP_C, params)
    assert seg.found, seg.reason
    # Corners on the rim's centreline within 1 cm (each true corner has a found one).
    found = _world(seg.corners)
    truth = box.rim_corners_W()
    err = np.linalg.norm(found[:, None] - truth[None], axis=2).min(axis=1)
    assert err.max() < 0.01
    assert np.allclose(found[:, 2], box.height, atol=0.005)
    # The crop keeps the inside and stays the wall margin (from the rim line) off the walls.
    p_W = _world(grid)
    u, v = box.local(p_W[..., 0], p_W[..., 1])
    rim_u, rim_v = box.size_x / 2 - box.wall / 2, box.size_y / 2 - box.wall / 2
    to_rim_line = np.minimum(rim_u - np.abs(u), rim_v - np.abs(v))
    assert seg.crop.any()
    assert to_rim_line[seg.crop].min() >= params.wall_margin_m - 0.002  # corner error
    deep_inside = to_rim_line > params.wall_margin_m + 0.005
    assert seg.crop[deep_inside].all()
    # Nothing of the walls or the ground outside is kept.
    assert not seg.crop[p_W[..., 2] > box.bottom + 0.01].any()
    assert not seg.crop[~box.inside(p_W[..., 0], p_W[..., 1])].any()


def test_volume_corners_span_floor_to_rim():
    box = scenes.Box(size_x=0.45, size_y=0.32)
    seg = mut.segment_bin(_box_grid(box), UP_C)
    assert seg.found
    vol = _world(seg.volume_corners)
    assert vol.shape == (8, 3)
    assert np.allclose(vol[:4, 2], box.height, atol=0.005)
    assert np.allclose(vol[4:, 2], box.bottom, atol=0.005)


@pytest.fixture(scope="module")
def rendered_box():
    box = scenes.Box()
    depth = scenes.render_depth(box.height_fn(), scenes.PICO, D, z_min=0.4, z_max=D + 0.02,
                                step=0.002)
    return box, depth


def test_the_highest_rim_is_the_bin():
    # A 10 cm deep tray standing inside the bin: its rim is a lower rectangle of edges.
    box = scenes.Box(size_x=0.45, size_y=0.32)
    tray = scenes.Box(size_x=0.24, size_y=0.16, height=0.10, centre=(0.03, 0.02))
    tray_h = tray.height_fn()

    def cloth(x, y):
        return tray_h(x, y) * (np.abs(x - 0.03) <= 0.12) * (np.abs(y - 0.02) <= 0.08)

    seg = mut.segment_bin(_box_grid(box, cloth=cloth), UP_C)
    assert seg.found, seg.reason
    err = np.linalg.norm(_world(seg.corners)[:, None] - box.rim_corners_W()[None], axis=2)
    assert err.min(axis=1).max() < 0.01
    # The tray alone on the ground is a bin (so it is the order that matters above).
    alone = mut.segment_bin(
        scenes.grid_from_heights(tray_h, half_x=0.31, half_y=0.23, spacing=0.0035,
                                 distance_m=D), UP_C,
    )
    assert alone.found, alone.reason
    assert np.allclose(_world(alone.corners)[:, 2], tray.height, atol=0.005)


def test_bin_found_in_a_noisy_pinhole_depth_image(rendered_box):
    box, depth = rendered_box
    rng = np.random.default_rng(3)
    noisy = depth + 0.005 * depth * rng.standard_normal(depth.shape)  # 0.5 % of the distance
    seg = mut.segment_bin(depth_to_points(noisy, scenes.PICO), UP_C)
    assert seg.found, seg.reason
    found = _world(seg.corners)
    # Seen from inside, the rim's detected edge is its outer one (the inner wall face is in
    # view, without a depth step): corners within 1 cm of the outer corners.
    outer = scenes.Box(size_x=box.size_x + box.wall, size_y=box.size_y + box.wall,
                       wall=box.wall, height=box.height).rim_corners_W()
    err = np.linalg.norm(found[:, None] - outer[None], axis=2).min(axis=1)
    assert err.max() < 0.01


def test_high_curvature_edges_mark_a_crease():
    # A sharp roof: two planes of slope 2 meeting along x = x0 (a grid column), continuous.
    x0 = -0.002
    grid = scenes.grid_from_heights(lambda x, y: 0.2 - 2.0 * np.abs(x - x0), half_x=0.05,
                                    half_y=0.05, spacing=0.004, distance_m=D)
    curvature = mut._curvature_grid(grid, UP_C, 3)
    edges = mut.detect_edges(grid, UP_C, depth_jump_m=0.03, curvature=curvature,
                             curvature_threshold=0.1)
    inner = edges[2:-2, 2:-2]  # away from the border (NaN boundary)
    x = _world(grid)[2:-2, 2:-2, 0]
    assert inner[np.abs(x - x0) < 0.001].all()
    assert not inner[np.abs(x - x0) > 0.006].any()
    assert not mut.detect_edges(grid, UP_C, depth_jump_m=0.03)[2:-2, 2:-2].any()


def test_no_bin_on_a_plane_or_a_towel():
    flat = scenes.grid_from_heights(lambda x, y: 0 * x, half_x=0.3, half_y=0.2, spacing=0.004,
                                    distance_m=D)
    seg = mut.segment_bin(flat, UP_C)
    assert not seg.found and seg.reason.startswith("no bin")
    assert seg.crop.all()  # the scene fallback keeps everything on the ground
    # A folded rectangular towel (2 cm slab) has four orthogonal top edges but no depth.
    def towel(x, y):
        return np.where((np.abs(x) < 0.15) & (np.abs(y) < 0.1), 0.02, 0.0)

    seg = mut.segment_bin(
        scenes.grid_from_heights(towel, half_x=0.3, half_y=0.2, spacing=0.004, distance_m=D),
        UP_C,
    )
    assert not seg.found
    assert "deep" in seg.reason


def test_edges_of_a_step():
    grid = scenes.grid_from_heights(lambda x, y: np.where(x < 0, 0.1, 0.0), half_x=0.1,
                                    half_y=0.05, spacing=0.005, distance_m=D)
    edges = mut.detect_edges(grid, UP_C, depth_jump_m=0.03)
    cols = np.flatnonzero(edges[5:-5, 5:-5].any(axis=0)) + 5  # away from the NaN border
    x = _world(grid)[0, cols, 0]
    assert np.all(x < 0) and np.all(x > -0.006)  # the high side, next to the step


def test_shrink_polygon_and_inside_distance():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    inner = mut.shrink_convex_polygon(square, 0.1)
    assert np.allclose(np.sort(inner, axis=0), [[0.1, 0.1], [0.1, 0.1], [0.9, 0.9], [0.9, 0.9]])
    assert mut.shrink_convex_polygon(square, 0.6) is None
    d = mut.polygon_inside_distance(np.array([[0.5, 0.5], [0.1, 0.5], [-0.2, 0.5]]), square)
    assert np.allclose(d, [0.5, 0.1, -0.2])


def test_bad_inputs():
    with pytest.raises(ValueError, match="grid"):
        mut.segment_bin(np.zeros((10, 3)), UP_C)
    with pytest.raises(ValueError, match="wall_margin_m"):
        mut.BinParams(wall_margin_m=-1.0)
    with pytest.raises(ValueError, match="curvature_window_px"):
        mut.BinParams(curvature_window_px=4)

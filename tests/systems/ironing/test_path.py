"""Skeleton graph, start/end leaves and the DFS ironing path (§4.1, Fig. 6)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from systems.ironing import path as mut
from systems.ironing.projection import contour_distance


def _check_connected(pixels: np.ndarray) -> None:
    steps = np.abs(np.diff(pixels, axis=0))
    assert np.all(steps.max(axis=1) == 1), "consecutive path pixels must be 8-neighbours"
    assert len({tuple(p) for p in pixels}) == len(pixels), "a path visits a pixel once"


def _l_region(h_start_col: int, v_start_row: int, shape=(80, 120), corner=(60, 90), t=5):
    """An L of thickness t: a horizontal arm on row corner[0] from column ``h_start_col``
    to the corner, and a vertical arm on column corner[1] from row ``v_start_row`` down
    to the corner."""
    region = np.zeros(shape, bool)
    r0, c0 = corner
    region[r0 - t // 2:r0 + t // 2 + 1, h_start_col:c0 + t // 2 + 1] = True
    region[v_start_row:r0 + t // 2 + 1, c0 - t // 2:c0 + t // 2 + 1] = True
    return region


@pytest.mark.parametrize(("h_start_col", "v_start_row", "starts_on"),
                         [(8, 30, "horizontal"), (40, 8, "vertical")])
def test_l_shaped_region_runs_from_the_end_nearer_the_contour_to_the_other(
        h_start_col, v_start_row, starts_on):
    garment = np.zeros((80, 120), bool)
    garment[1:79, 1:119] = True
    region = _l_region(h_start_col, v_start_row)
    cd = contour_distance(garment)
    out = mut.skeleton_path(region, cd)
    assert not out.is_empty
    _check_connected(out.pixels)
    h_end = np.array([60, h_start_col])  # free end of the horizontal arm
    v_end = np.array([v_start_row, 90])  # free end of the vertical arm
    near, far = (h_end, v_end) if starts_on == "horizontal" else (v_end, h_end)
    assert cd[tuple(near)] < cd[tuple(far)]
    assert np.linalg.norm(out.pixels[0] - near) <= 4, (out.pixels[0], near)
    assert np.linalg.norm(out.pixels[-1] - far) <= 4, (out.pixels[-1], far)
    # It goes round the corner.
    assert np.min(np.linalg.norm(out.pixels - [60, 90], axis=1)) <= 3
    # Every path pixel is a skeleton pixel inside the region, and the path covers the L.
    assert np.all(out.skeleton[out.pixels[:, 0], out.pixels[:, 1]])
    assert np.all(region[out.pixels[:, 0], out.pixels[:, 1]])
    assert len(out.pixels) >= (90 - h_start_col) + (60 - v_start_row) - 10


def test_a_straight_bar_is_traced_end_to_end_from_the_contour_side():
    garment = np.ones((40, 100), bool)
    region = np.zeros_like(garment)
    region[18:23, 5:60] = True
    out = mut.skeleton_path(region, contour_distance(garment))
    _check_connected(out.pixels)
    assert out.pixels[0, 1] <= 8 and out.pixels[-1, 1] >= 56
    assert np.all(np.abs(out.pixels[:, 0] - 20) <= 1)


def test_dfs_path_follows_tree_parents_and_reports_unreachable():
    # A path graph 0-1-2-3 with a side branch 1-4, and an isolated node 5.
    edges = [(0, 1), (1, 2), (2, 3), (1, 4)]
    i, j = np.array(edges).T
    adj = sparse.coo_matrix((np.ones(4), (i, j)), shape=(6, 6)).tocsr()
    adj = adj + adj.T
    np.testing.assert_array_equal(mut.dfs_path(adj, 0, 3), [0, 1, 2, 3])
    np.testing.assert_array_equal(mut.dfs_path(adj, 4, 3), [4, 1, 2, 3])
    np.testing.assert_array_equal(mut.dfs_path(adj, 2, 2), [2])
    assert len(mut.dfs_path(adj, 0, 5)) == 0


def test_skeleton_graph_degrees():
    sk = np.zeros((7, 7), bool)
    sk[3, 1:6] = True  # a bar
    sk[1:3, 3] = True  # a branch up from its middle
    g = mut.skeleton_graph(sk)
    deg = {tuple(p): d for p, d in zip(g.pixels, g.degree, strict=True)}
    assert deg[(3, 1)] == 1 and deg[(3, 5)] == 1 and deg[(1, 3)] == 1
    assert (g.adjacency != g.adjacency.T).nnz == 0


def test_degenerate_regions():
    cd = np.ones((20, 20))
    single = np.zeros((20, 20), bool)
    single[10, 10] = True
    out = mut.skeleton_path(single, cd)
    np.testing.assert_array_equal(out.pixels, [[10, 10]])
    ring = np.zeros((30, 30), bool)
    ring[5:25, 5:25] = True
    ring[9:21, 9:21] = False  # a ring: its skeleton has no leaves
    out = mut.skeleton_path(ring, contour_distance(np.ones((30, 30), bool)))
    assert len(out.pixels) > 10
    _check_connected(out.pixels)
    empty = mut.skeleton_path(np.zeros((5, 5), bool), np.zeros((5, 5)))
    assert empty.is_empty and empty.reason
    with pytest.raises(ValueError):
        mut.skeleton_path(np.zeros((5, 5), bool), np.zeros((4, 5)))

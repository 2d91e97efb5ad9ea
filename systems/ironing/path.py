"""The ironing path from the selected wrinkle region (§4.1, Fig. 6).

1. Zhang–Suen skeleton of the region (``skimage.morphology.skeletonize(method="zhang")``);
2. the skeleton pixels as a graph, joined to their 8-neighbours;
3. start = the leaf (degree-1 node) closest to the garment contour, end = the leaf furthest
   from it;
4. a depth-first search from the start (the root) reaching the end (the target); the path
   is the chain of DFS-tree parents from the end back to the start.

A skeleton without leaves (a ring) uses all of its pixels as candidates; a skeleton with a
single leaf ends at the pixel furthest from the contour; a one-pixel skeleton is a one-point
path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import sparse
from scipy.sparse import csgraph
from skimage.morphology import skeletonize

# Forward half of the 8-neighbourhood: each undirected edge is found once.
_HALF_NEIGHBOURS = ((0, 1), (1, -1), (1, 0), (1, 1))


@dataclass(frozen=True)
class SkeletonGraph:
    """Skeleton pixels ``pixels`` (M, 2) [row, col] and their 8-connectivity as a
    symmetric sparse adjacency matrix (M × M) with ``degree`` (M,)."""

    pixels: np.ndarray
    adjacency: sparse.csr_matrix
    degree: np.ndarray


@dataclass(frozen=True)
class SkeletonPath:
    """The ironing path in pixels ``pixels`` (K, 2) [row, col], from the start leaf to the
    end leaf, with the skeleton image; empty with a ``reason`` when there is none."""

    pixels: np.ndarray
    skeleton: np.ndarray
    reason: str = ""

    @property
    def is_empty(self) -> bool:
        return len(self.pixels) == 0


def skeleton_graph(skeleton: np.ndarray) -> SkeletonGraph:
    """The graph of a binary skeleton image: nodes are its pixels (raster order), edges
    join 8-neighbours."""
    sk = np.asarray(skeleton, dtype=bool)
    if sk.ndim != 2:
        raise ValueError(f"skeleton must be 2-D, got shape {sk.shape}")
    rows, cols = np.nonzero(sk)
    m = len(rows)
    index = np.full(sk.shape, -1, dtype=np.int64)
    index[rows, cols] = np.arange(m)
    padded = np.pad(index, 1, constant_values=-1)
    src, dst = [], []
    for dr, dc in _HALF_NEIGHBOURS:
        nb = padded[rows + 1 + dr, cols + 1 + dc]
        ok = nb >= 0
        src.append(np.arange(m)[ok])
        dst.append(nb[ok])
    src = np.concatenate(src) if src else np.zeros(0, np.int64)
    dst = np.concatenate(dst) if dst else np.zeros(0, np.int64)
    adj = sparse.coo_matrix((np.ones(len(src)), (src, dst)), shape=(m, m)).tocsr()
    adj = ((adj + adj.T) > 0).astype(np.float64).tocsr()
    degree = np.asarray(adj.sum(axis=1)).ravel().astype(np.int64)
    return SkeletonGraph(np.stack([rows, cols], axis=1), adj, degree)


@njit(cache=True)
def _chain_to_root(predecessors, start, end):
    """Nodes from ``start`` to ``end`` following the DFS-tree parents back from ``end``."""
    n = 1
    k = end
    while k != start and k >= 0:
        k = predecessors[k]
        n += 1
    out = np.empty(n, np.int64)
    k = end
    for t in range(n - 1, -1, -1):
        out[t] = k
        if k == start:
            break
        k = predecessors[k]
    return out


def dfs_path(adjacency: sparse.csr_matrix, start: int, end: int) -> np.ndarray:
    """Node indices of the depth-first-search tree path from ``start`` (root) to ``end``;
    empty when ``end`` is not reachable."""
    _, pred = csgraph.depth_first_order(adjacency, start, directed=False,
                                        return_predecessors=True)
    if end != start and pred[end] < 0:
        return np.zeros(0, np.int64)
    return _chain_to_root(pred.astype(np.int64), int(start), int(end))


def skeleton_path(region: np.ndarray, contour_dist: np.ndarray) -> SkeletonPath:
    """The ironing path of a wrinkle region (§4.1): Zhang–Suen skeleton, its graph, start =
    leaf nearest the garment contour, end = leaf furthest from it (``contour_dist`` (H, W):
    each pixel's distance to the garment contour), and the DFS path between them."""
    region = np.asarray(region, dtype=bool)
    contour_dist = np.asarray(contour_dist, dtype=np.float64)
    if region.ndim != 2 or region.shape != contour_dist.shape:
        raise ValueError(f"region {region.shape} and contour distance {contour_dist.shape} "
                         "must be 2-D images of one shape")
    if not region.any():
        return SkeletonPath(np.zeros((0, 2), np.int64), region.copy(), "empty region")
    skel = skeletonize(region, method="zhang")
    graph = skeleton_graph(skel)
    if len(graph.pixels) == 0:
        return SkeletonPath(np.zeros((0, 2), np.int64), skel, "empty skeleton")
    dist = contour_dist[graph.pixels[:, 0], graph.pixels[:, 1]]
    leaves = np.flatnonzero(graph.degree == 1)
    candidates = leaves if len(leaves) else np.arange(len(graph.pixels))
    start = int(candidates[np.argmin(dist[candidates])])
    # Only the skeleton component of the start can be reached.
    _, comp = csgraph.connected_components(graph.adjacency, directed=False)
    same = candidates[(comp[candidates] == comp[start]) & (candidates != start)]
    if len(same) == 0:  # a single leaf (or one pixel): end at the furthest pixel
        same = np.flatnonzero((comp == comp[start]) & (np.arange(len(comp)) != start))
    if len(same) == 0:
        return SkeletonPath(graph.pixels[[start]], skel)
    end = int(same[np.argmax(dist[same])])
    nodes = dfs_path(graph.adjacency, start, end)
    return SkeletonPath(graph.pixels[nodes], skel)

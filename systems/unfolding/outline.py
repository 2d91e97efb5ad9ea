"""§3.1, last part: the segmentation mask, the garment outline and its approximated polygon.

"This image can contain some empty pixels due to non-uniformities in the point distribution
[...] therefore [...] a morphological closing operation [...]. Once the mask has been
obtained, the garment outline is extracted from the mask using a blob labeling algorithm.
This outline is simplified using the Ramer-Douglas-Peucker algorithm [28] to obtain a garment
approximated polygon. Each edge of this polygon represents one possible fold candidate."

Points and polygons here are ``[row, col]`` arrays (OpenCV's are (x, y) = (col, row)).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy import ndimage as ndi


def close_mask(occupancy: np.ndarray, radius_px: int) -> np.ndarray:
    """Morphological closing (dilation then erosion) of a bool mask with a disk of
    ``radius_px`` (OpenCV), which fills the empty buckets between sampled points."""
    if radius_px < 1:
        return occupancy.astype(bool)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius_px + 1,) * 2)
    closed = cv2.morphologyEx(occupancy.astype(np.uint8), cv2.MORPH_CLOSE, kernel)
    return closed.astype(bool)


def largest_blob(mask: np.ndarray) -> np.ndarray:
    """The largest 8-connected blob of a bool mask (blob labelling), its holes filled: the
    garment covers the inside of its outline (an interior hole is an unseen patch)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8),
                                                           connectivity=8)
    if n <= 1:
        return np.zeros(mask.shape, dtype=bool)
    biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return ndi.binary_fill_holes(labels == biggest)


def outer_contour(mask: np.ndarray) -> np.ndarray:
    """The outer contour (K, 2) ``[row, col]`` of the largest blob of a bool mask: the
    centres of its boundary pixels in order (OpenCV ``findContours``); (0, 2) if empty."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.zeros((0, 2))
    best = max(contours, key=cv2.contourArea)
    return best[:, 0, ::-1].astype(np.float64)


def approximate_polygon(contour_rc: np.ndarray, epsilon_frac: float) -> np.ndarray:
    """The Ramer–Douglas–Peucker simplification (``cv2.approxPolyDP``, closed) of a contour,
    with tolerance ``epsilon_frac`` × its perimeter: the garment approximated polygon, (P, 2)
    ``[row, col]`` vertices; edge k runs from vertex k to vertex k + 1 (mod P)."""
    if len(contour_rc) < 3:
        return np.zeros((0, 2))
    xy = np.ascontiguousarray(contour_rc[:, ::-1], dtype=np.float32)[:, None, :]
    poly = cv2.approxPolyDP(xy, rdp_tolerance(contour_rc, epsilon_frac), True)
    return poly[:, 0, ::-1].astype(np.float64)


def rdp_tolerance(contour_rc: np.ndarray, epsilon_frac: float) -> float:
    """The RDP tolerance [px] of :func:`approximate_polygon`: ``epsilon_frac`` × the closed
    contour's perimeter, the furthest an outline point may lie from the polygon edge that
    stands for it."""
    if len(contour_rc) < 2:
        return 0.0
    xy = np.ascontiguousarray(contour_rc[:, ::-1], dtype=np.float32)[:, None, :]
    return float(epsilon_frac * cv2.arcLength(xy, True))


def fit_polygon_edges(contour_rc: np.ndarray, polygon_rc: np.ndarray, trim: float = 0.15,
                      min_angle_deg: float = 10.0) -> np.ndarray:
    """The RDP polygon refined by least squares (ours): RDP keeps contour points as vertices,
    so a rounded or frayed corner moves a vertex, and with it an edge's direction, by up to
    the RDP tolerance. Each edge is refit (``cv2.fitLine``) to the contour points between its
    vertices, ``trim`` of them dropped at either end (the corners), and each vertex becomes
    the crossing of its two edges' lines; a vertex whose edges meet at less than
    ``min_angle_deg`` (nearly collinear, a poorly conditioned crossing) or whose edge has too
    few points keeps its RDP position."""
    P = len(polygon_rc)
    if P < 3 or len(contour_rc) < 3 * P:
        return np.asarray(polygon_rc, dtype=np.float64).copy()
    d = np.linalg.norm(contour_rc[None, :, :] - polygon_rc[:, None, :], axis=2)
    idx = np.argmin(d, axis=1)
    order = np.argsort(idx)
    if not np.array_equal(order, np.roll(np.arange(P), -int(np.argmin(idx)))):
        return np.asarray(polygon_rc, dtype=np.float64).copy()  # vertices not in contour order
    n = len(contour_rc)
    lines = []
    for k in range(P):
        i0, i1 = idx[k], idx[(k + 1) % P]
        span = (i1 - i0) % n
        cut = int(trim * span)
        pts = contour_rc[(i0 + np.arange(cut, span - cut + 1)) % n]
        if len(pts) < 4:
            lines.append(None)
            continue
        vx, vy, x0, y0 = cv2.fitLine(np.ascontiguousarray(pts, np.float32), cv2.DIST_L2, 0,
                                     0.01, 0.01).ravel()
        lines.append((np.array([x0, y0], np.float64), np.array([vx, vy], np.float64)))
    out = np.asarray(polygon_rc, dtype=np.float64).copy()
    sin_min = np.sin(np.radians(min_angle_deg))
    for k in range(P):
        prev, cur = lines[k - 1], lines[k]
        if prev is None or cur is None:
            continue
        (p0, u0), (p1, u1) = prev, cur
        cross = u0[0] * u1[1] - u0[1] * u1[0]
        if abs(cross) < sin_min:
            continue
        t = ((p1 - p0)[0] * u1[1] - (p1 - p0)[1] * u1[0]) / cross
        out[k] = p0 + t * u0
    return out


def _outward_normals(p: np.ndarray) -> np.ndarray:
    e = np.roll(p, -1, axis=0) - p
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    n = np.column_stack([e[:, 1], -e[:, 0]]) * (1.0 if area > 0 else -1.0)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def pixel_boundary_offsets(polygon_rc: np.ndarray) -> np.ndarray:
    """How far (P,) [px] beyond the centres of a mask's boundary pixels its true boundary
    lies, per polygon edge: the mask covers its boundary pixels whole, and along an edge
    of normal n the pixel staircase's mean boundary is 0.5 · max(|n_row|, |n_col|) beyond
    the line through their centres (0.5 px for an axis-aligned edge, 0.35 px at 45°)."""
    p = np.asarray(polygon_rc, dtype=np.float64)
    if len(p) < 3:
        return np.zeros(len(p))
    return 0.5 * np.abs(_outward_normals(p)).max(axis=1)


def offset_polygon(polygon_rc: np.ndarray, distances_px) -> np.ndarray:
    """The polygon with edge k moved outwards by ``distances_px[k]`` (or one distance for
    all); each vertex moves to the crossing of its two moved edges (along the first edge's
    normal when they are nearly parallel)."""
    p = np.asarray(polygon_rc, dtype=np.float64)
    if len(p) < 3:
        return p.copy()
    d = np.broadcast_to(np.asarray(distances_px, dtype=np.float64), (len(p),))
    n = _outward_normals(p)
    n_prev, d_prev = np.roll(n, 1, axis=0), np.roll(d, 1)  # the edge ending at vertex i
    out = p.copy()
    for i in range(len(p)):
        A = np.array([n_prev[i], n[i]])
        if abs(np.linalg.det(A)) < 0.05:
            out[i] = p[i] + d[i] * n[i]
        else:
            out[i] = p[i] + np.linalg.solve(A, np.array([d_prev[i], d[i]]))
    return out


def polygon_edges(polygon_rc: np.ndarray) -> np.ndarray:
    """The edges (P, 2, 2) of a closed polygon: edge k = (vertex k, vertex k + 1 mod P)."""
    return np.stack([polygon_rc, np.roll(polygon_rc, -1, axis=0)], axis=1)


def fit_fold_edge(contour_rc: np.ndarray, polygon_rc: np.ndarray, k: int, tol_px: float,
                  iterations: int = 3) -> np.ndarray:
    """Polygon edge ``k``, the fold edge (2, 2), refit to every outline point on its line
    (ours).

    A fold is a straight line, and the hinge along it can leave the outline and come back
    (the two legs of a pair of trousers folded across, a sleeve's gap), so that RDP cuts it
    into several edges, each short and tilted by its corners. The mirroring axis of §3.3 is
    the fold edge's line: it is fitted (least squares, ``cv2.fitLine``) to the contour points
    (boundary pixel centres) within ``tol_px`` of the edge's line along its whole length
    (the planner passes the RDP tolerance, :func:`rdp_tolerance`: the points the polygon
    lets the edge stand for), the band halved about the fitted line on each of the
    ``iterations`` repeats (down to 1.5 px), so that the ends of the adjacent edges, which
    meet the line at its corners, drop out; then moved outwards to the pixels' boundary as
    :func:`pixel_boundary_offsets` moves the polygon. The endpoints are the edge's,
    projected onto that line; the edge is returned unchanged when fewer than 4 points
    qualify."""
    P = len(polygon_rc)
    a = np.asarray(polygon_rc[k], dtype=np.float64)
    b = np.asarray(polygon_rc[(k + 1) % P], dtype=np.float64)
    length = float(np.linalg.norm(b - a))
    if length == 0 or len(contour_rc) < 4 or P < 3:
        return np.array([a, b])
    outward = _outward_normals(np.asarray(polygon_rc, dtype=np.float64))[k]
    p0, u, band = a, (b - a) / length, float(tol_px)
    fitted = False
    for _ in range(iterations):
        n = np.array([-u[1], u[0]])
        near = np.abs((contour_rc - p0) @ n) <= band
        if near.sum() < 4:
            break
        vx, vy, x0, y0 = cv2.fitLine(np.ascontiguousarray(contour_rc[near], np.float32),
                                     cv2.DIST_L2, 0, 0.01, 0.01).ravel()
        p0 = np.array([x0, y0], np.float64)
        u = np.array([vx, vy], np.float64)
        u = u if u @ (b - a) >= 0 else -u
        band = max(0.5 * band, 1.5)
        fitted = True
    if not fitted:
        return np.array([a, b])
    n = np.array([-u[1], u[0]])
    n = n if n @ outward >= 0 else -n
    p0 = p0 + 0.5 * float(np.abs(n).max()) * n
    return np.array([p0 + ((a - p0) @ u) * u, p0 + ((b - p0) @ u) * u])

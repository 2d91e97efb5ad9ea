"""Step 1 of the point-cloud paper (§II-A): find the bin in an organized cloud and crop its
inside, away from the walls.

1. edges of the organized cloud (Choi et al. 2013, the paper's ref. [13]): occluding
   depth-discontinuity edges, NaN boundaries and high-curvature edges;
2. RANSAC planes through the edge points whose normal is parallel to the ground's; the plane
   farthest from the ground (highest) is the bin's top (rim) plane;
3. four RANSAC lines through the rim points (in the rim plane); their four intersections are
   the corners, each verified to join two orthogonal lines;
4. the convex hull of the corners, shrunk by a safety margin from the walls, crops the bin's
   inside (a prism from the floor to just above the rim).

All geometry is in the cloud's frame; ``up`` is the world's +z in that frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull, QhullError

from systems.grasp.cloud import FloatArray, plane_basis, valid_mask


@dataclass(frozen=True)
class BinParams:
    """Parameters of step 1. None of them is in the paper's Table I except where noted; the
    values suit a bin seen from 0.4–1.5 m by a ToF or structured-light camera."""

    depth_jump_m: float = 0.03  # occluding-edge depth step (PCL's th_depth_discon; Table I's
    # "depth threshold" value, chosen above ~3σ of the Pico Flexx's neighbour difference)
    curvature_threshold: float = 0.1  # Table I "curvature threshold": high-curvature edges
    # High-curvature edges (the third edge type of ref. [13]) are off by default: at a ToF
    # camera's noise (Pico Flexx σ ≈ 1 % of the distance) the surface variation of a raw
    # patch exceeds 0.1 almost everywhere (at 4 mm noise, 30 of 36 thousand points of a bin
    # scene), which floods the edge set; the rim is found from the depth discontinuities.
    use_curvature_edges: bool = False
    curvature_window_px: int = 3  # patch of the curvature (surface variation) estimate
    plane_distance_m: float = 0.01  # RANSAC plane inlier distance
    parallel_tolerance_deg: float = 15.0  # rim-plane normal vs. ground normal
    max_planes: int = 5  # sequential RANSAC planes through the edges
    min_plane_inliers: int = 60
    line_distance_m: float = 0.01  # RANSAC line inlier distance
    line_exclusion_m: float = 0.03  # band removed around a found line (inner + outer rim edge)
    min_side_m: float = 0.10  # shortest bin side
    max_lines: int = 8
    min_line_inliers: int = 15
    orthogonality_tolerance_deg: float = 10.0  # corner check: |angle − 90°| below this
    wall_margin_m: float = 0.04  # safe space from the walls (§II-A "safe space")
    above_rim_m: float = 0.15  # the crop keeps cloth up to this above the rim
    min_bin_depth_m: float = 0.05  # the rim must rise this far above the lowest inside point
    # (a folded rectangular towel on a table also has four orthogonal top edges)
    ransac_hypotheses: int = 256
    seed: int = 0  # RANSAC sampling

    def __post_init__(self) -> None:
        for name in (
            "depth_jump_m", "plane_distance_m", "line_distance_m", "line_exclusion_m",
            "min_side_m", "curvature_threshold",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"BinParams.{name} must be finite and positive, got {value!r}")
        for name in ("wall_margin_m", "above_rim_m", "min_bin_depth_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"BinParams.{name} must be finite and ≥ 0, got {value!r}")
        for name in ("parallel_tolerance_deg", "orthogonality_tolerance_deg"):
            value = getattr(self, name)
            if not 0 < value < 45:
                raise ValueError(f"BinParams.{name} must be in (0, 45) degrees, got {value!r}")
        if self.curvature_window_px < 3 or self.curvature_window_px % 2 == 0:
            raise ValueError(
                f"BinParams.curvature_window_px must be odd and ≥ 3, got "
                f"{self.curvature_window_px!r}"
            )


@dataclass(frozen=True, eq=False)
class Plane:
    """``normal · p = offset``; ``normal`` unit, oriented along up."""

    normal: FloatArray
    offset: float
    inliers: NDArray[np.int64]  # indices into the points the plane was fitted to

    def distance(self, points: FloatArray) -> FloatArray:
        return points @ self.normal - self.offset


@dataclass(frozen=True, eq=False)
class Line2D:
    """A line in the rim plane's (e1, e2) coordinates: ``point + t · direction``."""

    point: FloatArray
    direction: FloatArray
    inliers: int
    extent_m: float


@dataclass(frozen=True, eq=False)
class BinSegmentation:
    """Where the bin is and which points are inside it.

    ``found`` False means no bin was recognised (``reason`` says why); then the scene is the
    whole cloud above its ground plane (see :func:`segment_scene`) and ``corners`` is empty.
    ``normal`` is the top plane's (or the ground's) normal, along up; ``(e1, e2)`` a basis of
    that plane; ``border_2d`` the bin's rim polygon (or the cloud's convex hull) in (e1, e2)
    coordinates, counter-clockwise; ``crop`` (H, W) the points kept for the next steps.
    """

    found: bool
    reason: str
    normal: FloatArray
    e1: FloatArray
    e2: FloatArray
    top_offset: float  # rim plane (or ground plane) offset along normal
    corners: FloatArray  # (4, 3) rim corners, CCW about normal; (0, 3) if not found
    volume_corners: FloatArray  # (8, 3): the crop prism's corners (4 top, 4 bottom)
    border_2d: FloatArray  # (K, 2)
    crop: NDArray[np.bool_]
    edges: NDArray[np.bool_]
    rim: NDArray[np.bool_]

    def to_2d(self, points: FloatArray) -> FloatArray:
        return np.stack([points @ self.e1, points @ self.e2], axis=-1)

    def border_distance(self, points: FloatArray) -> FloatArray:
        """Distance [m] of each point's ground projection from the border polygon (positive
        inside)."""
        return polygon_inside_distance(self.to_2d(np.atleast_2d(points)), self.border_2d)


# ---------------------------------------------------------------------------------------------
# Edges.


def detect_edges(
    grid: FloatArray,
    up: FloatArray,
    *,
    depth_jump_m: float,
    curvature: FloatArray | None = None,
    curvature_threshold: float = 0.1,
) -> NDArray[np.bool_]:
    """Edge points of an organized cloud (ref. [13] labels, H × W bool).

    * occluding: a 4-neighbour is lower (along ``up``) by more than ``depth_jump_m`` — the
      point is the near side of a depth discontinuity;
    * NaN boundary: a 4-neighbour has no point (the image border counts as no point);
    * high curvature: ``curvature > curvature_threshold`` (when ``curvature`` is given).
    """
    valid = valid_mask(grid)
    h = np.where(valid, grid @ up, np.nan)
    hp = np.pad(h, 1, constant_values=np.nan)
    H, W = h.shape
    occluding = np.zeros((H, W), dtype=bool)
    boundary = np.zeros((H, W), dtype=bool)
    with np.errstate(invalid="ignore"):
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            nb = hp[1 + dr : 1 + dr + H, 1 + dc : 1 + dc + W]
            occluding |= h - nb > depth_jump_m
            boundary |= np.isnan(nb)
    edges = valid & (occluding | boundary)
    if curvature is not None:
        with np.errstate(invalid="ignore"):
            edges |= valid & (curvature > curvature_threshold)
    return edges


# ---------------------------------------------------------------------------------------------
# RANSAC.


def ransac_parallel_plane(
    points: FloatArray,
    up: FloatArray,
    *,
    distance_m: float,
    max_angle_deg: float,
    rng: np.random.Generator,
    hypotheses: int = 256,
    score_sample: int = 1000,
) -> Plane | None:
    """The RANSAC plane (Fischler & Bolles 1981) with the most inliers among those whose
    normal is within ``max_angle_deg`` of ``up``; refined by least squares on its inliers.
    Hypotheses are scored on at most ``score_sample`` points, all at once (vectorised)."""
    n_pts = points.shape[0]
    if n_pts < 3:
        return None
    cos_max = math.cos(math.radians(max_angle_deg))
    idx = rng.integers(0, n_pts, size=(hypotheses, 3))
    a, b, c = points[idx[:, 0]], points[idx[:, 1]], points[idx[:, 2]]
    nrm = np.cross(b - a, c - a)
    norm = np.linalg.norm(nrm, axis=1)
    ok = norm > 1e-12
    nrm = nrm[ok] / norm[ok, None]
    a = a[ok]
    nrm *= np.sign(nrm @ up)[:, None] + (nrm @ up == 0)[:, None]
    keep = nrm @ up >= cos_max
    # Always include the exactly-parallel hypotheses through sampled points (robust when the
    # edge set is thin, e.g. a rim seen edge-on).
    extra = points[rng.integers(0, n_pts, size=max(8, hypotheses // 8))]
    nrm = np.vstack([nrm[keep], np.repeat(up[None], extra.shape[0], axis=0)])
    a = np.vstack([a[keep], extra])
    if nrm.shape[0] == 0:
        return None
    offs = np.sum(nrm * a, axis=1)
    sample = points if n_pts <= score_sample else points[rng.choice(n_pts, score_sample, False)]
    counts = (np.abs(sample @ nrm.T - offs) <= distance_m).sum(axis=0)
    best = int(np.argmax(counts))
    normal, offset = nrm[best], offs[best]
    for _ in range(2):  # least-squares refinement on the inliers
        inl = np.abs(points @ normal - offset) <= distance_m
        if inl.sum() < 3:
            break
        q = points[inl]
        centroid = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - centroid, full_matrices=False)
        n_new = vt[2] * (1.0 if vt[2] @ up >= 0 else -1.0)
        if n_new @ up < cos_max:
            break
        normal, offset = n_new, float(n_new @ centroid)
    inliers = np.flatnonzero(np.abs(points @ normal - offset) <= distance_m)
    return Plane(normal, float(offset), inliers)


def sequential_parallel_planes(
    points: FloatArray, up: FloatArray, params: BinParams, rng: np.random.Generator
) -> list[Plane]:
    """Up to ``params.max_planes`` planes parallel to the ground, each RANSAC-fitted to the
    points the previous ones left (inliers index ``points``)."""
    remaining = np.arange(points.shape[0])
    planes: list[Plane] = []
    for _ in range(params.max_planes):
        if remaining.size < params.min_plane_inliers:
            break
        plane = ransac_parallel_plane(
            points[remaining], up, distance_m=params.plane_distance_m,
            max_angle_deg=params.parallel_tolerance_deg, rng=rng,
            hypotheses=params.ransac_hypotheses,
        )
        if plane is None or plane.inliers.size < params.min_plane_inliers:
            break
        planes.append(Plane(plane.normal, plane.offset, remaining[plane.inliers]))
        remaining = np.delete(remaining, plane.inliers)
    return planes


def ransac_lines_2d(
    pts: FloatArray, params: BinParams, rng: np.random.Generator
) -> list[Line2D]:
    """Sequential RANSAC lines through 2-D points, strongest first. After each line the band
    of ±``line_exclusion_m`` around it is removed (a rim has an inner and an outer edge)."""
    lines: list[Line2D] = []
    remaining = pts
    for _ in range(params.max_lines):
        n_pts = remaining.shape[0]
        if n_pts < max(2, params.min_line_inliers):
            break
        idx = rng.integers(0, n_pts, size=(params.ransac_hypotheses, 2))
        a, b = remaining[idx[:, 0]], remaining[idx[:, 1]]
        d = b - a
        ln = np.linalg.norm(d, axis=1)
        ok = ln > 1e-9
        if not ok.any():
            break
        a, d = a[ok], d[ok] / ln[ok, None]
        nrm = np.stack([-d[:, 1], d[:, 0]], axis=1)
        dist = np.abs(np.einsum("pk,hk->ph", remaining, nrm) - np.sum(a * nrm, axis=1))
        counts = (dist <= params.line_distance_m).sum(axis=0)
        best = int(np.argmax(counts))
        point, direction = a[best], d[best]
        for _ in range(2):  # total least squares on the inliers
            nvec = np.array([-direction[1], direction[0]])
            inl = np.abs((remaining - point) @ nvec) <= params.line_distance_m
            if inl.sum() < 2:
                break
            q = remaining[inl]
            point = q.mean(axis=0)
            _, _, vt = np.linalg.svd(q - point, full_matrices=False)
            direction = vt[0]
        nvec = np.array([-direction[1], direction[0]])
        inl = np.abs((remaining - point) @ nvec) <= params.line_distance_m
        if inl.sum() < params.min_line_inliers:
            break
        # The extent counts every rim point on the line, also those in the bands already
        # removed around earlier (perpendicular) lines near the corners.
        on_line = np.abs((pts - point) @ nvec) <= params.line_distance_m
        t = (pts[on_line] - point) @ direction
        extent = float(t.max() - t.min())
        t = (remaining[inl] - point) @ direction
        # Centre the line on the rim: refit to the whole band (inner and outer edge), away
        # from its ends where the perpendicular sides cross it.
        band = np.abs((remaining - point) @ nvec) <= params.line_exclusion_m
        tb = (remaining - point) @ direction
        lo, hi = np.percentile(t, [10.0, 90.0])
        core = band & (tb >= lo) & (tb <= hi)
        if core.sum() >= 2:
            q = remaining[core]
            centre = q.mean(axis=0)
            _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
            if abs(vt[0] @ direction) > math.cos(math.radians(params.orthogonality_tolerance_deg)):
                point, direction = centre, vt[0]
        remaining = remaining[~band]
        if extent >= params.min_side_m:
            lines.append(Line2D(point, direction, int(inl.sum()), extent))
    return lines


def _angle_deg(u: FloatArray, v: FloatArray) -> float:
    """Angle between two undirected 2-D lines, in [0, 90]."""
    c = abs(float(u @ v))
    return math.degrees(math.acos(min(1.0, c)))


def _intersect(l1: Line2D, l2: Line2D) -> FloatArray:
    A = np.column_stack([l1.direction, -l2.direction])
    t = np.linalg.solve(A, l2.point - l1.point)
    return l1.point + t[0] * l1.direction


def rectangle_from_lines(
    lines: list[Line2D], params: BinParams
) -> tuple[FloatArray | None, str]:
    """Four corners (CCW, 2-D) from the strongest two pairs of parallel lines that are
    orthogonal to each other, or None and why. Each corner joins two lines whose angle is
    within ``orthogonality_tolerance_deg`` of 90°."""
    tol = params.orthogonality_tolerance_deg

    def offset(a: Line2D, b: Line2D) -> float:
        nvec = np.array([-a.direction[1], a.direction[0]])
        return abs(float((b.point - a.point) @ nvec))

    for i, li in enumerate(lines):
        partners = [
            lj for j, lj in enumerate(lines)
            if j != i and _angle_deg(li.direction, lj.direction) < tol
            and offset(li, lj) >= params.min_side_m
        ]
        perps = [lj for lj in lines if 90.0 - _angle_deg(li.direction, lj.direction) < tol]
        if not partners or len(perps) < 2:
            continue
        lk = perps[0]
        perp_partners = [
            lm for lm in perps[1:]
            if _angle_deg(lk.direction, lm.direction) < tol and offset(lk, lm) >= params.min_side_m
        ]
        if not perp_partners:
            continue
        fam_a, fam_b = (li, partners[0]), (lk, perp_partners[0])
        corners = []
        for la in fam_a:
            for lb in fam_b:
                angle = _angle_deg(la.direction, lb.direction)
                if 90.0 - angle >= tol:
                    return None, f"corner lines meet at {angle:.1f}°, not orthogonal"
                corners.append(_intersect(la, lb))
        c = np.array(corners)
        centre = c.mean(axis=0)
        order = np.argsort(np.arctan2(c[:, 1] - centre[1], c[:, 0] - centre[0]))
        return c[order], ""
    if len(lines) < 4:
        return None, f"only {len(lines)} rim line(s) of at least {params.min_side_m} m found"
    return None, "no two pairs of parallel, mutually orthogonal rim lines"


# ---------------------------------------------------------------------------------------------
# Polygons.


def shrink_convex_polygon(poly: FloatArray, margin: float) -> FloatArray | None:
    """The CCW convex polygon with every edge moved inward by ``margin`` (None if it
    vanishes)."""
    if margin == 0:
        return poly.copy()
    k = poly.shape[0]
    pts, dirs = [], []
    for i in range(k):
        a, b = poly[i], poly[(i + 1) % k]
        d = (b - a) / np.linalg.norm(b - a)
        inward = np.array([-d[1], d[0]])
        pts.append(a + margin * inward)
        dirs.append(d)
    out = []
    for i in range(k):
        j = (i - 1) % k
        A = np.column_stack([dirs[j], -dirs[i]])
        if abs(np.linalg.det(A)) < 1e-12:
            return None
        t = np.linalg.solve(A, pts[i] - pts[j])
        out.append(pts[j] + t[0] * dirs[j])
    out = np.array(out)
    # The shrunken polygon must keep the orientation and lie inside the original.
    if _signed_area(out) <= 0 or np.any(polygon_inside_distance(out, poly) < margin - 1e-9):
        return None
    return out


def _signed_area(poly: FloatArray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_inside_distance(pts: FloatArray, poly: FloatArray) -> FloatArray:
    """Signed distance of 2-D points to the edges of a CCW convex polygon: the minimum over
    edges of the inward distance to the edge's line (positive inside)."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    d = b - a
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    inward = np.stack([-d[:, 1], d[:, 0]], axis=1)
    dist = np.einsum("pk,ek->pe", pts, inward) - np.sum(a * inward, axis=1)
    return dist.min(axis=1)


# ---------------------------------------------------------------------------------------------
# The segmentation.


def _curvature_grid(grid: FloatArray, up: FloatArray, window_px: int) -> FloatArray:
    from systems.grasp.surface import mls_smooth

    # A radius far beyond the window keeps every window neighbour (weights ≈ 1): the window
    # alone sets the patch.
    return mls_smooth(grid, up, radius_m=10.0, order=1, window_px=window_px).curvature


def segment_bin(
    grid: FloatArray, up: FloatArray, params: BinParams | None = None
) -> BinSegmentation:
    """Step 1: the bin's rim, corners and crop in an organized cloud (module docstring).

    Returns a :class:`BinSegmentation` with ``found`` False (and the reason) when no bin is
    recognised; in that case the crop is that of :func:`segment_scene`.

    Raises:
        ValueError: ``grid`` is not (H, W, 3).
    """
    params = params or BinParams()
    if grid.ndim != 3 or grid.shape[2] != 3:
        raise ValueError(f"grid must be an organized (H, W, 3) cloud, got {grid.shape}")
    up = up / np.linalg.norm(up)
    rng = np.random.default_rng(params.seed)
    valid = valid_mask(grid)
    curvature = (
        _curvature_grid(grid, up, params.curvature_window_px)
        if params.use_curvature_edges else None
    )
    edges = detect_edges(
        grid, up, depth_jump_m=params.depth_jump_m, curvature=curvature,
        curvature_threshold=params.curvature_threshold,
    )
    edge_rc = np.argwhere(edges)
    edge_pts = grid[edges]
    planes = sequential_parallel_planes(edge_pts, up, params, rng)
    planes.sort(key=lambda p: -p.offset)  # farthest from the ground first
    reason = "no edge plane parallel to the ground" if not planes else ""
    for plane in planes:
        e1, e2 = plane_basis(plane.normal)
        rim_pts = edge_pts[plane.inliers]
        pts2 = np.stack([rim_pts @ e1, rim_pts @ e2], axis=1)
        lines = ransac_lines_2d(pts2, params, rng)
        corners2, why = rectangle_from_lines(lines, params)
        if corners2 is None:
            reason = f"top plane at {plane.offset:.3f} m: {why}"
            continue
        inner = shrink_convex_polygon(corners2, params.wall_margin_m)
        if inner is None:
            reason = f"wall margin {params.wall_margin_m} m leaves nothing of the bin"
            continue
        n = plane.normal
        top = plane.offset
        pts_all = np.where(valid[..., None], grid, 0.0)
        xy = np.stack([pts_all @ e1, pts_all @ e2], axis=-1).reshape(-1, 2)
        h = (pts_all @ n).reshape(-1) - top
        inside = polygon_inside_distance(xy, inner) >= 0
        crop = (valid.reshape(-1) & inside & (h <= params.above_rim_m)).reshape(valid.shape)
        if not crop.any():
            reason = f"top plane at {top:.3f} m: the bin's inside holds no point"
            continue
        bottom = float(np.min(h.reshape(valid.shape)[crop]))
        if -bottom < params.min_bin_depth_m:
            reason = (
                f"top plane at {top:.3f} m: the inside is only {-bottom:.3f} m below the rim "
                f"(a bin is at least {params.min_bin_depth_m} m deep)"
            )
            continue
        rim = np.zeros_like(edges)
        rim[edge_rc[plane.inliers, 0], edge_rc[plane.inliers, 1]] = True
        corners3 = corners2[:, :1] * e1 + corners2[:, 1:] * e2 + top * n
        vol_top = inner[:, :1] * e1 + inner[:, 1:] * e2 + top * n
        vol_bottom = vol_top + bottom * n
        return BinSegmentation(
            True, "", n, e1, e2, top, corners3, np.vstack([vol_top, vol_bottom]), corners2,
            crop, edges, rim,
        )
    scene = segment_scene(grid, up, params, rng=rng)
    return BinSegmentation(
        False, f"no bin: {reason}", scene.normal, scene.e1, scene.e2, scene.top_offset,
        np.zeros((0, 3)), scene.volume_corners, scene.border_2d, scene.crop, edges,
        np.zeros_like(edges),
    )


def segment_scene(
    grid: FloatArray,
    up: FloatArray,
    params: BinParams | None = None,
    rng: np.random.Generator | None = None,
) -> BinSegmentation:
    """The bin-less scene (cloth on a table or floor): the ground is the RANSAC plane with the
    most points among those parallel to the ground (``up`` itself if none); the crop is every
    point not below it; the border is the convex hull of the crop's ground projection."""
    params = params or BinParams()
    rng = rng or np.random.default_rng(params.seed)
    valid = valid_mask(grid)
    pts = grid[valid]
    plane = ransac_parallel_plane(
        pts, up, distance_m=params.plane_distance_m,
        max_angle_deg=params.parallel_tolerance_deg, rng=rng,
        hypotheses=params.ransac_hypotheses,
    )
    if plane is not None and plane.inliers.size >= params.min_plane_inliers:
        n, ground = plane.normal, plane.offset
    else:
        n = up
        ground = float(np.percentile(pts @ up, 1.0)) if pts.shape[0] else 0.0
    e1, e2 = plane_basis(n)
    h = np.full(valid.shape, np.nan)
    h[valid] = pts @ n - ground
    with np.errstate(invalid="ignore"):
        crop = valid & (h >= -2.0 * params.plane_distance_m)
    q = grid[crop]
    xy = np.stack([q @ e1, q @ e2], axis=1)
    border = np.zeros((0, 2))
    if xy.shape[0] >= 3:
        try:
            hull = ConvexHull(xy)
            border = xy[hull.vertices]  # counter-clockwise in 2-D
        except QhullError:
            border = np.zeros((0, 2))
    return BinSegmentation(
        False, "no bin segmentation", n, e1, e2, ground, np.zeros((0, 3)), np.zeros((0, 3)),
        border, crop, np.zeros_like(crop), np.zeros_like(crop),
    )

"""Rigid collision geometry for the cloth: shapes given once, poses X_WS given every step.

Shapes mirror Drake's `pydrake.geometry` shapes (Box takes full sizes, Cylinder and Capsule
have their axis along z with a full length, HalfSpace is z <= 0 of its frame), so a wrapper
can build them from a scene graph's proximity geometries. `Colliders` packs them into arrays
for the compiled kernels. Each shape carries Coulomb friction coefficients; a cloth–shape
contact uses Drake's combination rule μ = 2 μ₁ μ₂ / (μ₁ + μ₂).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.spatial import ConvexHull

from systems.cloth import sdf
from systems.cloth.validation import check_array, check_nonnegative, check_pose, check_positive


@dataclass(frozen=True)
class HalfSpace:
    """The half-space z <= 0 of its frame."""

    name: str = "halfspace"
    mu_static: float = 0.6
    mu_kinetic: float = 0.5


@dataclass(frozen=True)
class Box:
    """Box of full sizes (x, y, z) in m, centred at its frame."""

    size_m: tuple[float, float, float]
    name: str = "box"
    mu_static: float = 0.6
    mu_kinetic: float = 0.5


@dataclass(frozen=True)
class Sphere:
    radius_m: float
    name: str = "sphere"
    mu_static: float = 0.6
    mu_kinetic: float = 0.5


@dataclass(frozen=True)
class Cylinder:
    """Cylinder of radius r and full length along z.

    ``inside=True`` makes it a hollow drum (`systems.cloth.sdf`): interior radius r, length,
    wall ``wall_m`` thick, closed at −z, open at +z; cloth inside is kept inside.
    """

    radius_m: float
    length_m: float
    inside: bool = False
    wall_m: float = 0.02
    name: str = "cylinder"
    mu_static: float = 0.6
    mu_kinetic: float = 0.5


@dataclass(frozen=True)
class Capsule:
    radius_m: float
    length_m: float
    name: str = "capsule"
    mu_static: float = 0.6
    mu_kinetic: float = 0.5


@dataclass(frozen=True)
class Convex:
    """Convex hull of (K, 3) vertices (m) given in the shape frame."""

    vertices_m: np.ndarray
    name: str = "convex"
    mu_static: float = 0.6
    mu_kinetic: float = 0.5


Shape = HalfSpace | Box | Sphere | Cylinder | Capsule | Convex


@dataclass(frozen=True)
class Colliders:
    """Arrays of S shapes: ``kind`` (S,), ``params`` (S, 4), ``planes`` (S, P, 4) for convex
    shapes (n, o with n·p <= o), ``n_planes`` (S,), ``mu_static``/``mu_kinetic`` (S,),
    ``bound_radius`` (S,) m (to bound how far a rotating shape sweeps), ``names``."""

    kind: np.ndarray
    params: np.ndarray
    planes: np.ndarray
    n_planes: np.ndarray
    mu_static: np.ndarray
    mu_kinetic: np.ndarray
    bound_radius: np.ndarray
    names: tuple[str, ...]

    @property
    def n_shapes(self) -> int:
        return len(self.kind)

    @staticmethod
    def empty() -> Colliders:
        return Colliders.from_shapes([])

    @staticmethod
    def from_shapes(shapes: Sequence[Shape]) -> Colliders:
        """Pack shapes; raises ``ValueError`` naming a shape with a bad size or friction."""
        kinds, params, plane_sets, bounds = [], [], [], []
        for s in shapes:
            check_nonnegative(f"{s.name}.mu_static", s.mu_static)
            check_nonnegative(f"{s.name}.mu_kinetic", s.mu_kinetic)
            p = np.zeros(4)
            planes = np.zeros((0, 4))
            if isinstance(s, HalfSpace):
                kinds.append(sdf.HALFSPACE)
                bounds.append(1e3)
            elif isinstance(s, Box):
                for k, v in enumerate(s.size_m):
                    check_positive(f"{s.name}.size_m[{k}]", v)
                p[:3] = 0.5 * np.asarray(s.size_m, dtype=float)
                kinds.append(sdf.BOX)
                bounds.append(float(np.linalg.norm(p[:3])))
            elif isinstance(s, Sphere):
                p[0] = check_positive(f"{s.name}.radius_m", s.radius_m)
                kinds.append(sdf.SPHERE)
                bounds.append(p[0])
            elif isinstance(s, Cylinder):
                p[0] = check_positive(f"{s.name}.radius_m", s.radius_m)
                p[1] = 0.5 * check_positive(f"{s.name}.length_m", s.length_m)
                p[2] = check_positive(f"{s.name}.wall_m", s.wall_m)
                p[3] = 1.0 if s.inside else 0.0
                kinds.append(sdf.CYLINDER)
                bounds.append(float(np.hypot(p[0] + p[2], p[1] + p[2])))
            elif isinstance(s, Capsule):
                p[0] = check_positive(f"{s.name}.radius_m", s.radius_m)
                p[1] = 0.5 * check_positive(f"{s.name}.length_m", s.length_m)
                kinds.append(sdf.CAPSULE)
                bounds.append(p[0] + p[1])
            elif isinstance(s, Convex):
                v = check_array(f"{s.name}.vertices_m", s.vertices_m, (None, 3))
                hull = ConvexHull(v)
                eq = np.unique(np.round(hull.equations, 12), axis=0)
                planes = np.column_stack([eq[:, :3], -eq[:, 3]])
                kinds.append(sdf.CONVEX)
                bounds.append(float(np.linalg.norm(v, axis=1).max()))
            else:
                raise ValueError(f"unknown collision shape {s!r}")
            params.append(p)
            plane_sets.append(planes)
        n_p = max([len(q) for q in plane_sets], default=0)
        packed = np.zeros((len(plane_sets), max(n_p, 1), 4))
        for k, q in enumerate(plane_sets):
            packed[k, : len(q)] = q
        return Colliders(
            kind=np.asarray(kinds, dtype=np.int64),
            params=np.asarray(params, dtype=np.float64).reshape(-1, 4),
            planes=packed,
            n_planes=np.asarray([len(q) for q in plane_sets], dtype=np.int64),
            mu_static=np.asarray([s.mu_static for s in shapes], dtype=np.float64),
            mu_kinetic=np.asarray([s.mu_kinetic for s in shapes], dtype=np.float64),
            bound_radius=np.asarray(bounds, dtype=np.float64),
            names=tuple(s.name for s in shapes),
        )


def colliders_subset(colliders: Colliders, keep: np.ndarray) -> Colliders:
    """The colliders where the (S,) bool mask ``keep`` is true."""
    idx = np.flatnonzero(keep)
    return Colliders(
        kind=colliders.kind[idx], params=colliders.params[idx], planes=colliders.planes[idx],
        n_planes=colliders.n_planes[idx], mu_static=colliders.mu_static[idx],
        mu_kinetic=colliders.mu_kinetic[idx], bound_radius=colliders.bound_radius[idx],
        names=tuple(colliders.names[i] for i in idx))


def near_box(colliders: Colliders, X_WS: np.ndarray, lo: np.ndarray, hi: np.ndarray
             ) -> np.ndarray:
    """(S,) mask of the colliders whose bounding spheres reach the world box [lo, hi]."""
    centre = X_WS[:, :3, 3]
    gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo - centre, centre - hi)), axis=1)
    return gap <= colliders.bound_radius


def check_poses(colliders: Colliders, X_WS: np.ndarray | None) -> np.ndarray:
    """X_WS as an (S, 4, 4) array of rigid transforms, one per shape."""
    if X_WS is None:
        X_WS = np.zeros((0, 4, 4))
    X = np.asarray(X_WS, dtype=np.float64)
    if X.shape != (colliders.n_shapes, 4, 4):
        raise ValueError(f"X_WS must be ({colliders.n_shapes}, 4, 4), got {X.shape}")
    bad = rigid_transform_errors(X)
    if len(bad):
        k = int(bad[0])
        check_pose(f"X_WS[{k}] ({colliders.names[k]})", X[k])
        raise ValueError(f"X_WS[{k}] ({colliders.names[k]}) is not a rigid transform")
    return X


def rigid_transform_errors(X: np.ndarray) -> np.ndarray:
    """Indices of the (K, 4, 4) poses that are not finite rigid transforms."""
    R = X[:, :3, :3]
    ortho = np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max(axis=(1, 2)) if len(X) \
        else np.zeros(0)
    ok = np.isfinite(X).all(axis=(1, 2)) & (ortho < 1e-6) & (np.linalg.det(R) > 0) \
        if len(X) else np.zeros(0, dtype=bool)
    return np.nonzero(~ok)[0]


@njit(cache=True)
def _signed_distance(points, kind, params, planes, n_planes, R, t):
    n, s = len(points), len(kind)
    out = np.full(n, 1e300)
    for i in range(n):
        for k in range(s):
            dx = points[i, 0] - t[k, 0]
            dy = points[i, 1] - t[k, 1]
            dz = points[i, 2] - t[k, 2]
            lx = R[k, 0, 0] * dx + R[k, 1, 0] * dy + R[k, 2, 0] * dz
            ly = R[k, 0, 1] * dx + R[k, 1, 1] * dy + R[k, 2, 1] * dz
            lz = R[k, 0, 2] * dx + R[k, 1, 2] * dy + R[k, 2, 2] * dz
            d = sdf.shape_sdf(kind[k], params[k], planes[k], n_planes[k], lx, ly, lz)[0]
            out[i] = min(out[i], d)
    return out


def signed_distance(colliders: Colliders, X_WS: np.ndarray, points_W: np.ndarray) -> np.ndarray:
    """(P,) m, the smallest signed distance of each world point to any shape (< 0 inside)."""
    X = check_poses(colliders, X_WS)
    pts = np.ascontiguousarray(points_W, dtype=np.float64).reshape(-1, 3)
    return _signed_distance(pts, colliders.kind, colliders.params, colliders.planes,
                            colliders.n_planes, np.ascontiguousarray(X[:, :3, :3]),
                            np.ascontiguousarray(X[:, :3, 3]))

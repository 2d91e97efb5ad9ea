"""The particle mesh of a garment: rest positions, triangles, flat pattern coordinates, labels.

A `ClothMesh` is topology plus labels; it carries no material. Every particle has a
garment id (which garment of a scene it belongs to) and a part label (`Part`), so that
benchmarks can score e.g. collar detection against the particles labelled `COLLAR`.

Most garments are one ply lying flat. A piece sewn onto the panel and folded down over it
(a polo's collar) is a second *ply*: its particles lie on the panel in the rest shape, one
cloth thickness above it, and share the seam's particles with the panel.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property

import numpy as np

from systems.cloth.validation import check_int_at_least, check_positive


class Part(IntEnum):
    """Per-particle part label."""

    BODY = 0
    EDGE = 1  # free boundary that is not a hem (towel edge, cut edge of a flat piece)
    HEM = 2  # bottom hem of a shirt, skirt, trouser leg
    COLLAR = 3
    SLEEVE = 4
    WAISTBAND = 5
    LEG = 6


PART_NAMES: dict[int, str] = {p.value: p.name.lower() for p in Part}

_PLY_APART_M = 1.0e3
"""How far apart `ClothMesh.neighbour_layout` moves successive plies: beyond any garment."""


@dataclass(frozen=True)
class ClothMesh:
    """A triangle mesh of particles.

    Attributes:
        rest_positions: (N, 3) m, the rest layout: x/y = ``uv``; z = 0 on the panel (ply 0)
            and above it for a ply folded over it (a collar lies one thickness up).
        triangles: (T, 3) int, counter-clockwise in ``uv`` on ply 0; a ply folded over the
            panel is turned over, so its triangles are clockwise in ``uv`` (which keeps the
            surface consistently oriented across the fold of the seam).
        uv: (N, 2) m, the flat pattern coordinates (warp along u, weft along v); a folded-over
            ply has the x/y where it lies, so ``uv`` is also the garment's flat layout.
        garment_id: (N,) int, index of the garment each particle belongs to.
        part: (N,) int, a `Part` code per particle.
        ply: (N,) int, 0 for the panel, 1 for a piece sewn on and lying over it (default 0).
    """

    rest_positions: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    garment_id: np.ndarray
    part: np.ndarray
    ply: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.rest_positions)
        if self.rest_positions.shape != (n, 3) or n < 3:
            raise ValueError(f"rest_positions must be (N>=3, 3), got {self.rest_positions.shape}")
        if self.triangles.ndim != 2 or self.triangles.shape[1] != 3 or len(self.triangles) == 0:
            raise ValueError(f"triangles must be (T>=1, 3), got {self.triangles.shape}")
        if self.triangles.min() < 0 or self.triangles.max() >= n:
            raise ValueError("triangles index particles out of range")
        if self.ply is None:
            object.__setattr__(self, "ply", np.zeros(n, dtype=np.int64))
        for name in ("uv", "garment_id", "part", "ply"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} must have one row per particle ({n})")
        if self.ply.min() < 0:
            raise ValueError("ply must be >= 0")
        for arr in (self.rest_positions, self.triangles, self.uv, self.garment_id, self.part,
                    self.ply):
            arr.flags.writeable = False

    @property
    def n_particles(self) -> int:
        return len(self.rest_positions)

    def triangle_areas(self) -> np.ndarray:
        """(T,) m², rest area of each triangle."""
        p = self.rest_positions[self.triangles]
        return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)

    def particle_areas(self) -> np.ndarray:
        """(N,) m², one third of the rest area of the triangles around each particle."""
        areas = np.zeros(self.n_particles)
        np.add.at(areas, self.triangles.ravel(), np.repeat(self.triangle_areas() / 3.0, 3))
        return areas

    def edges(self) -> np.ndarray:
        """(E, 2) int, unique undirected edges with the smaller index first."""
        t = self.triangles
        e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        return np.unique(np.sort(e, axis=1), axis=0)

    def boundary_mask(self) -> np.ndarray:
        """(N,) bool, particles on an edge used by exactly one triangle."""
        t = self.triangles
        e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
        uniq, counts = np.unique(e, axis=0, return_counts=True)
        mask = np.zeros(self.n_particles, dtype=bool)
        mask[uniq[counts == 1].ravel()] = True
        return mask

    @cached_property
    def neighbour_layout(self) -> np.ndarray:
        """(N, 3) m, the rest positions with the plies moved far apart along z.

        Self-collision takes particles of a garment that lie close in this layout for mesh
        neighbours, held by the stretch and bending constraints and so left out of contact
        (`systems.cloth.self_collision`). A collar lies on its panel in the rest shape but is
        no neighbour of the cloth under it: apart here, the two plies keep their distance.
        Flat garments' layout is their rest shape.
        """
        out = np.array(self.rest_positions)
        out[:, 2] += _PLY_APART_M * self.ply
        out.flags.writeable = False
        return out

    def mean_edge_length(self) -> float:
        e = self.edges()
        p = self.rest_positions
        return float(np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1).mean())


def mesh_from_uv(uv: np.ndarray, triangles: np.ndarray,
                 part: np.ndarray | None = None) -> ClothMesh:
    """A one-garment mesh lying flat at z = 0 from pattern coordinates and triangles."""
    uv = np.asarray(uv, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    n = len(uv)
    rest = np.column_stack([uv, np.zeros(n)])
    labels = np.zeros(n, dtype=np.int64) if part is None else np.asarray(part, dtype=np.int64)
    return ClothMesh(rest, tri, uv.copy(), np.zeros(n, dtype=np.int64), labels)


def grid_mesh(width_m: float, height_m: float, nx: int, ny: int) -> ClothMesh:
    """A rectangle of ``nx`` × ``ny`` particles centred at the origin, u along width.

    Quads are split along alternating diagonals (a criss-cross pattern), which keeps the
    in-plane response close to isotropic. Boundary particles are labelled `Part.EDGE`.
    """
    check_positive("width_m", width_m)
    check_positive("height_m", height_m)
    check_int_at_least("nx", nx, 2)
    check_int_at_least("ny", ny, 2)
    u, v = np.meshgrid(np.linspace(-width_m / 2, width_m / 2, nx),
                       np.linspace(-height_m / 2, height_m / 2, ny), indexing="xy")
    uv = np.column_stack([u.ravel(), v.ravel()])
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="xy")
    i, j = i.ravel(), j.ravel()
    a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
    flip = (i + j) % 2 == 1
    t1 = np.where(flip[:, None], np.column_stack([a, b, d]), np.column_stack([a, b, c]))
    t2 = np.where(flip[:, None], np.column_stack([b, c, d]), np.column_stack([a, c, d]))
    tri = np.concatenate([t1, t2])
    mesh = mesh_from_uv(uv, tri)
    part = np.where(mesh.boundary_mask(), int(Part.EDGE), int(Part.BODY))
    return mesh_from_uv(uv, tri, part)


def concatenate_meshes(meshes: list[ClothMesh]) -> ClothMesh:
    """One mesh of several garments; garment ``k`` of the list gets ``garment_id == k``."""
    if not meshes:
        raise ValueError("concatenate_meshes needs at least one mesh")
    offsets = np.cumsum([0] + [m.n_particles for m in meshes[:-1]])
    return ClothMesh(
        rest_positions=np.concatenate([m.rest_positions for m in meshes]),
        triangles=np.concatenate([m.triangles + o for m, o in zip(meshes, offsets, strict=True)]),
        uv=np.concatenate([m.uv for m in meshes]),
        garment_id=np.concatenate([np.full(m.n_particles, k) for k, m in enumerate(meshes)]),
        part=np.concatenate([m.part for m in meshes]),
        ply=np.concatenate([m.ply for m in meshes]),
    )

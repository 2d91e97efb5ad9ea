"""The garment library: real sizes, fabrics, colours, and labelled particle meshes.

``size_m`` means, by ``kind``:

* ``towel`` / ``rectangle``: (width, height);
* ``triangle``: (base, equal side) of an isosceles triangle;
* ``circle``: (diameter,);
* ``t_shirt`` / ``polo``: (flat chest width pit to pit, body length);
* ``trousers``: (flat waist width, outseam length);
* ``skirt``: (flat hem width, length).

Garments are single-layer front panels (see `systems.cloth.outlines`). A polo's collar is
a separate band of particles (ply 1, labelled `Part.COLLAR`) sewn to the panel along the
neckline (the seam particles are shared) and folded down over it: in the rest shape it lies
one cloth thickness above the panel, its free outer edge about 6 cm out from the neckline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.cloth import fabrics as fab
from systems.cloth.mesh import ClothMesh, Part, grid_mesh, mesh_from_uv
from systems.cloth.outlines import (
    circle_outline,
    isosceles_triangle_outline,
    shirt_outline,
    skirt_outline,
    trousers_outline,
)
from systems.cloth.polygon import distance_to_polyline
from systems.cloth.triangulate import polygon_mesh
from systems.cloth.validation import check_positive

KINDS = ("towel", "rectangle", "triangle", "circle", "t_shirt", "polo", "trousers", "skirt")
_N_SIZES = {"towel": 2, "rectangle": 2, "triangle": 2, "circle": 1, "t_shirt": 2, "polo": 2,
            "trousers": 2, "skirt": 2}


@dataclass(frozen=True)
class GarmentSpec:
    """One garment: shape, real size, fabric, colour and mesh resolution.

    Attributes:
        name: label (e.g. ``"towel"``) used in messages and ground truth.
        kind: one of `KINDS`.
        size_m: sizes in m, meaning by kind (module docstring).
        fabric: material.
        rgba: colour, four floats in [0, 1].
        spacing_m: particle spacing (m).
        layers: fabric layers the flat panel stands for (2 for a shirt's front and back):
            areal mass, thickness and stiffnesses are multiplied by it, compliances divided.
    """

    name: str
    kind: str
    size_m: tuple[float, ...]
    fabric: fab.Fabric
    rgba: tuple[float, float, float, float]
    spacing_m: float
    layers: int = 1

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"{self.name}: kind must be one of {KINDS}, got {self.kind!r}")
        if len(self.size_m) != _N_SIZES[self.kind]:
            raise ValueError(f"{self.name}: a {self.kind} needs {_N_SIZES[self.kind]} sizes, "
                             f"got size_m={self.size_m}")
        for k, s in enumerate(self.size_m):
            check_positive(f"{self.name}.size_m[{k}]", s)
        check_positive(f"{self.name}.spacing_m", self.spacing_m)
        if self.spacing_m > 0.5 * min(self.size_m):
            raise ValueError(f"{self.name}: spacing_m={self.spacing_m} is too coarse for "
                             f"size_m={self.size_m}")
        if self.layers not in (1, 2):
            raise ValueError(f"{self.name}: layers must be 1 or 2, got {self.layers!r}")
        if len(self.rgba) != 4 or not all(0.0 <= c <= 1.0 for c in self.rgba):
            raise ValueError(f"{self.name}: rgba must be four numbers in [0, 1], got {self.rgba}")


def _label(mesh: ClothMesh, part: np.ndarray) -> ClothMesh:
    return mesh_from_uv(mesh.uv, mesh.triangles, part)


@dataclass(frozen=True)
class _ShirtShape:
    """Where a shirt's neckline and shoulder seam are in its pattern (m, hem on v = 0).

    The neckline is the half ellipse (``neck_half`` cos a, ``top`` − ``neck_depth`` sin a),
    a ∈ [0, π], from the right shoulder seam to the left one; ``shoulder`` is the right
    shoulder seam's outer end (the left one is its mirror)."""

    scale: float
    top: float
    neck_half: float
    neck_depth: float
    shoulder: np.ndarray


def _shirt_shape(spec: GarmentSpec) -> _ShirtShape:
    chest, length = spec.size_m
    s = chest / 0.52
    return _ShirtShape(scale=s, top=length, neck_half=0.09 * s, neck_depth=0.08 * s,
                       shoulder=np.array([0.23 * s, length - 0.03]))


def _shirt_panel(spec: GarmentSpec, shape: _ShirtShape) -> ClothMesh:
    """The flat front panel of a shirt, its sleeves and hem labelled."""
    chest, length = spec.size_m
    s = shape.scale
    outline = shirt_outline(chest_half_m=chest / 2, length_m=length,
                            shoulder_half_m=shape.shoulder[0], armhole_m=0.22 * s,
                            sleeve_m=0.20 * s, neck_half_m=shape.neck_half,
                            neck_depth_m=shape.neck_depth)
    mesh = polygon_mesh(outline, spec.spacing_m)
    uv, part = mesh.uv, mesh.part.copy()
    armpit = np.array([chest / 2, length - 0.22 * s])
    d = shape.shoulder - armpit
    rel = np.column_stack([np.abs(uv[:, 0]), uv[:, 1]]) - armpit
    sleeve = (rel[:, 0] * d[1] - rel[:, 1] * d[0]) > 1e-9
    part[sleeve] = Part.SLEEVE
    part[(uv[:, 1] < 0.5 * spec.spacing_m + 0.02) & ~sleeve] = Part.HEM
    return _label(mesh, part)


def _neckline_angle(uv: np.ndarray, shape: _ShirtShape) -> np.ndarray:
    """(P,) rad, the ellipse parameter a of points on (or near) the neckline."""
    return np.arctan2((shape.top - uv[:, 1]) / shape.neck_depth, uv[:, 0] / shape.neck_half)


def _seam_particles(panel: ClothMesh, shape: _ShirtShape) -> np.ndarray:
    """The panel's boundary particles on the neckline, from the right shoulder to the left."""
    a = np.linspace(0.0, np.pi, 9)  # the outline's own neckline polygon
    neck = np.column_stack([shape.neck_half * np.cos(a), shape.top - shape.neck_depth * np.sin(a)])
    idx = np.nonzero(panel.boundary_mask())[0]
    idx = idx[distance_to_polyline(panel.uv[idx], neck) < 1e-9]
    return idx[np.argsort(_neckline_angle(panel.uv[idx], shape))]


def _collar_directions(seam_uv: np.ndarray, shape: _ShirtShape) -> np.ndarray:
    """(M, 2) unit directions in which the collar lies from each seam particle: the
    neckline's outward normal, turned along the shoulder seam at the two ends so that the
    collar's ends lie on the panel."""
    a = _neckline_angle(seam_uv, shape)
    n = np.column_stack([np.cos(a) / shape.neck_half, -np.sin(a) / shape.neck_depth])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for end, sign in ((0, 1.0), (-1, -1.0)):
        along = shape.shoulder * np.array([sign, 1.0]) - seam_uv[end]
        n[end] = along / np.linalg.norm(along)
    return n


def _band_triangles(n_along: int, n_rows: int) -> np.ndarray:
    """(T, 3) triangles of a band of ``n_rows`` + 1 rows of ``n_along`` points, indexed
    row-major (row k, point i → k · n_along + i), diagonals alternating."""
    i, k = np.meshgrid(np.arange(n_along - 1), np.arange(n_rows), indexing="xy")
    i, k = i.ravel(), k.ravel()
    a, b = k * n_along + i, k * n_along + i + 1
    c, d = (k + 1) * n_along + i + 1, (k + 1) * n_along + i
    flip = (i + k) % 2 == 1
    t1 = np.where(flip[:, None], np.column_stack([a, b, d]), np.column_stack([a, b, c]))
    t2 = np.where(flip[:, None], np.column_stack([b, c, d]), np.column_stack([a, c, d]))
    return np.concatenate([t1, t2])


def _turned_over(xy: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The triangles ordered clockwise in ``xy``: those of a ply folded over the panel."""
    p = xy[triangles]
    cross = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    return np.where((cross > 0)[:, None], triangles[:, [0, 2, 1]], triangles)


def _sew_collar(panel: ClothMesh, shape: _ShirtShape, width_m: float, spacing_m: float,
                height_m: float) -> ClothMesh:
    """The panel with a collar sewn on along its neckline and folded down over it.

    The collar is a band ``width_m`` wide (as a polo's fall) of its own particles, in
    rows about ``spacing_m`` apart across it; its first row is the panel's neckline (the
    seam, shared), the others lie on the panel ``height_m`` (one cloth thickness) above it,
    outward from the neckline, so its free outer edge follows the neck curve. The collar's
    particles are ply 1 and labelled `Part.COLLAR`; the seam particles stay the panel's
    (`Part.BODY` where the seam closed the boundary)."""
    seam = _seam_particles(panel, shape)
    n_rows = max(2, int(np.ceil(width_m / spacing_m)))
    across = _collar_directions(panel.uv[seam], shape)
    offsets = np.linspace(0.0, width_m, n_rows + 1)[1:]
    band_xy = (panel.uv[seam][None] + offsets[:, None, None] * across[None]).reshape(-1, 2)
    n = panel.n_particles
    index = np.concatenate([seam, n + np.arange(len(band_xy))])
    tri = index[_band_triangles(len(seam), n_rows)]
    uv = np.concatenate([panel.uv, band_xy])
    rest = np.column_stack([uv, np.r_[np.zeros(n), np.full(len(band_xy), height_m)]])
    tri = np.concatenate([panel.triangles, _turned_over(uv, tri)])
    part = np.r_[panel.part, np.full(len(band_xy), int(Part.COLLAR))]
    ply = np.r_[np.zeros(n, dtype=np.int64), np.ones(len(band_xy), dtype=np.int64)]
    mesh = ClothMesh(rest, tri, uv, np.zeros(len(uv), dtype=np.int64), part, ply)
    part = np.where((part == Part.EDGE) & ~mesh.boundary_mask(), int(Part.BODY), part)
    return ClothMesh(rest.copy(), tri.copy(), uv.copy(), mesh.garment_id.copy(), part,
                     ply.copy())


def _shirt_mesh(spec: GarmentSpec) -> ClothMesh:
    """A T-shirt's front panel; a polo's with its collar (a band 6 cm wide at size M)."""
    shape = _shirt_shape(spec)
    panel = _shirt_panel(spec, shape)
    if spec.kind != "polo":
        return panel
    return _sew_collar(panel, shape, width_m=0.06 * shape.scale, spacing_m=spec.spacing_m,
                       height_m=spec.fabric.thickness_m * spec.layers)


def _centred(mesh: ClothMesh) -> ClothMesh:
    """The mesh moved in the pattern plane so that its bounding box is centred at 0."""
    centre = 0.5 * (mesh.uv.min(0) + mesh.uv.max(0))
    rest = mesh.rest_positions - np.r_[centre, 0.0]
    return ClothMesh(rest, mesh.triangles.copy(), mesh.uv - centre, mesh.garment_id.copy(),
                     mesh.part.copy(), mesh.ply.copy())


def build_garment_mesh(spec: GarmentSpec) -> ClothMesh:
    """The labelled flat mesh of one garment (garment id 0, pattern centred near the origin)."""
    k, size, h = spec.kind, spec.size_m, spec.spacing_m
    if k in ("towel", "rectangle"):
        nx = max(2, round(size[0] / h) + 1)
        ny = max(2, round(size[1] / h) + 1)
        return grid_mesh(size[0], size[1], nx, ny)
    if k == "triangle":
        return polygon_mesh(isosceles_triangle_outline(size[0], size[1]), h)
    if k == "circle":
        return polygon_mesh(circle_outline(size[0], h), h)
    if k in ("t_shirt", "polo"):
        mesh = _shirt_mesh(spec)
    elif k == "trousers":
        waist, length = size
        mesh = polygon_mesh(trousers_outline(waist_half_m=waist / 2, hip_half_m=0.6 * waist,
                                             length_m=length, rise_m=0.275 * length), h)
        part = mesh.part.copy()
        v = mesh.uv[:, 1]
        part[v < length * (1 - 0.275)] = Part.LEG
        part[v < 0.5 * h + 0.02] = Part.HEM
        part[v > length - 0.04 - 0.5 * h] = Part.WAISTBAND
        mesh = _label(mesh, part)
    else:  # skirt
        hem, length = size
        mesh = polygon_mesh(skirt_outline(waist_half_m=0.32 * hem, hem_half_m=hem / 2,
                                          length_m=length), h)
        part = mesh.part.copy()
        v = mesh.uv[:, 1]
        part[v < 0.5 * h + 0.02] = Part.HEM
        part[v > length - 0.04 - 0.5 * h] = Part.WAISTBAND
        mesh = _label(mesh, part)
    return _centred(mesh)


GARMENTS: dict[str, GarmentSpec] = {g.name: g for g in (
    GarmentSpec("towel", "towel", (0.50, 0.50), fab.TERRY_TOWEL, (0.85, 0.88, 0.95, 1.0),
                0.50 / 31),
    GarmentSpec("hand_towel", "towel", (0.50, 0.90), fab.TERRY_TOWEL, (0.95, 0.80, 0.55, 1.0),
                0.025),
    GarmentSpec("bath_towel", "towel", (0.70, 1.40), fab.TERRY_TOWEL, (0.30, 0.55, 0.80, 1.0),
                0.035),
    GarmentSpec("t_shirt", "t_shirt", (0.52, 0.72), fab.COTTON_JERSEY, (0.80, 0.15, 0.15, 1.0),
                0.025, layers=2),
    GarmentSpec("polo", "polo", (0.54, 0.74), fab.COTTON_PIQUE, (0.10, 0.25, 0.60, 1.0),
                0.025, layers=2),
    # Other polos (the collar detector's "others" subset, Ramisa 2012 §III): other colours
    # and sizes; the neckline and collar scale with the chest width.
    GarmentSpec("polo_red", "polo", (0.50, 0.70), fab.COTTON_PIQUE, (0.75, 0.12, 0.12, 1.0),
                0.025, layers=2),
    GarmentSpec("polo_white", "polo", (0.58, 0.78), fab.COTTON_PIQUE, (0.90, 0.90, 0.88, 1.0),
                0.025, layers=2),
    GarmentSpec("polo_green_small", "polo", (0.46, 0.64), fab.COTTON_PIQUE,
                (0.15, 0.50, 0.25, 1.0), 0.025, layers=2),
    GarmentSpec("polo_yellow_large", "polo", (0.62, 0.80), fab.COTTON_PIQUE,
                (0.90, 0.75, 0.20, 1.0), 0.025, layers=2),
    GarmentSpec("trousers", "trousers", (0.42, 1.02), fab.DENIM, (0.15, 0.22, 0.40, 1.0),
                0.03, layers=2),
    GarmentSpec("skirt", "skirt", (0.56, 0.55), fab.WOOL_RAYON, (0.35, 0.35, 0.35, 1.0),
                0.025, layers=2),
    GarmentSpec("osawa_triangle", "triangle", (0.46, 0.33), fab.COTTON_POPLIN,
                (0.95, 0.95, 0.30, 1.0), 0.015),
    GarmentSpec("osawa_rectangle", "rectangle", (0.23, 0.215), fab.COTTON_POPLIN,
                (0.30, 0.80, 0.35, 1.0), 0.23 / 15),
    GarmentSpec("osawa_circle", "circle", (0.18,), fab.COTTON_POPLIN, (0.90, 0.45, 0.80, 1.0),
                0.012),
)}
"""Named garments. Osawa 2014's flat pieces: triangle 460/330/330 mm, rectangle 230 × 215 mm,
circle Ø 180 mm."""

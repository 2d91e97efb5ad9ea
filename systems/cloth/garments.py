"""The garment library: real sizes, fabrics, colours, and labelled particle meshes.

``size_m`` means, by ``kind``:

* ``towel`` / ``rectangle``: (width, height);
* ``triangle``: (base, equal side) of an isosceles triangle;
* ``circle``: (diameter,);
* ``t_shirt`` / ``polo``: (flat chest width pit to pit, body length);
* ``trousers``: (flat waist width, outseam length);
* ``skirt``: (flat hem width, length).

Garments are single-layer front panels (see `systems.cloth.outlines`); the polo's collar
is the band of particles along the neckline labelled `Part.COLLAR`.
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


def _shirt_mesh(spec: GarmentSpec, collar_m: float) -> ClothMesh:
    chest, length = spec.size_m
    s = chest / 0.52
    outline = shirt_outline(chest_half_m=chest / 2, length_m=length, shoulder_half_m=0.23 * s,
                            armhole_m=0.22 * s, sleeve_m=0.20 * s, neck_half_m=0.09 * s,
                            neck_depth_m=0.08 * s)
    mesh = polygon_mesh(outline, spec.spacing_m)
    uv, part = mesh.uv, mesh.part.copy()
    shoulder = np.array([0.23 * s, length - 0.03])
    armpit = np.array([chest / 2, length - 0.22 * s])
    d = shoulder - armpit
    rel = np.column_stack([np.abs(uv[:, 0]), uv[:, 1]]) - armpit
    sleeve = (rel[:, 0] * d[1] - rel[:, 1] * d[0]) > 1e-9
    part[sleeve] = Part.SLEEVE
    part[(uv[:, 1] < 0.5 * spec.spacing_m + 0.02) & ~sleeve] = Part.HEM
    if collar_m > 0:
        a = np.linspace(0.0, np.pi, 33)
        neck = np.column_stack([0.09 * s * np.cos(a), length - 0.08 * s * np.sin(a)])
        part[distance_to_polyline(uv, neck) < collar_m] = Part.COLLAR
    return _label(mesh, part)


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
        mesh = _shirt_mesh(spec, collar_m=0.05 if k == "polo" else 0.0)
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
    centre = 0.5 * (mesh.uv.min(0) + mesh.uv.max(0))
    return mesh_from_uv(mesh.uv - centre, mesh.triangles, mesh.part)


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

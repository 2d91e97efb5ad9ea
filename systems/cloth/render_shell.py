"""A thin volume shell around each garment, so Drake's renderers can draw the cloth.

Drake renders deformable geometry registered with ``SceneGraph.RegisterDeformableGeometry``
from a tetrahedral ``VolumeMesh`` (loaded from a ``.vtk`` file) whose vertex positions the
geometry's configuration port sets every step. The shell of a garment has two vertices per
particle, x ± (t/2) n (n the area-weighted vertex normal, t the cloth thickness), and three
tetrahedra per triangle (the prism between the two layers), oriented positively at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from systems.cloth.mesh import ClothMesh


@dataclass(frozen=True)
class GarmentShell:
    """The shell of one garment: its particle range and tetrahedra over 2K shell vertices."""

    particles: slice
    triangles: np.ndarray  # (T, 3) indices local to the garment
    tetrahedra: np.ndarray  # (3T, 4) indices into the 2K shell vertices

    @property
    def n_vertices(self) -> int:
        return 2 * (self.particles.stop - self.particles.start)


def vertex_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(N, 3) unit area-weighted vertex normals of a triangle mesh (z up where undefined)."""
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)  # |face| = twice the area: area weighting
    normals = np.zeros_like(positions)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    up = np.array([0.0, 0.0, 1.0])
    return np.where(length > 1e-12, normals / np.maximum(length, 1e-12), up)


def shell_vertices(positions: np.ndarray, triangles: np.ndarray, thickness: np.ndarray
                   ) -> np.ndarray:
    """(2K, 3) shell vertices of one garment: the top layer, then the bottom layer."""
    offset = 0.5 * np.asarray(thickness).reshape(-1, 1) * vertex_normals(positions, triangles)
    return np.vstack([positions + offset, positions - offset])


def build_shell(mesh: ClothMesh, garment: int, thickness: np.ndarray) -> GarmentShell:
    """The shell of garment ``garment`` of ``mesh``, oriented at the rest positions."""
    idx = np.nonzero(mesh.garment_id == garment)[0]
    if len(idx) == 0:
        raise ValueError(f"build_shell: no particles of garment {garment}")
    particles = slice(int(idx[0]), int(idx[-1]) + 1)
    in_garment = np.all(np.isin(mesh.triangles, idx), axis=1)
    triangles = mesh.triangles[in_garment] - particles.start
    k = particles.stop - particles.start
    p0, p1, p2 = triangles.T
    q0, q1, q2 = p0 + k, p1 + k, p2 + k
    tets = np.concatenate([
        np.column_stack([p0, p1, p2, q0]),
        np.column_stack([p1, p2, q0, q1]),
        np.column_stack([p2, q0, q1, q2]),
    ])
    rest = shell_vertices(mesh.rest_positions[particles], triangles, thickness[particles])
    a, b, c, d = (rest[tets[:, j]] for j in range(4))
    negative = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) < 0
    tets[negative] = tets[negative][:, [1, 0, 2, 3]]
    return GarmentShell(particles, triangles, tets)


def write_vtk(path: Path, vertices: np.ndarray, tetrahedra: np.ndarray) -> Path:
    """Writes a legacy-ASCII VTK unstructured grid of tetrahedra (what Drake's
    ``MakeVolumeMeshFromVtk`` reads)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as f:
        f.write("# vtk DataFile Version 2.0\ncloth shell\nASCII\nDATASET UNSTRUCTURED_GRID\n")
        f.write(f"POINTS {len(vertices)} double\n")
        np.savetxt(f, vertices, fmt="%.9g")
        f.write(f"CELLS {len(tetrahedra)} {5 * len(tetrahedra)}\n")
        np.savetxt(f, np.column_stack([np.full(len(tetrahedra), 4), tetrahedra]), fmt="%d")
        f.write(f"CELL_TYPES {len(tetrahedra)}\n")
        np.savetxt(f, np.full(len(tetrahedra), 10), fmt="%d")
    return path

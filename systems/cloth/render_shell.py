"""A thin volume shell around each garment, so Drake's renderers can draw the cloth.

Drake renders deformable geometry registered with ``SceneGraph.RegisterDeformableGeometry``
from a tetrahedral ``VolumeMesh`` (loaded from a ``.vtk`` file) whose vertex positions the
geometry's configuration port sets every step. The shell of a garment has two vertices per
particle, x ± (t/2) s n (n the area-weighted vertex normal, t the cloth thickness, s the
crease factor below), and three tetrahedra per triangle (the prism between the two layers),
oriented positively at rest.

**Creases.** Where the cloth folds sharply over itself (a polo's collar turned down over the
panel along the seam it shares with it, or a crumpled garment's tight fold) the faces about
a vertex point in nearly opposite directions, their normals cancel, and n is whatever the
remainder happens to be. The prism over a face stays right side out at a vertex only while
the offset has a non-negative component along that face's normal f̂; where n points away
from some face's, the prism turns inside out and renders as a dark notch. The shell
therefore thins to nothing there: s = clip(min_f (n · f̂) / c, 0, 1) over the vertex's
faces, c = ``CREASE_FULL_COS``: the full thickness while every face's normal is within 60°
of the vertex normal (a bend of up to 120° between two equal faces), none on a fold.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from systems.cloth.mesh import ClothMesh

CREASE_FULL_COS = 0.5  # cos 60°: the worst face normal's angle to n for the full thickness



@dataclass(frozen=True)
class GarmentShell:
    """The shell of one garment: its particle range and tetrahedra over 2K shell vertices."""

    particles: slice
    triangles: np.ndarray  # (T, 3) indices local to the garment
    tetrahedra: np.ndarray  # (≤ 3T, 4) indices into the 2K shell vertices

    @property
    def n_vertices(self) -> int:
        return 2 * (self.particles.stop - self.particles.start)


def _face_vectors(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(T, 3) face area vectors: twice the area, along the normal of the winding."""
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def vertex_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(N, 3) unit area-weighted vertex normals of a triangle mesh (z up where undefined)."""
    face = _face_vectors(positions, triangles)
    sums = np.zeros_like(positions)
    for k in range(3):
        np.add.at(sums, triangles[:, k], face)
    length = np.linalg.norm(sums, axis=1, keepdims=True)
    up = np.array([0.0, 0.0, 1.0])
    return np.where(length > 1e-12, sums / np.maximum(length, 1e-12), up)


def crease_factors(positions: np.ndarray, triangles: np.ndarray,
                   normals: np.ndarray | None = None) -> np.ndarray:
    """(N,) the shell's thickness factor s per vertex (module docstring): 1 on smooth cloth
    and for a vertex of no face, 0 where some face's normal is 90° or more from ``normals``
    (default: :func:`vertex_normals`)."""
    n = vertex_normals(positions, triangles) if normals is None else normals
    face = _face_vectors(positions, triangles)
    area = np.linalg.norm(face, axis=1, keepdims=True)
    unit = np.divide(face, area, out=np.zeros_like(face), where=area > 1e-24)
    worst = np.ones(len(positions))
    for k in range(3):
        v = triangles[:, k]
        np.minimum.at(worst, v, np.einsum("td,td->t", n[v], unit))
    return np.clip(worst / CREASE_FULL_COS, 0.0, 1.0)


def shell_vertices(positions: np.ndarray, triangles: np.ndarray, thickness: np.ndarray
                   ) -> np.ndarray:
    """(2K, 3) shell vertices of one garment: the top layer x + (t/2) s n, then the bottom
    layer x − (t/2) s n."""
    n = vertex_normals(positions, triangles)
    half = 0.5 * np.asarray(thickness, dtype=float) * crease_factors(positions, triangles, n)
    offset = half.reshape(-1, 1) * n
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
    volume6 = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)
    tets[volume6 < 0] = tets[volume6 < 0][:, [1, 0, 2, 3]]
    # a prism pinched at a rest crease keeps only its tetrahedra of volume (Drake refuses
    # flat ones); their faces still cover the prism's top and bottom there
    scale = np.max(np.abs(thickness[particles])) * max(np.ptp(rest, axis=0).max(), 1e-9) ** 2
    solid = np.abs(volume6) > 1e-9 * scale
    return GarmentShell(particles, triangles, tets[solid])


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

"""A cloth model: the mesh of one or more garments with per-particle material and constraints.

The model is fixed for a simulation (topology, masses, compliances, labels). Whatever can
change over time — positions, velocities, and the rest lengths and rest angles that ironing
resets — lives in `systems.cloth.state.ClothState`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from systems.cloth.constraints import (
    BendingConstraints,
    DistanceConstraints,
    build_bending_constraints,
    build_distance_constraints,
)
from systems.cloth.garments import GarmentSpec, build_garment_mesh
from systems.cloth.mesh import ClothMesh, concatenate_meshes


@dataclass(frozen=True)
class ClothModel:
    """Particles and constraints of the garments of a scene.

    Attributes:
        mesh: all garments' particles; ``mesh.garment_id`` indexes ``garments``.
        garments: the spec of each garment.
        mass: (N,) kg, ρ_A × (particle area) × layers.
        thickness: (N,) m, cloth thickness t (particles stay t/2 from rigid surfaces).
        friction_static, friction_kinetic: (N,) cloth-side Coulomb coefficients.
        distance: stretch and shear constraints.
        bending: dihedral bending constraints.
    """

    mesh: ClothMesh
    garments: tuple[GarmentSpec, ...]
    mass: np.ndarray
    thickness: np.ndarray
    friction_static: np.ndarray
    friction_kinetic: np.ndarray
    distance: DistanceConstraints
    bending: BendingConstraints

    @cached_property
    def spacing_m(self) -> float:
        """Particle spacing: the largest of the garments' median stretch-edge rest lengths."""
        d = self.distance
        gid = self.mesh.garment_id[d.i]
        return float(max(np.median(d.rest_length[gid == g]) for g in range(len(self.garments))))

    @property
    def n_particles(self) -> int:
        return self.mesh.n_particles

    @property
    def garment_names(self) -> tuple[str, ...]:
        return tuple(g.name for g in self.garments)

    def garment_mass_kg(self, garment: int) -> float:
        return float(self.mass[self.mesh.garment_id == garment].sum())

    def garment_slice(self, garment: int) -> slice:
        """Particles of one garment are contiguous; their index range."""
        idx = np.nonzero(self.mesh.garment_id == garment)[0]
        return slice(int(idx[0]), int(idx[-1]) + 1)


def build_model(garments: Sequence[GarmentSpec], meshes: Sequence[ClothMesh] | None = None
                ) -> ClothModel:
    """Model of the listed garments (meshes built from the specs unless given)."""
    if not garments:
        raise ValueError("build_model needs at least one garment")
    if meshes is None:
        meshes = [build_garment_mesh(g) for g in garments]
    if len(meshes) != len(garments):
        raise ValueError("one mesh per garment")
    mesh = concatenate_meshes(list(meshes))
    gid = mesh.garment_id

    def per_particle(fn) -> np.ndarray:
        return np.array([fn(g) for g in garments], dtype=np.float64)[gid]

    layers = per_particle(lambda g: g.layers)
    mass = per_particle(lambda g: g.fabric.mass_per_area_kg_m2) * layers * mesh.particle_areas()
    if np.any(mass <= 0):
        raise ValueError("a particle has no mass (is it used by any triangle?)")
    distance = build_distance_constraints(
        mesh.rest_positions, mesh.uv, mesh.triangles,
        per_particle(lambda g: g.fabric.stretch_compliance_m_per_N) / layers,
        per_particle(lambda g: g.fabric.shear_compliance_m_per_N) / layers)
    bending = build_bending_constraints(
        mesh.rest_positions, mesh.triangles,
        per_particle(lambda g: g.fabric.bending_compliance_per_Nm) / layers)
    return ClothModel(
        mesh=mesh, garments=tuple(garments), mass=mass,
        thickness=per_particle(lambda g: g.fabric.thickness_m) * layers,
        friction_static=per_particle(lambda g: g.fabric.friction_static),
        friction_kinetic=per_particle(lambda g: g.fabric.friction_kinetic),
        distance=distance, bending=bending)

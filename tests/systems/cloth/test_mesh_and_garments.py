"""Meshes and the garment library: real sizes, areas, masses, labels."""

import numpy as np
import pytest

from systems.cloth.garments import GARMENTS, build_garment_mesh
from systems.cloth.mesh import Part, concatenate_meshes, grid_mesh
from systems.cloth.model import build_model
from systems.cloth.polygon import distance_to_outline


def test_grid_mesh_counts_and_area():
    mesh = grid_mesh(0.5, 0.4, 11, 9)
    assert mesh.n_particles == 99
    assert len(mesh.triangles) == 2 * 10 * 8
    assert mesh.triangle_areas().sum() == pytest.approx(0.2)
    assert mesh.particle_areas().sum() == pytest.approx(0.2)
    assert np.count_nonzero(mesh.part == Part.EDGE) == 2 * 11 + 2 * 7


def test_osawa_triangle_has_its_side_lengths():
    mesh = build_garment_mesh(GARMENTS["osawa_triangle"])
    uv = mesh.uv
    corners = uv[[np.argmin(uv[:, 0] + uv[:, 1]), np.argmax(uv[:, 0] - uv[:, 1]),
                  np.argmax(uv[:, 1])]]
    sides = sorted(np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1))
    assert sides == pytest.approx([0.33, 0.33, 0.46], abs=1e-9)


def test_osawa_rectangle_and_circle_sizes():
    rect = build_garment_mesh(GARMENTS["osawa_rectangle"])
    assert np.ptp(rect.uv, axis=0) == pytest.approx([0.23, 0.215])
    circle = build_garment_mesh(GARMENTS["osawa_circle"])
    boundary = circle.uv[circle.boundary_mask()]
    assert np.linalg.norm(boundary, axis=1) == pytest.approx(0.09, abs=1e-9)
    assert circle.triangle_areas().sum() == pytest.approx(np.pi * 0.09**2, rel=0.01)


@pytest.mark.parametrize("name", sorted(GARMENTS))
def test_every_garment_builds_a_sound_mesh(name):
    spec = GARMENTS[name]
    mesh = build_garment_mesh(spec)
    p = mesh.rest_positions[mesh.triangles]
    edges = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
    quality = edges.min(axis=1) / edges.max(axis=1)
    assert quality.min() > 0.3, "no sliver triangles"
    a, b = p[:, 1, :2] - p[:, 0, :2], p[:, 2, :2] - p[:, 0, :2]
    signed = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    folded_over = mesh.ply[mesh.triangles].max(axis=1) > 0
    assert np.all(signed[~folded_over] > 0), "the panel's triangles counter-clockwise"
    assert np.all(signed[folded_over] < 0), "a ply folded over the panel is turned over"
    assert 100 < mesh.n_particles < 2000


def test_garment_masses_are_real():
    masses = {n: build_model([g]).garment_mass_kg(0) for n, g in GARMENTS.items()}
    assert masses["towel"] == pytest.approx(0.125)  # 0.25 m² of 500 g/m² terry
    assert 0.12 < masses["t_shirt"] < 0.20  # a size-M jersey tee weighs ~150 g
    assert 0.35 < masses["trousers"] < 0.50  # jeans ~0.4-0.6 kg
    assert 0.4 < masses["bath_towel"] < 0.6


def test_labels_sleeves_hem_collar():
    tee = build_garment_mesh(GARMENTS["t_shirt"])
    polo = build_garment_mesh(GARMENTS["polo"])
    assert not np.any(tee.part == Part.COLLAR)
    collar = polo.uv[polo.part == Part.COLLAR]
    assert len(collar) > 20
    assert collar[:, 1].min() > polo.uv[:, 1].max() - 0.15, "collar at the neckline"
    sleeves = tee.uv[tee.part == Part.SLEEVE]
    assert np.abs(sleeves[:, 0]).min() > 0.2
    hem = tee.uv[tee.part == Part.HEM]
    assert hem[:, 1].max() < tee.uv[:, 1].min() + 0.04
    trousers = build_garment_mesh(GARMENTS["trousers"])
    assert np.any(trousers.part == Part.LEG) and np.any(trousers.part == Part.WAISTBAND)


def test_concatenate_sets_garment_ids():
    a, b = grid_mesh(0.2, 0.2, 3, 3), grid_mesh(0.3, 0.3, 4, 4)
    both = concatenate_meshes([a, b])
    assert both.n_particles == 25
    assert np.array_equal(np.bincount(both.garment_id), [9, 16])
    assert both.triangles.max() == 24


def test_boundary_particles_lie_on_the_outline():
    spec = GARMENTS["t_shirt"]
    mesh = build_garment_mesh(spec)
    from systems.cloth.outlines import shirt_outline

    outline = shirt_outline()
    centre = 0.5 * (outline.min(0) + outline.max(0))
    d = distance_to_outline(mesh.uv[mesh.boundary_mask()] + centre, outline)
    assert d.max() < 1e-9

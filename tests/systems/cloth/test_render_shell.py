"""The render shell: two layers ± (t/2) s n about the cloth, pinched on sharp folds so that no
prism between them turns inside out (the polo collar's dark notches)."""

import numpy as np
import pytest

from systems.cloth.garments import GARMENTS, build_garment_mesh
from systems.cloth.render_shell import (
    CREASE_FULL_COS,
    build_shell,
    crease_factors,
    shell_vertices,
)

THICKNESS = 0.002


def inside_out_corners(positions, triangles, thickness):
    """(triangle, corner) pairs whose shell thickness (top − bottom) points against the face's
    own normal: the prism over that face is turned inside out there."""
    shell = shell_vertices(positions, triangles, thickness)
    k = len(positions)
    through = shell[:k] - shell[k:]
    a, b, c = (positions[triangles[:, j]] for j in range(3))
    normal = np.cross(b - a, c - a)
    dots = np.einsum("tkd,td->tk", through[triangles], normal)
    return np.argwhere(dots < -1e-12)


def folded_strip(fold_height_m=THICKNESS):
    """A strip 4 points long and 3 rows deep folded over along its middle row: rows 0–1 flat
    on z = 0, row 2 turned back over row 0 at ``fold_height_m`` (its faces wound the other
    way, as a folded sheet's are). The fold line is row 1."""
    xs = np.arange(4) * 0.02
    rows = [np.column_stack([xs, np.full(4, 0.0), np.zeros(4)]),
            np.column_stack([xs, np.full(4, 0.02), np.zeros(4)]),
            np.column_stack([xs, np.full(4, 0.0), np.full(4, fold_height_m)])]
    positions = np.vstack(rows)
    tris = []
    for r in range(2):
        for i in range(3):
            a, b = r * 4 + i, r * 4 + i + 1
            c, d = (r + 1) * 4 + i + 1, (r + 1) * 4 + i
            tris += [[a, b, c], [a, c, d]]
    return positions, np.array(tris)


def test_a_flat_sheet_keeps_its_full_thickness_along_its_normal():
    positions, triangles = folded_strip()
    flat = triangles[:6]  # rows 0–1 only
    used = np.unique(flat)
    s = crease_factors(positions[:8], flat)
    np.testing.assert_allclose(s[used], 1.0)
    shell = shell_vertices(positions[:8], flat, np.full(8, THICKNESS))
    np.testing.assert_allclose(shell[:8] - shell[8:], [[0, 0, THICKNESS]] * 8, atol=1e-15)


def test_a_fold_pinches_the_shell_on_its_fold_line_and_no_prism_turns_inside_out():
    positions, triangles = folded_strip()
    s = crease_factors(positions, triangles)
    np.testing.assert_allclose(s[4:8], 0.0, atol=1e-9)  # the fold line
    np.testing.assert_allclose(s[[0, 3, 8, 11]], 1.0)  # the strip's far corners
    assert len(inside_out_corners(positions, triangles, np.full(12, THICKNESS))) == 0


def test_a_gentle_bend_keeps_the_full_thickness():
    """Two faces bent 90° about their shared edge: each face's normal is 45° from the
    vertex normal there, within the 60° of the full thickness."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    triangles = np.array([[0, 1, 2], [0, 3, 1]])
    assert np.cos(np.pi / 4) > CREASE_FULL_COS
    s = crease_factors(positions, triangles)
    np.testing.assert_allclose(s, 1.0)


@pytest.mark.parametrize("name", ["polo", "t_shirt"])
def test_no_prism_of_a_garments_rest_shell_is_inside_out(name):
    """The polo's collar shares its seam with the panel and is turned down over it: with the
    plain vertex normal the seam's prisms turned inside out."""
    mesh = build_garment_mesh(GARMENTS[name])
    thickness = np.full(mesh.n_particles, GARMENTS[name].fabric.thickness_m)
    bad = inside_out_corners(mesh.rest_positions, mesh.triangles, thickness)
    assert len(bad) == 0, f"{len(bad)} prism corners inside out"
    shell = build_shell(mesh, 0, thickness)
    assert 0 < len(shell.tetrahedra) <= 3 * len(shell.triangles)


def test_a_vertex_of_no_face_keeps_the_full_thickness_upwards():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5.0]])
    triangles = np.array([[0, 1, 2]])
    shell = shell_vertices(positions, triangles, np.full(4, THICKNESS))
    np.testing.assert_allclose(shell[3] - shell[7], [0, 0, THICKNESS])

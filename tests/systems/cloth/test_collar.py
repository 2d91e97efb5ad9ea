"""The polo's collar: a second ply sewn to the neckline and folded down over the panel."""

from dataclasses import replace

import numpy as np
import pytest

from systems.cloth.garments import GARMENTS, build_garment_mesh
from systems.cloth.mesh import ClothMesh, Part, grid_mesh
from systems.cloth.model import build_model
from systems.cloth.scenes import TABLE_DROP_LAYER_GAP_M, drop_on_table, hang_by_corner, lay_flat

from .station_geometry import TABLE_TOP_Z, build, floor, pose, table

POLOS = sorted(n for n, g in GARMENTS.items() if g.kind == "polo")


def _panel_of(name: str) -> ClothMesh:
    """The polo's front panel alone: a T-shirt of the same size."""
    return build_garment_mesh(replace(GARMENTS[name], kind="t_shirt"))


def _seam(mesh: ClothMesh) -> np.ndarray:
    """Panel particles joined by an edge to the collar."""
    e = mesh.edges()
    mixed = mesh.ply[e[:, 0]] != mesh.ply[e[:, 1]]
    ends = e[mixed].ravel()
    return np.unique(ends[mesh.ply[ends] == 0])


def _point_in_triangles(points: np.ndarray, tri_uv: np.ndarray) -> np.ndarray:
    """(P,) bool: the point lies in (or on) one of the (T, 3, 2) triangles."""
    a, b, c = (tri_uv[None, :, k] for k in range(3))
    p = points[:, None, :]

    def cross(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (
            v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

    d = np.stack([cross(a, b, p), cross(b, c, p), cross(c, a, p)], axis=-1)
    return (np.all(d >= -1e-12, axis=-1) | np.all(d <= 1e-12, axis=-1)).any(axis=1)


def _height_over_panel(mesh: ClothMesh, x: np.ndarray) -> np.ndarray:
    """(C,) m, each collar particle's distance from the panel's cloth at its pattern point,
    along the panel's normal there (> 0 on the side the collar lies on at rest)."""
    panel = mesh.triangles[mesh.ply[mesh.triangles].max(axis=1) == 0]
    collar = np.nonzero(mesh.ply == 1)[0]
    out = np.full(len(collar), np.nan)
    for k, p in enumerate(collar):
        uv = mesh.uv[panel]
        m = np.stack([uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]], axis=-1)
        lam = np.linalg.solve(m, (mesh.uv[p] - uv[:, 0])[..., None])[..., 0]
        bary = np.column_stack([1 - lam.sum(1), lam])
        t = int(np.argmax(bary.min(axis=1)))
        corners = x[panel[t]]
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        out[k] = np.dot(x[p] - bary[t] @ corners, normal / np.linalg.norm(normal))
    return out


@pytest.mark.parametrize("name", POLOS)
def test_polo_collar_is_its_own_ply_on_the_panel(name):
    spec = GARMENTS[name]
    polo, panel = build_garment_mesh(spec), _panel_of(name)
    body, collar = polo.ply == 0, polo.ply == 1
    # the panel is untouched: same particles and triangles as the bare front panel
    assert body.sum() == panel.n_particles
    np.testing.assert_allclose(polo.uv[body], panel.uv)
    flat = polo.ply[polo.triangles].max(axis=1) == 0
    np.testing.assert_array_equal(polo.triangles[flat], panel.triangles)
    # the collar is all and only the COLLAR particles, and has its own particles
    np.testing.assert_array_equal(collar, polo.part == Part.COLLAR)
    assert collar.sum() >= 3 * 12
    assert not np.any(panel.part == Part.COLLAR)
    # it lies over the panel's cloth, one thickness above it
    assert _point_in_triangles(polo.uv[collar], panel.uv[panel.triangles]).all()
    assert np.all(polo.rest_positions[body, 2] == 0.0)
    np.testing.assert_allclose(polo.rest_positions[collar, 2],
                               spec.fabric.thickness_m * spec.layers)


@pytest.mark.parametrize("name", POLOS)
def test_polo_collar_is_sewn_along_the_neckline_only(name):
    polo, panel = build_garment_mesh(GARMENTS[name]), _panel_of(name)
    seam = _seam(polo)
    # the seam is the panel's whole neckline: its boundary particles at the top, inside
    # the neck notch (between the two shoulder-seam ends)
    top, half = panel.uv[:, 1].max(), 0.09 * GARMENTS[name].size_m[0] / 0.52
    near_neck = panel.boundary_mask() & (np.abs(panel.uv[:, 0]) <= half + 1e-9) & (
        panel.uv[:, 1] > top - 0.1)
    np.testing.assert_array_equal(seam, np.nonzero(near_neck)[0])
    # sewn: the neckline is no longer a free edge, the collar's outer edge is
    boundary = polo.boundary_mask()
    inner = seam[np.argsort(np.abs(polo.uv[seam, 0]))[:-2]]  # less its two shoulder ends
    assert not boundary[inner].any()
    assert boundary[polo.ply == 1].sum() >= len(seam)
    # a band 5-7 cm wide from the neckline
    d = np.linalg.norm(polo.uv[polo.ply == 1][:, None] - polo.uv[seam][None], axis=2).min(1)
    assert 0.05 <= d.max() <= 0.075
    # folded down: the bending hinges along the seam are folded flat (about ±π) at rest
    model = build_model([GARMENTS[name]])
    q, theta = model.bending.quads, model.bending.rest_angle
    hinge = np.isin(q[:, 0], seam) & np.isin(q[:, 1], seam) & (polo.ply[q].max(axis=1) == 1)
    assert hinge.sum() == len(seam) - 1
    assert np.all(np.abs(theta[hinge]) > 0.9 * np.pi)


def test_plies_are_apart_in_the_neighbour_layout():
    towel = grid_mesh(0.3, 0.3, 5, 5)
    np.testing.assert_array_equal(towel.neighbour_layout, towel.rest_positions)
    polo = build_garment_mesh(GARMENTS["polo"])
    lay = polo.neighbour_layout
    body, collar = polo.ply == 0, polo.ply == 1
    np.testing.assert_array_equal(lay[body], polo.rest_positions[body])
    gap = np.linalg.norm(lay[collar][:, None] - lay[body][None], axis=2).min()
    assert gap > 10.0, "no collar particle is a rest neighbour of the panel's"


@pytest.mark.parametrize("folds", [0, 1, 2])
def test_polo_laid_out_has_its_collar_a_layer_gap_over_the_panel(folds):
    scene = lay_flat(GARMENTS["polo"], TABLE_TOP_Z, (0.0, 0.0), folds=folds, seed=0)
    h = _height_over_panel(scene.model.mesh, scene.state.positions)
    r = max(0.5 * scene.params.self_collision_distance_m, scene.model.thickness.max())
    if folds == 0:
        np.testing.assert_allclose(h, 2 * r, atol=1e-12)
    else:  # folded over with the panel: the collar on the fold's inside where it bends
        assert np.median(h) == pytest.approx(2 * r)
        assert np.mean(h > 0) > 0.9


def test_hung_polo_starts_with_its_collar_on_the_panels_outer_side():
    colliders, X_WS = build(floor())
    scene = hang_by_corner(GARMENTS["polo"], pose((0.0, 0.0, 1.2)), colliders, X_WS, seed=1,
                           settle_s=0.0)
    h = _height_over_panel(scene.model.mesh, scene.state.positions)
    r = max(0.5 * scene.params.self_collision_distance_m, scene.model.thickness.max())
    np.testing.assert_allclose(h, 2 * r, atol=1e-12)


def test_dropped_polo_keeps_its_collar_sewn_on_and_lying_on_it():
    colliders, X_WS = build(floor() + table())
    scene = drop_on_table([GARMENTS["polo"]], colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0),
                          seed=3)
    mesh, x = scene.model.mesh, scene.state.positions
    assert np.isfinite(x).all()
    assert np.linalg.norm(scene.state.velocities, axis=1).max() < 0.3, "settled"
    seam, collar = _seam(mesh), mesh.ply == 1
    reach = np.linalg.norm(x[collar][:, None] - x[seam][None], axis=2).min(axis=1)
    rest = np.linalg.norm(mesh.uv[collar][:, None] - mesh.uv[seam][None], axis=2).min(axis=1)
    assert np.all(reach < rest + 0.02), "the collar stays at the neckline"
    d = scene.model.distance
    strain = np.abs(np.linalg.norm(x[d.i] - x[d.j], axis=1) / d.rest_length - 1)
    sewn = mesh.ply[d.i] != mesh.ply[d.j]
    body = (mesh.ply[d.i] == 0) & (mesh.ply[d.j] == 0)
    assert np.median(strain[sewn]) < 0.1, "the seam holds"
    assert strain[sewn].max() <= strain[body].max(), "no worse than the crumpled panel"
    h = _height_over_panel(mesh, x)
    assert np.mean(h > 0) > 0.8, "the collar lies on the panel's outer side"
    assert 0.5 * TABLE_DROP_LAYER_GAP_M < np.median(h) < 4 * TABLE_DROP_LAYER_GAP_M

"""Scene generators with a seed: initial cloth state plus the ground truth benchmarks need.

Each returns a `Scene`. The rigid environment comes in as `Colliders` with their poses (a
wrapper builds them from the scene graph); generators that only place cloth on a surface
take the surface height instead.

* `lay_flat`: a garment flat on a table with 0, 1 or 2 folds (ground truth: fold edges,
  layer count per particle);
* `wrinkled_on_board`: a garment flat on the ironing board with K ridges of random path,
  height and width (ground truth: per-particle wrinkle id and a raster wrinkle mask);
* `drop_into_basket`: G garments folded to fit, dropped into the basket and settled;
* `hang_by_corner`: a garment hanging from a gripper by one corner.
* `drop_on_table`: garments folded, buckled (crumpled) and dropped onto a table, settled.

Every scene's ground truth also names the collar particles (``collar_indices``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import cKDTree

from systems.cloth import sdf
from systems.cloth.colliders import Colliders, signed_distance
from systems.cloth.constraints import dihedral_angles
from systems.cloth.folding import fold_layout
from systems.cloth.garments import GarmentSpec
from systems.cloth.grasp import GripperGeometry, Pinch, close_gripper
from systems.cloth.mesh import Part
from systems.cloth.model import ClothModel, build_model
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState
from systems.cloth.validation import check_int_at_least, check_nonnegative, check_pose
from systems.cloth.wrinkles import random_ridges, ridge_heights, ridge_masks

_WRINKLE_ATTEMPTS = 8
_MIN_SETTLED_HEIGHT_M = 0.005


@dataclass(frozen=True)
class Scene:
    """A generated scene: model, initial state, recommended solver params, ground truth,
    and the pinches holding the cloth (if any)."""

    model: ClothModel
    state: ClothState
    params: ClothParams
    ground_truth: dict = field(default_factory=dict)
    pinches: tuple[Pinch, ...] = ()


def rotation_2d(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def collar_indices(model: ClothModel) -> np.ndarray:
    return np.nonzero(model.mesh.part == Part.COLLAR)[0]


def fold_radius(model: ClothModel, params: ClothParams) -> float:
    return max(0.5 * params.self_collision_distance_m, float(model.thickness.max()))


def flat_layout(model: ClothModel, r: float, garment: int | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """A garment's (default: every garment's) particles laid out flat: pattern x/y (N, 2)
    and heights (N,), each ply (`ClothMesh.ply`: a collar on its panel) 2 ``r`` above the
    one under it, as `fold_layout` stacks a fold, so that folds leave room for it."""
    sl = slice(None) if garment is None else model.garment_slice(garment)
    return model.mesh.uv[sl].copy(), 2.0 * r * model.mesh.ply[sl]


def lay_flat(garment: GarmentSpec, surface_z_m: float, center_xy_m: Sequence[float],
             folds: int = 0, seed: int = 0, params: ClothParams | None = None,
             colliders: Colliders | None = None, X_WS: np.ndarray | None = None,
             settle_s: float = 1.0, dt: float = 0.01) -> Scene:
    """A garment flat on a surface at height ``surface_z_m``, folded ``folds`` times (0–2)
    over random lines near its middle; random yaw, turned by the least that keeps the
    garment, folded and spread out again, on the top face of the box it lies on when
    ``colliders`` hold one, or failing that moved by the least (:func:`fitting_pose`): an
    unfolding that spreads it should not hang it over the table's edge. With ``colliders``
    (the table) the cloth then settles for ``settle_s`` under gravity, with self-collision
    when folded: a fold laid as a sharp crease does not stay exactly where it was laid (a
    light knit's flap slides and rolls: one particle in twenty moves more than 13 cm in its
    first 0.25 s), so the ground truth describes the settled cloth that a camera will see.

    Ground truth: ``fold_edges_W`` (list of (2, 3) segments along each fold's hinge:
    :func:`hinge_segment`), ``flap_shares`` (per fold, the share of the garment's particles
    it turned over: above 0.5 the flap is larger than the cloth it folds onto and overhangs
    it), ``layers`` (N,) how many times each particle was folded over, ``yaw_rad``.
    """
    if folds not in (0, 1, 2):
        raise ValueError(f"folds must be 0, 1 or 2, got {folds!r}")
    check_nonnegative("settle_s", settle_s)
    rng = np.random.default_rng(seed)
    params = params or ClothParams(self_collision=folds > 0)
    model = build_model([garment])
    r = fold_radius(model, params)
    xy, z = flat_layout(model, r)
    spread_xy = xy.copy()
    layers = np.zeros(model.n_particles, dtype=np.int64)
    lifted_by_fold = []
    angle = rng.uniform(-0.25, 0.25) + (0.5 * np.pi if rng.uniform() < 0.5 else 0.0)
    for k in range(folds):
        a = angle + k * 0.5 * np.pi + rng.uniform(-0.2, 0.2)
        normal = np.array([np.cos(a), np.sin(a)]) * (1 if rng.uniform() < 0.5 else -1)
        lo, hi = xy.min(0), xy.max(0)
        point = 0.5 * (lo + hi) + rng.uniform(-0.12, 0.12) * (hi - lo) * np.abs(normal)
        lifted = (xy - point) @ normal > 0
        xy, z, _ = fold_layout(xy, z, point, normal, r)
        layers[lifted] += 1
        lifted_by_fold.append(lifted)
    yaw = rng.uniform(-np.pi, np.pi)
    centre = np.asarray(center_xy_m, dtype=float)
    offset = 0.5 * (xy.min(0) + xy.max(0))
    support = None if colliders is None else supporting_box(
        colliders, X_WS, np.array([*centre, surface_z_m]))
    if support is not None:  # the garment fits folded, and unfolded again
        yaw, centre = fitting_pose(np.vstack([xy, spread_xy]) - offset, centre, support, yaw)
    world_xy = (xy - offset) @ rotation_2d(yaw).T + centre
    base = surface_z_m + 0.5 * model.thickness
    state = ClothState.at_rest(model, np.column_stack([world_xy, base + z]))
    if colliders is not None:
        for _ in range(round(settle_s / dt)):
            state = step(model, state, params, colliders, X_WS, dt).state
        state = replace(state, step_count=0, time_s=0.0)
    fold_edges = [hinge_segment(model, state.positions, lifted) for lifted in lifted_by_fold]
    gt = {"garment": garment.name, "folds": folds, "fold_edges_W": fold_edges,
          "flap_shares": [float(lifted.mean()) for lifted in lifted_by_fold],
          "layers": layers, "yaw_rad": yaw, "collar_indices": collar_indices(model)}
    return Scene(model, state, params, gt)


def supporting_box(colliders: Colliders, X_WS: np.ndarray, point_W: np.ndarray,
                   tol_m: float = 2e-3) -> tuple[np.ndarray, np.ndarray] | None:
    """The box collider whose upward top face ``point_W`` lies on (a table top): its pose
    X_WS (4, 4) and half sizes (3,); None when no box's top face holds the point."""
    for k in range(len(colliders.names)):
        if colliders.kind[k] != sdf.BOX:
            continue
        X, half = X_WS[k], colliders.params[k][:3]
        p = (point_W - X[:3, 3]) @ X[:3, :3]
        if (X[2, 2] > 0.99 and abs(p[2] - half[2]) <= tol_m and abs(p[0]) <= half[0]
                and abs(p[1]) <= half[1]):
            return X, half
    return None


def fitting_pose(xy: np.ndarray, centre_xy: np.ndarray, support: tuple[np.ndarray, np.ndarray],
                 yaw: float, margin_m: float = 0.02, step_rad: float = np.pi / 36
                 ) -> tuple[float, np.ndarray]:
    """Where to lay the layout ``xy`` (N, 2, centred) on the support's top face so that it
    lies at least ``margin_m`` inside its edges (a garment laid on a table does not hang
    over them): (yaw, centre). The yaw nearest to ``yaw``, in steps of ``step_rad`` either
    way, at which it fits at ``centre_xy``; failing that, the nearest at which it fits
    moved the least; failing that (too large for the face), ``yaw`` at ``centre_xy``."""
    X, half = support
    inner = half[:2] - margin_m
    axes = X[:2, :2]  # the top face's axes in the plane (the box stands upright)
    c_local = (np.asarray(centre_xy, float) - X[:2, 3]) @ axes
    turns = [0] + [s * k for k in range(1, round(np.pi / step_rad) + 1) for s in (1, -1)]
    shifted = None
    for a in (yaw + k * step_rad for k in turns):
        local = xy @ rotation_2d(a).T @ axes + c_local
        lo, hi = local.min(axis=0), local.max(axis=0)
        if np.all(hi - lo <= 2 * inner):
            move = np.maximum(0.0, -inner - lo) - np.maximum(0.0, hi - inner)
            if not move.any():
                return a, np.asarray(centre_xy, float)
            if shifted is None:
                shifted = (a, np.asarray(centre_xy, float) + axes @ move)
    return shifted if shifted is not None else (yaw, np.asarray(centre_xy, float))


def hinge_segment(model: ClothModel, positions: np.ndarray, lifted: np.ndarray,
                  reach_m: float = 0.1) -> np.ndarray:
    """(2, 3) the hinge of a fold, the line the folded-over cloth turns about.

    Its direction and extent: the line through the midpoints of the mesh edges that join a
    folded-over particle (``lifted``) to one left in place, fitted by principal components
    in the table plane, from its first to its last midpoint along that line, at their
    highest z. Its place: where the cloth surface turns over (:func:`turning_points`, the
    mesh edges between a triangle lying face up and one lying face down, relative to the
    rest shape), the median offset of those within ``reach_m`` of that line. An unpressed
    fold does not keep its crease in the cloth it was laid in: settling, the bend rolls
    into the layer beneath (by 5 cm in a T-shirt, seed 3004), and the flap unfolds about
    the bend, not about the material line. Without turning points near it, the material
    line."""
    d = model.distance
    cross = lifted[d.i] != lifted[d.j]
    mid = 0.5 * (positions[d.i[cross]] + positions[d.j[cross]])
    if len(mid) < 2:
        raise ValueError("a fold with fewer than two mesh edges across its hinge")
    c = mid[:, :2].mean(axis=0)
    _, _, vt = np.linalg.svd(mid[:, :2] - c, full_matrices=False)
    t = vt[0]
    n = np.array([-t[1], t[0]])
    s = (mid[:, :2] - c) @ t
    turn = turning_points(model, positions)[:, :2] - c
    near = (np.abs(turn @ n) <= reach_m) & (turn @ t >= s.min()) & (turn @ t <= s.max())
    if near.any():
        c = c + float(np.median(turn[near] @ n)) * n
    z = float(mid[:, 2].max())
    return np.array([[*(c + s.min() * t), z], [*(c + s.max() * t), z]])


def turning_points(model: ClothModel, positions: np.ndarray) -> np.ndarray:
    """(K, 3) the midpoints of the mesh edges whose two triangles face opposite ways: one
    with its normal's z of the same sign as in the rest shape, the other turned over."""
    tri = model.mesh.triangles

    def normal_z(x: np.ndarray) -> np.ndarray:
        a, b, c = (x[tri[:, k]] for k in range(3))
        return np.cross(b - a, c - a)[:, 2]

    rest_z = normal_z(model.mesh.rest_positions)
    turned = normal_z(positions) * np.where(rest_z == 0, 1.0, np.sign(rest_z)) < 0
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(tri)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, owner = e[order], owner[order]
    pair = np.flatnonzero(np.all(e[1:] == e[:-1], axis=1))  # an edge of two triangles
    flips = pair[turned[owner[pair]] != turned[owner[pair + 1]]]
    return 0.5 * (positions[e[flips, 0]] + positions[e[flips, 1]])


def wrinkled_on_board(garment: GarmentSpec, board_z_m: float, center_xy_m: Sequence[float],
                      wrinkles: int, seed: int = 0, yaw_rad: float = 0.0,
                      colliders: Colliders | None = None, X_WS: np.ndarray | None = None,
                      settle_s: float = 0.5, dt: float = 0.01, mask_pixel_m: float = 0.002,
                      params: ClothParams | None = None) -> Scene:
    """A garment flat on the ironing board with ``wrinkles`` ridges (`systems.cloth.wrinkles`).

    The ridges are set into the cloth: the state's rest lengths and rest angles are those of
    the wrinkled shape (as a garment creased in the dryer), so they persist until ironed.
    Ridges are at least one particle spacing wide so that the mesh resolves them. With
    ``colliders`` (the board), the cloth settles for ``settle_s`` under gravity first, the
    ground truth describes the settled cloth, and ridges are drawn again (from the same
    seeded stream) until every one still stands at least 5 mm high: a light knit cannot hold
    every ridge shape against gravity.

    Ground truth: ``wrinkle_id`` (N,) ridge per particle or −1 (where the ridge lifts the
    cloth by at least 20 % of its peak); ``ridge_paths_W`` list of (M, 3) crest lines at the
    generated height; ``ridge_heights_m`` (settled peak height of each ridge above the flat
    cloth), ``ridge_widths_m`` (σ); ``wrinkle_mask`` (H, W) int raster (ridge id, −1 none,
    −2 off the garment) with pixel [i, j] centred at (x, y) = ``mask_origin_xy_m`` +
    (j, i) · ``mask_pixel_m``.
    """
    check_int_at_least("wrinkles", wrinkles, 0)
    rng = np.random.default_rng(seed)
    params = params or ClothParams()
    model = build_model([garment])
    uv = model.mesh.uv
    width = (max(0.015, garment.spacing_m), max(0.03, 1.5 * garment.spacing_m))
    R = rotation_2d(yaw_rad)
    centre = np.asarray(center_xy_m, dtype=float)
    base = board_z_m + 0.5 * model.thickness
    _, plies = flat_layout(model, fold_radius(model, params))
    for _ in range(_WRINKLE_ATTEMPTS):
        ridges = random_ridges(rng, uv, wrinkles, height_range_m=(0.012, 0.03),
                               width_range_m=width)
        lift = ridge_heights(uv, ridges).max(axis=1) if ridges else np.zeros(len(uv))
        positions = np.column_stack([uv @ R.T + centre, base + plies + lift])
        state = ClothState.at_rest(model, positions)
        d = model.distance
        state = replace(state,
                        rest_length=np.linalg.norm(positions[d.i] - positions[d.j], axis=1),
                        rest_angle=dihedral_angles(positions, model.bending.quads))
        if colliders is None:
            break
        for _ in range(round(settle_s / dt)):
            state = step(model, state, params, colliders, X_WS, dt).state
        state = replace(state, step_count=0, time_s=0.0)
        region = ridge_masks(uv, ridges, mask_fraction=0.05)
        height = state.positions[:, 2] - base
        if all(np.any(region == k) and height[region == k].max() >= _MIN_SETTLED_HEIGHT_M
               for k in range(len(ridges))):
            break
    else:
        raise ValueError(f"could not make {wrinkles} wrinkles that persist on {garment.name} "
                         f"in {_WRINKLE_ATTEMPTS} attempts; try fewer wrinkles or a stiffer "
                         "fabric")
    height = state.positions[:, 2] - base
    region = ridge_masks(uv, ridges, mask_fraction=0.05)
    peaks = np.array([height[region == k].max() if np.any(region == k) else 0.0
                      for k in range(len(ridges))])
    wrinkle_id = np.where((region >= 0) & (height >= 0.2 * peaks[np.maximum(region, 0)]),
                          region, -1) if ridges else region
    xy = state.positions[:, :2]
    lo = xy.min(0) - 0.01
    hi = xy.max(0) + 0.01
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], mask_pixel_m),
                         np.arange(lo[1], hi[1], mask_pixel_m), indexing="xy")
    pix = np.column_stack([gx.ravel(), gy.ravel()])
    dist, nearest = cKDTree(xy).query(pix)
    on_cloth = dist < 0.75 * garment.spacing_m
    mask = np.full(len(pix), -2)
    if ridges:
        pix_height = LinearNDInterpolator(xy, height, fill_value=0.0)(pix)
        label = region[nearest]
        lifted = (label >= 0) & (pix_height >= 0.2 * peaks[np.maximum(label, 0)])
        mask[on_cloth] = np.where(lifted[on_cloth], label[on_cloth], -1)
    else:
        mask[on_cloth] = -1
    gt = {
        "garment": garment.name,
        "wrinkle_id": wrinkle_id,
        "ridge_paths_W": [np.column_stack([r.path @ R.T + centre,
                                           np.full(len(r.path), board_z_m + r.height_m)])
                          for r in ridges],
        "ridge_heights_m": peaks,
        "ridge_widths_m": np.array([r.width_m for r in ridges]),
        "wrinkle_mask": mask.reshape(gy.shape),
        "mask_origin_xy_m": lo,
        "mask_pixel_m": mask_pixel_m,
        "collar_indices": collar_indices(model),
    }
    return Scene(model, state, params, gt)


def fold_to_fit(xy: np.ndarray, z: np.ndarray, fit: np.ndarray, r: float,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Fold in two across the longer side until the layout fits in ``fit`` (2,) m."""
    for _ in range(6):
        ext = xy.max(0) - xy.min(0)
        if np.all(np.sort(ext) <= np.sort(fit)):
            break
        axis = int(np.argmax(ext))
        normal = np.zeros(2)
        normal[axis] = 1.0 if rng.uniform() < 0.5 else -1.0
        point = 0.5 * (xy.min(0) + xy.max(0)) + normal * rng.uniform(-0.05, 0.05) * ext[axis]
        xy, z, _ = fold_layout(xy, z, point, normal, r)
    ext = xy.max(0) - xy.min(0)
    if (ext[0] > ext[1]) != (fit[0] > fit[1]):
        xy = xy[:, ::-1].copy()
    return xy, z


def drop_into_basket(garments: Sequence[GarmentSpec], colliders: Colliders, X_WS: np.ndarray,
                     opening_center_W: Sequence[float], opening_size_m: Sequence[float],
                     seed: int = 0, settle_s: float = 2.0, dt: float = 0.01,
                     params: ClothParams | None = None) -> Scene:
    """Fold each garment until it fits the opening, stack them above the opening (centre at
    the rim's height ``opening_center_W``, inner size ``opening_size_m`` (x, y)), drop them
    and settle for ``settle_s`` with self-collision.

    Ground truth: ``garment_names``, ``collar_indices``.
    """
    if not garments:
        raise ValueError("drop_into_basket needs at least one garment")
    check_nonnegative("settle_s", settle_s)
    rng = np.random.default_rng(seed)
    params = params or ClothParams(self_collision=True)
    model = build_model(list(garments))
    r = fold_radius(model, params)
    fit = 0.8 * np.asarray(opening_size_m, dtype=float)
    centre = np.asarray(opening_center_W, dtype=float)
    positions = np.zeros((model.n_particles, 3))
    z_next = centre[2] + 0.03
    for g in range(len(garments)):
        sl = model.garment_slice(g)
        xy, z = fold_to_fit(*flat_layout(model, r, g), fit, r, rng)
        xy = xy - 0.5 * (xy.min(0) + xy.max(0))
        yaw = rng.uniform(-0.15, 0.15) + (np.pi if rng.uniform() < 0.5 else 0.0)
        xy = xy @ rotation_2d(yaw).T
        slack = np.maximum(0.5 * (np.asarray(opening_size_m) - (xy.max(0) - xy.min(0))) - 0.02,
                           0.0)
        shift = rng.uniform(-1, 1, size=2) * slack
        positions[sl] = np.column_stack([xy + centre[:2] + shift, z_next + z])
        z_next += z.max() + 2.0 * r + 0.03
    state = ClothState.at_rest(model, positions)
    for _ in range(round(settle_s / dt)):
        state = step(model, state, params, colliders, X_WS, dt).state
    gt = {"garment_names": model.garment_names, "collar_indices": collar_indices(model)}
    return Scene(model, state, params, gt)


def hang_by_corner(garment: GarmentSpec, X_WG: np.ndarray, colliders: Colliders,
                   X_WS: np.ndarray, seed: int = 0, gripper: GripperGeometry | None = None,
                   grip_force_N: float = 40.0, settle_s: float = 1.0, dt: float = 0.01,
                   params: ClothParams | None = None) -> Scene:
    """A garment held by one corner in a closed gripper at X_WG (`systems.cloth.grasp`
    frame conventions), hanging in the gripper's x–z plane, settled for ``settle_s``.

    The corner is pushed in to the top of the pad region (half a particle spacing below
    it), so the pads pinch the whole wedge of cloth between them, not a single particle: the
    piece hangs from a patch and stays in the pad plane instead of turning about a point.

    The corner is the boundary particle farthest along a random diagonal of the pattern.
    Ground truth: ``corner_index``, ``pinched_indices``, ``slipped`` (during settling).
    """
    X_WG = check_pose("X_WG", X_WG)
    gripper = gripper or GripperGeometry()
    rng = np.random.default_rng(seed)
    params = params or ClothParams()
    model = build_model([garment])
    uv = model.mesh.uv
    diag = np.array([rng.choice([-1.0, 1.0]), rng.choice([-1.0, 1.0])])
    boundary = np.nonzero(model.mesh.boundary_mask())[0]
    corner = int(boundary[np.argmax(uv[boundary] @ diag)])
    down = uv.mean(0) - uv[corner]
    down /= np.linalg.norm(down)
    across = np.array([-down[1], down[0]])
    rel = uv - uv[corner]
    z_top = max(gripper.pad_length_m - 0.5 * garment.spacing_m,
                0.5 * (gripper.pad_clearance_m + gripper.pad_length_m))
    # (across, −down) keeps the pattern's handedness: its +z, where a collar lies, is G's −y
    _, plies = flat_layout(model, fold_radius(model, params))
    p_G = np.column_stack([rel @ across, -plies, z_top - rel @ down])
    positions = p_G @ X_WG[:3, :3].T + X_WG[:3, 3]
    state = ClothState.at_rest(model, positions)
    pinch = close_gripper(model, state, X_WG, gripper, gripper.max_opening_m, grip_force_N)
    pinches: tuple[Pinch, ...] = (pinch,)
    slipped = False
    for _ in range(round(settle_s / dt)):
        res = step(model, state, params, colliders, X_WS, dt, pinches=pinches, X_WF=X_WG[None])
        state, pinches = res.state, res.pinches
        slipped = slipped or any(res.slipped)
    gt = {"corner_index": corner, "pinched_indices": pinch.indices, "slipped": slipped,
          "collar_indices": collar_indices(model)}
    return Scene(model, state, params, gt, pinches)


def buckle_layout(xy: np.ndarray, z: np.ndarray, direction: np.ndarray, compression: float,
                  wavelength_m: float, phase: float) -> tuple[np.ndarray, np.ndarray]:
    """A layout pushed together along ``direction`` to ``compression`` of its extent there,
    the slack taken up by a sinusoidal wave across it (a crumpled sheet's buckling): the
    coordinate s along the direction becomes c·s and the height gains A·sin(2π c s / λ + φ)
    with A = (λ / π)·√(1/c − 1), the amplitude whose arc length (to second order in A/λ)
    is the pattern's own, so that the stretch constraints start near rest."""
    if not 0.0 < compression <= 1.0:
        raise ValueError(f"compression must be in (0, 1], got {compression!r}")
    check_nonnegative("wavelength_m", wavelength_m)
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    s = xy @ d
    centre = 0.5 * (s.min() + s.max())
    s_new = centre + compression * (s - centre)
    amplitude = wavelength_m / np.pi * np.sqrt(1.0 / compression - 1.0)
    wave = amplitude * np.sin(2.0 * np.pi * (s_new - centre) / max(wavelength_m, 1e-9) + phase)
    return xy + (s_new - s)[:, None] * d, z + wave


_TABLE_DROP_ATTEMPTS = 6
# D of the table drop's self-collision: with the default 4 mm, the lower garments' edges of a
# pile slip through the upper ones' coarse triangles on impact (edge–edge crossings are not
# caught) and show through them in renders; 8 mm keeps piles clean at the same cost.
TABLE_DROP_LAYER_GAP_M = 0.008


_RELAX_STEPS = 10
# A settled pile whose particles still move at this median speed has not come to rest but
# blown up: its layout tangled (layers passed through each other as it relaxed), and the
# stretch, bending and self-collision constraints fight the tangle at every step. Free fall
# from the highest release (8 cm) reaches 1.25 m/s; a pile at rest moves at millimetres per
# second (README, Cloth: "A drop that blows up is drawn again").
_BLOWN_UP_MEDIAN_SPEED_M_S = 1.0


def relax_layout(model: ClothModel, state: ClothState, params: ClothParams,
                 colliders: Colliders, X_WS: np.ndarray, dt: float,
                 steps: int = _RELAX_STEPS) -> ClothState:
    """``state`` relaxed quasi-statically: ``steps`` steps without gravity, each ended at
    rest. A layout folded over folds and buckled is strained (a fold over a stack of uneven
    height is not isometric; a buckle keeps lengths only to second order), and released
    as it is, the strain kicks particles at metres per second, fast enough to pass layers
    through each other: a collar sewn to its panel then tangles with it."""
    still = replace(params, gravity_m_s2=(0.0, 0.0, 0.0))
    for _ in range(steps):
        state = step(model, state, still, colliders, X_WS, dt).state
        state = replace(state, velocities=np.zeros_like(state.velocities))
    return replace(state, step_count=0, time_s=0.0)


def _settle(model: ClothModel, state: ClothState, params: ClothParams, colliders: Colliders,
            X_WS: np.ndarray, settle_s: float, dt: float) -> ClothState:
    """A released layout relaxed (`relax_layout`) and simulated for ``settle_s``; with
    ``settle_s`` = 0 the layout as it is, in the air."""
    if settle_s > 0:
        state = relax_layout(model, state, params, colliders, X_WS, dt)
    for _ in range(round(settle_s / dt)):
        state = step(model, state, params, colliders, X_WS, dt).state
    return replace(state, step_count=0, time_s=0.0)


def _blown_up(state: ClothState) -> bool:
    """Whether the particles' median speed says the pile blew up instead of settling."""
    speed = np.linalg.norm(state.velocities, axis=1)
    return bool(np.median(speed) >= _BLOWN_UP_MEDIAN_SPEED_M_S)


def drop_on_table(garments: Sequence[GarmentSpec], colliders: Colliders, X_WS: np.ndarray,
                  surface_z_m: float, center_xy_m: Sequence[float], seed: int = 0,
                  spread_m: float = 0.1, max_folds: int = 2,
                  drop_order: Sequence[int] | None = None, settle_s: float = 1.0,
                  dt: float = 0.01, params: ClothParams | None = None) -> Scene:
    """Garments crumpled and dropped one above the other onto a surface at ``surface_z_m``
    (a table) around ``center_xy_m``, and settled with self-collision against
    ``colliders``: the wrinkled, folded and overlapping shirts of a collar detector's
    dataset (Ramisa et al. 2012, "large variations in pose").

    Per garment, in ``drop_order`` (a permutation of the garments' indices; default the
    list's order; later ones land on top): 0 … ``max_folds`` folds over random
    lines near its middle (`fold_layout`); buckled twice (`buckle_layout`: compressed to
    65–90 % along a random direction, then along a crossing one, wavelengths 6–16 cm); a
    random yaw; tilted by up to ±0.15 rad so that it does not land flat; released 2–8 cm
    above whatever lies below it, shifted by up to ``spread_m`` each way. With
    ``settle_s`` > 0 the layout first relaxes in place (`relax_layout`) and then falls for
    ``settle_s``. A draw whose layout would start inside a collider, or whose pile after
    ``settle_s`` has blown up (median particle speed ≥ ``_BLOWN_UP_MEDIAN_SPEED_M_S``: a
    tangled layout), is drawn again, up to 6 draws in all. The default solver parameters
    keep layers ``TABLE_DROP_LAYER_GAP_M`` apart.

    Ground truth: ``garment_names``, ``collar_indices`` (every polo's collar particles),
    per garment ``folds``, ``yaw_rad``, ``compression`` (the two factors), ``center_xy_m``.

    Raises:
        ValueError: bad arguments, or no draw clear of the colliders that settles.
    """
    if not garments:
        raise ValueError("drop_on_table needs at least one garment")
    check_nonnegative("settle_s", settle_s)
    check_nonnegative("spread_m", spread_m)
    check_int_at_least("max_folds", max_folds, 0)
    order = list(range(len(garments))) if drop_order is None else [int(k) for k in drop_order]
    if sorted(order) != list(range(len(garments))):
        raise ValueError(f"drop_order must be a permutation of 0 … {len(garments) - 1}, got "
                         f"{list(drop_order)!r}")
    rng = np.random.default_rng(seed)
    params = params or ClothParams(self_collision=True,
                                   self_collision_distance_m=TABLE_DROP_LAYER_GAP_M)
    model = build_model(list(garments))
    r = fold_radius(model, params)
    centre = np.asarray(center_xy_m, dtype=float).reshape(2)
    for _ in range(_TABLE_DROP_ATTEMPTS):
        positions = np.zeros((model.n_particles, 3))
        record: dict[str, list] = {k: [None] * len(garments)
                                   for k in ("folds", "yaw_rad", "compression", "center_xy_m")}
        top = surface_z_m
        for g in order:
            sl = model.garment_slice(g)
            xy, z = flat_layout(model, r, g)
            folds = int(rng.integers(0, max_folds + 1))
            for _fold in range(folds):
                a = rng.uniform(-np.pi, np.pi)
                normal = np.array([np.cos(a), np.sin(a)])
                lo, hi = xy.min(0), xy.max(0)
                point = 0.5 * (lo + hi) + rng.uniform(-0.2, 0.2, size=2) * (hi - lo)
                xy, z, _ = fold_layout(xy, z, point, normal, r)
            a = rng.uniform(0.0, np.pi)
            factors = []
            for turn in (0.0, rng.uniform(0.35, 0.65) * np.pi):
                c = float(rng.uniform(0.65, 0.9))
                xy, z = buckle_layout(xy, z, np.array([np.cos(a + turn), np.sin(a + turn)]), c,
                                      float(rng.uniform(0.06, 0.16)),
                                      float(rng.uniform(0, 2 * np.pi)))
                factors.append(c)
            yaw = float(rng.uniform(-np.pi, np.pi))
            xy = (xy - 0.5 * (xy.min(0) + xy.max(0))) @ rotation_2d(yaw).T
            lift = xy @ rng.uniform(-0.15, 0.15, size=2)
            z = z - z.min() + lift - lift.min()
            shift = centre + rng.uniform(-1.0, 1.0, size=2) * spread_m
            base = top + 0.5 * float(model.thickness[sl].max()) + rng.uniform(0.02, 0.08)
            positions[sl] = np.column_stack([xy + shift, base + z])
            top = float(positions[sl, 2].max()) + 2.0 * r
            record["folds"][g] = folds
            record["yaw_rad"][g] = yaw
            record["compression"][g] = factors
            record["center_xy_m"][g] = shift
        if signed_distance(colliders, X_WS, positions).min() <= float(model.thickness.max()):
            continue
        state = _settle(model, ClothState.at_rest(model, positions), params, colliders, X_WS,
                        settle_s, dt)
        if not _blown_up(state):
            break
    else:
        raise ValueError(f"drop_on_table: no layout of {', '.join(model.garment_names)} "
                         f"(seed {seed}) clear of the colliders that settles in "
                         f"{_TABLE_DROP_ATTEMPTS} draws")
    gt = {"garment_names": model.garment_names, "collar_indices": collar_indices(model),
          "drop_order": order, **record}
    return Scene(model, state, params, gt)

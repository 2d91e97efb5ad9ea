"""Grasping cloth with a parallel gripper: which particles a closing gripper pinches, and
when a pinch slips.

Gripper frame G (as for Drake's WSG): origin midway between the fingertips, +y the closing
axis (the pad normals are ±y), +z from the fingertips towards the palm, x along the pad
width. The pads span |x| <= w/2 and z in [0, pad_length]. Only cloth that rises into the
finger gap can be pinched: the pad region starts ``pad_clearance_m`` above the fingertips
(the rounded tip and the pad's lower lip push lower material aside), and the fingertips
cannot pass through the surface the cloth lies on (the rigid simulation keeps them out, so
the caller places G where the arm and fingers really are; `fingertips_inside` names any
shape a given pose would put them in). A particle is a ball of radius t/2 (half the cloth
thickness): it is in the gap when the ball reaches into the pad region, which also takes the
particles the closing pads pushed ahead of them (the collision keeps them t/2 off the pad
faces). Closing on flat cloth, whose particles sit t/2 above the table, therefore catches
nothing; closing across a wrinkle, a fold or a loose edge catches the particles inside the
pad region.

The particles are a few centimetres apart, wider than the gap, so a sheet can cross the pad
region with no particle in it. The pads then squeeze the triangles that cross it (the
separating-axis test, `systems.cloth.triangle_box`, against the region grown by the
triangle's t/2), and those of their corners that lie at the pads' height are pinched where
they are: the element the pads hold moves with them, and a triangle that rises from a layer
beneath the fingertips to a wrinkle leaves its low corner on that layer.

Slip: the pads are soft, so the grip force F is shared between pad-on-cloth and pad-on-pad
contact in proportion to the pad area the cloth covers; a pinched fold is two layers, so
the covered fraction is f = min(1, Σ a_i / (2 A_pad)) over the pinched particles' areas a_i.
The pinch holds while the load it carries stays within Coulomb friction on both pads,

    |L_t| <= 2 μ_pad f F,

where L_t is the load in the pad plane: the constraint forces the rest of the cloth exerts on
the pinched particles plus their weight (measured by the solver). A shallow pinch (few
particles, small f) on a heavy garment slips; a deep one holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from systems.cloth.colliders import Colliders, signed_distance
from systems.cloth.model import ClothModel
from systems.cloth.state import ClothState
from systems.cloth.triangle_box import triangles_overlapping_box
from systems.cloth.validation import check_nonnegative, check_pose, check_positive


@dataclass(frozen=True)
class GripperGeometry:
    """Parallel-gripper pads (defaults: a Schunk WSG 50 with soft pads, as in Drake's
    manipulation station).

    Attributes:
        pad_width_m: pad extent along x of G.
        pad_length_m: pad extent along z of G, from the fingertips.
        max_opening_m: finger gap when open.
        pad_clearance_m: lowest height above the fingertips at which cloth can be pinched.
        pad_friction: μ_pad of rubber pads on cloth.
    """

    pad_width_m: float = 0.02
    pad_length_m: float = 0.035
    max_opening_m: float = 0.11
    pad_clearance_m: float = 0.005
    pad_friction: float = 0.6

    def __post_init__(self) -> None:
        check_positive("pad_width_m", self.pad_width_m)
        check_positive("pad_length_m", self.pad_length_m)
        check_positive("max_opening_m", self.max_opening_m)
        check_nonnegative("pad_clearance_m", self.pad_clearance_m)
        check_nonnegative("pad_friction", self.pad_friction)
        if self.pad_clearance_m >= self.pad_length_m:
            raise ValueError("pad_clearance_m must be smaller than pad_length_m")

    @property
    def pad_area_m2(self) -> float:
        return self.pad_width_m * (self.pad_length_m - self.pad_clearance_m)


@dataclass(frozen=True)
class Pinch:
    """Particles attached to a gripper frame.

    Attributes:
        frame: index of the frame's pose in the ``X_WF`` array passed to the solver.
        indices: (K,) pinched particles.
        offsets_F: (K, 3) m, their positions in the frame.
        capacity_N: 2 μ_pad f F, the largest in-plane load the pinch holds.
        closing_axis_F: (3,) unit pad normal in the frame (y of G).
        tether_i, tether_a, tether_length: long-range attachments (`tethers`): particle,
            pinched particle, geodesic rest distance (m).
        load_W: (3,) N, the load the pinch carries, low-passed over ``LOAD_TIME_CONSTANT_S``
            (`filtered_load`); the slip rule reads this one.
    """

    frame: int
    indices: np.ndarray
    offsets_F: np.ndarray
    capacity_N: float
    closing_axis_F: tuple[float, float, float] = (0.0, 1.0, 0.0)
    tether_i: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    tether_a: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    tether_length: np.ndarray = field(default_factory=lambda: np.zeros(0))
    load_W: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def empty(self) -> bool:
        return len(self.indices) == 0


def _pad_region_G(gripper: GripperGeometry, opening_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre and half-extents, in G, of the pad region between fingers ``opening_m`` apart."""
    check_nonnegative("opening_m", opening_m)
    z0, z1 = gripper.pad_clearance_m, gripper.pad_length_m
    half = np.array([0.5 * gripper.pad_width_m, 0.5 * min(opening_m, gripper.max_opening_m),
                     0.5 * (z1 - z0)])
    return np.array([0.0, 0.0, 0.5 * (z0 + z1)]), half


def particles_in_gripper_gap(positions: np.ndarray, X_WG: np.ndarray,
                             gripper: GripperGeometry, opening_m: float,
                             radius_m: np.ndarray | float = 0.0) -> np.ndarray:
    """Indices of the particles (balls of ``radius_m``, per particle or one for all) that
    reach into the pad region between fingers ``opening_m`` apart."""
    X_WG = check_pose("X_WG", X_WG)
    center, half = _pad_region_G(gripper, opening_m)
    p_G = (np.asarray(positions, dtype=float) - X_WG[:3, 3]) @ X_WG[:3, :3]
    r = np.broadcast_to(np.asarray(radius_m, dtype=float), (len(p_G),))[:, None]
    inside = np.all(np.abs(p_G - center) <= half + r, axis=1)
    return np.nonzero(inside)[0]


def sheet_in_gripper_gap(model: ClothModel, positions: np.ndarray, X_WG: np.ndarray,
                         gripper: GripperGeometry, opening_m: float) -> np.ndarray:
    """Indices of the corners, at the pads' height, of the triangles that cross the pad
    region grown by the triangle's t/2 (module docstring), sorted. A corner below the
    fingertips (a triangle rising from a layer beneath to a wrinkle) is not held."""
    X_WG = check_pose("X_WG", X_WG)
    center, half = _pad_region_G(gripper, opening_m)
    p_G = (np.asarray(positions, dtype=float) - X_WG[:3, 3]) @ X_WG[:3, :3]
    tri = model.mesh.triangles
    corners = p_G[tri]
    edge = np.linalg.norm(corners - corners[:, [1, 2, 0]], axis=2).max(axis=1)
    r = 0.5 * model.thickness[tri].max(axis=1)
    # Only triangles with a corner within reach of the region can cross it.
    near = np.linalg.norm(corners - center, axis=2).min(axis=1) <= np.linalg.norm(half) + edge + r
    k = np.nonzero(near)[0]
    crossing = np.zeros(len(tri), dtype=bool)
    for radius in np.unique(r[k]):  # one grown box per thickness (one per fabric)
        same = k[r[k] == radius]
        crossing[same] = triangles_overlapping_box(corners[same], center, half + radius)
    idx = np.unique(tri[crossing])
    r_i = 0.5 * model.thickness[idx]
    at_pads = np.abs(p_G[idx, 2] - center[2]) <= half[2] + r_i
    return idx[at_pads]


def pinch_capacity_N(model: ClothModel, indices: np.ndarray, gripper: GripperGeometry,
                     grip_force_N: float) -> float:
    """2 μ_pad f F with f = min(1, Σ a_i / (2 A_pad)) (module docstring)."""
    check_nonnegative("grip_force_N", grip_force_N)
    area = model.mass[indices] / (
        np.array([g.fabric.mass_per_area_kg_m2 * g.layers for g in model.garments])[
            model.mesh.garment_id[indices]])
    f = min(1.0, float(area.sum()) / (2.0 * gripper.pad_area_m2))
    return 2.0 * gripper.pad_friction * f * grip_force_N


def tethers(model: ClothModel, rest_length: np.ndarray, indices: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Long-range attachments of a pinch (Kim, Chentanez and Müller 2012): every particle
    connected to the pinch is tied to its nearest pinched particle along the mesh (graph
    distance over the edges' rest lengths, which is >= the geodesic on the flat pattern, so
    a tether never pulls a cloth at rest)."""
    if len(indices) == 0:
        z = np.zeros(0, dtype=np.int64)
        return z, z, np.zeros(0)
    d = model.distance
    n = model.n_particles
    graph = coo_matrix((np.concatenate([rest_length, rest_length]),
                        (np.concatenate([d.i, d.j]), np.concatenate([d.j, d.i]))),
                       shape=(n, n)).tocsr()
    dist, _, source = dijkstra(graph, indices=indices, min_only=True, return_predecessors=True)
    reach = np.isfinite(dist) & (source >= 0)
    reach[indices] = False
    i = np.nonzero(reach)[0]
    return i.astype(np.int64), source[i].astype(np.int64), dist[i]


def close_gripper(model: ClothModel, state: ClothState, X_WG: np.ndarray,
                  gripper: GripperGeometry, opening_m: float, grip_force_N: float,
                  frame: int = 0) -> Pinch:
    """Close fingers that were ``opening_m`` apart: pinch what is in the gap.

    The particles in the gap are squeezed onto the mid-plane (y = 0 of G, within the cloth
    thickness); where none is, the corners at the pads' height of the triangles crossing
    the gap are pinched where they are (module docstring). From then on they move with G.
    Returns an empty `Pinch` when no cloth rose into the gap.
    """
    X_WG = check_pose("X_WG", X_WG)
    positions = state.positions
    idx = particles_in_gripper_gap(positions, X_WG, gripper, opening_m, 0.5 * model.thickness)
    squeezed = len(idx) > 0
    if not squeezed:
        idx = sheet_in_gripper_gap(model, positions, X_WG, gripper, opening_m)
    p_G = (positions[idx] - X_WG[:3, 3]) @ X_WG[:3, :3]
    if squeezed:
        half_t = 0.5 * model.thickness[idx]
        p_G[:, 1] = np.clip(p_G[:, 1], -half_t, half_t)
    ti, ta, tl = tethers(model, state.rest_length, idx)
    # A tether only stops further stretch: a cloth that settled a little stretched (XPBD's
    # compliance under gravity and friction) is not yanked back at the moment of the pinch.
    p_W = p_G @ X_WG[:3, :3].T + X_WG[:3, 3]
    a = np.searchsorted(idx, ta) if len(ta) else ta
    tl = np.maximum(tl, np.linalg.norm(positions[ti] - p_W[a], axis=1)) if len(ti) else tl
    return Pinch(frame, idx, p_G, pinch_capacity_N(model, idx, gripper, grip_force_N),
                 tether_i=ti, tether_a=ta, tether_length=tl)


def open_gripper(pinches: tuple[Pinch, ...], frame: int) -> tuple[Pinch, ...]:
    """The pinches that remain when the gripper of ``frame`` opens: its cloth is released."""
    return tuple(p for p in pinches if p.frame != frame)


def fingertips_inside(colliders: Colliders, X_WS: np.ndarray, X_WG: np.ndarray,
                      opening_m: float, tolerance_m: float = 1e-3) -> list[str]:
    """Names of the rigid shapes that the fingertips (the pads' lower corners) are inside
    by more than ``tolerance_m``: a pose where the gripper could not really be."""
    X_WG = check_pose("X_WG", X_WG)
    h, y = 0.5 * GripperGeometry().pad_width_m, 0.5 * opening_m
    tips_G = np.array([[sx * h, sy * y, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
    tips_W = tips_G @ X_WG[:3, :3].T + X_WG[:3, 3]
    return [name for k, name in enumerate(colliders.names)
            if signed_distance(_one(colliders, k), X_WS[k:k + 1], tips_W).min() < -tolerance_m]


def _one(colliders: Colliders, k: int) -> Colliders:
    return Colliders(colliders.kind[k:k + 1], colliders.params[k:k + 1],
                     colliders.planes[k:k + 1], colliders.n_planes[k:k + 1],
                     colliders.mu_static[k:k + 1], colliders.mu_kinetic[k:k + 1],
                     colliders.bound_radius[k:k + 1], colliders.names[k:k + 1])


def pinch_load_N(pinch: Pinch, model: ClothModel, constraint_force: np.ndarray,
                 gravity: np.ndarray) -> np.ndarray:
    """(3,) N, load the pinch carries: Σ (constraint force on i + m_i g) over its particles."""
    i = pinch.indices
    return constraint_force[i].sum(axis=0) + model.mass[i].sum() * np.asarray(gravity)


LOAD_TIME_CONSTANT_S = 0.05
"""A pad goes from stick to slip over tens of milliseconds; low-passing the load over this
time also keeps the impulses of rigid tethers during a jerk from counting as load."""


def filtered_load(pinch: Pinch, load_W: np.ndarray, dt: float) -> tuple[float, float, float]:
    """First-order low-pass of the load: L ← L + (1 − e^(−Δt/τ)) (load − L)."""
    a = 1.0 - np.exp(-dt / LOAD_TIME_CONSTANT_S)
    out = np.asarray(pinch.load_W) + a * (np.asarray(load_W) - np.asarray(pinch.load_W))
    return (float(out[0]), float(out[1]), float(out[2]))


def slips(pinch: Pinch, load_W: np.ndarray, X_WF: np.ndarray) -> bool:
    """True when the load in the pad plane exceeds the pinch's capacity."""
    if pinch.empty:
        return False
    n = X_WF[:3, :3] @ np.asarray(pinch.closing_axis_F)
    in_plane = load_W - np.dot(load_W, n) * n
    return bool(np.linalg.norm(in_plane) > pinch.capacity_N)

"""Scenes around the washer with known truth, for the drum and floor inspections
(``washing_machine_loading_mgac.md`` §2.2, §2.3, §3: the outcomes of a loading attempt).

Each generator settles a garment with the cloth's own solver against the station's colliders
and returns a `systems.cloth.scenes.Scene` whose ground truth names the outcome:

* `drop_into_drum`: folded to fit, dropped inside the drum and settled ("complete": every
  particle inside the drum, none on the door's rim);
* `hang_over_door_rim`: folded to a strip, draped over the door's lower lip: the inner end on
  the drum floor, the outer end hanging down the front face ("partial": part of it outside);
* `drop_on_floor`: folded, dropped on the floor in front of the washer and settled ("fell").

The washer enters as a `WasherOpening` built from the model's ``drum_opening_center`` and
``drum_center`` frames (`stations.cloth_setup` reads them from the plant); nothing here knows
world coordinates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from systems.cloth.colliders import Colliders, signed_distance
from systems.cloth.folding import fold_layout
from systems.cloth.garments import GarmentSpec
from systems.cloth.model import ClothModel, build_model
from systems.cloth.scenes import (
    Scene,
    collar_indices,
    flat_layout,
    fold_radius,
    fold_to_fit,
    rotation_2d,
)
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState
from systems.cloth.validation import check_nonnegative, check_pose, check_positive

_DRUM_ATTEMPTS = _RIM_ATTEMPTS = _FLOOR_ATTEMPTS = 6  # draws before a generator gives up
_RIM_COVER_M = 0.03  # a door-rim scene's cloth reaches this far down the face past the lip,
_RIM_MIN_SHARE = 0.05  # with at least this share of its particles outside, and as many inside,
_RIM_MAX_DROP_M = 0.2  # and hangs at most this far below the lip (clear of the floor)


@dataclass(frozen=True)
class WasherOpening:
    """The washer's door opening and drum in the world.

    ``X_WO`` (4 × 4): the ``drum_opening_center`` frame O (centre of the opening on the front
    face, +x out of the washer, +z up); ``p_WD`` (3,): the ``drum_center`` frame's origin;
    ``opening_radius_m``: the door opening's radius; ``drum_radius_m`` / ``drum_depth_m``: the
    drum's inner radius and depth (the bundled washer's by default,
    ``models/tools/generate_models.py``). The front panel's thickness is what lies between the
    front face and the drum: |O − D| − depth / 2.
    """

    X_WO: np.ndarray
    p_WD: np.ndarray
    opening_radius_m: float = 0.15
    drum_radius_m: float = 0.25
    drum_depth_m: float = 0.35

    def __post_init__(self) -> None:
        object.__setattr__(self, "X_WO", check_pose("X_WO", self.X_WO))
        p = np.asarray(self.p_WD, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.isfinite(p).all():
            raise ValueError(f"p_WD must be 3 finite numbers, got {self.p_WD!r}")
        object.__setattr__(self, "p_WD", p)
        for name in ("opening_radius_m", "drum_radius_m", "drum_depth_m"):
            check_positive(name, getattr(self, name))
        if self.opening_radius_m >= self.drum_radius_m:
            raise ValueError("WasherOpening: the opening must be narrower than the drum")
        d_O = self.to_O(self.p_WD[None])[0]
        if not (d_O[0] < 0 and abs(d_O[1]) < 1e-6 and abs(d_O[2]) < 1e-6):
            raise ValueError("WasherOpening: the drum centre must lie on O's −x axis, got "
                             f"{d_O.round(4).tolist()} in O")
        if self.front_thickness_m < 0:
            raise ValueError("WasherOpening: drum_depth_m is deeper than the drum centre "
                             "allows")

    @property
    def front_thickness_m(self) -> float:
        """The front panel's thickness between the front face and the drum's front end."""
        return float(np.linalg.norm(self.to_O(self.p_WD[None])[0]) - 0.5 * self.drum_depth_m)

    def to_W(self, p_O: np.ndarray) -> np.ndarray:
        """(N, 3) points in O → world."""
        return np.asarray(p_O) @ self.X_WO[:3, :3].T + self.X_WO[:3, 3]

    def to_O(self, p_W: np.ndarray) -> np.ndarray:
        """(N, 3) world points → O."""
        return (np.asarray(p_W) - self.X_WO[:3, 3]) @ self.X_WO[:3, :3]

    def inside_drum(self, p_W: np.ndarray, tolerance_m: float = 0.015) -> np.ndarray:
        """(N,) bool: in the drum's cylinder behind the front panel, grown by
        ``tolerance_m`` (cloth resting on the drum's wall counts as inside)."""
        p = self.to_O(p_W)
        back = -(self.front_thickness_m + self.drum_depth_m)
        return ((p[:, 0] <= -self.front_thickness_m + tolerance_m)
                & (p[:, 0] >= back - tolerance_m)
                & (np.hypot(p[:, 1], p[:, 2]) <= self.drum_radius_m + tolerance_m))


def _settle(model: ClothModel, state: ClothState, params: ClothParams, colliders: Colliders,
            X_WS: np.ndarray, settle_s: float, dt: float) -> ClothState:
    for _ in range(round(settle_s / dt)):
        state = step(model, state, params, colliders, X_WS, dt).state
    return ClothState(state.positions, state.velocities, state.rest_length, state.rest_angle,
                      0, 0.0, state.self_pairs)


def _folded(model: ClothModel, fit: Sequence[float], r: float, rng: np.random.Generator
            ) -> tuple[np.ndarray, np.ndarray]:
    """The garment's pattern folded in two across its longer side until it fits ``fit``
    (x, y extents, m; `systems.cloth.scenes.fold_to_fit`), centred at 0."""
    xy, z = fold_to_fit(*flat_layout(model, r), np.asarray(fit, dtype=float), r, rng)
    return xy - 0.5 * (xy.min(0) + xy.max(0)), z


def _fold_to_strip(model: ClothModel, width_m: float, length_m: float, r: float,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The garment's pattern folded into a strip: in two across its longer side's direction
    until it is at most ``width_m`` wide, then in two along it until it is at most
    ``length_m`` long (each fold line a little off the middle). Pattern x across the strip,
    y along it, centred at 0."""
    xy, z = flat_layout(model, r)
    if np.ptp(xy[:, 0]) > np.ptp(xy[:, 1]):
        xy = xy[:, ::-1].copy()
    for axis, limit in ((0, width_m), (1, length_m)):
        for _ in range(4):
            ext = float(np.ptp(xy[:, axis]))
            if ext <= limit:
                break
            normal = np.zeros(2)
            normal[axis] = 1.0 if rng.uniform() < 0.5 else -1.0
            point = 0.5 * (xy.min(0) + xy.max(0)) + normal * rng.uniform(-0.05, 0.05) * ext
            xy, z, _ = fold_layout(xy, z, point, normal, r)
    return xy - 0.5 * (xy.min(0) + xy.max(0)), z


def drop_into_drum(garment: GarmentSpec, colliders: Colliders, X_WS: np.ndarray,
                   washer: WasherOpening, seed: int = 0, settle_s: float = 1.0,
                   dt: float = 0.01, params: ClothParams | None = None) -> Scene:
    """A garment folded to fit the drum, dropped from just below the drum's axis and settled
    on its floor: the complete loading of §3 (nothing on the door's rim).

    The seed draws the folds, the yaw about the vertical (±0.3 rad, either way round) and
    the offsets along and across the drum; a draw that does not settle inside the drum is
    drawn again (up to 6 times). Ground truth: ``garment``, ``placement`` = ``"drum"``,
    ``yaw_rad``, ``collar_indices``.

    Raises:
        ValueError: bad arguments, or no draw that settled inside the drum.
    """
    check_nonnegative("settle_s", settle_s)
    rng = np.random.default_rng(seed)
    params = params or ClothParams(self_collision=True)
    model = build_model([garment])
    r = fold_radius(model, params)
    for _ in range(_DRUM_ATTEMPTS):
        # Pattern x across the drum (O's y), pattern y along its axis (O's x).
        xy, z = _folded(model, (1.2 * washer.drum_radius_m, 0.7 * washer.drum_depth_m), r,
                        rng)
        yaw = rng.uniform(-0.3, 0.3) + (np.pi if rng.uniform() < 0.5 else 0.0)
        xy = xy @ rotation_2d(yaw).T
        ext = xy.max(0) - xy.min(0)
        slack = np.maximum(0.0, np.array([washer.drum_depth_m - 0.04 - ext[1],
                                          1.6 * washer.drum_radius_m - ext[0]]) / 2)
        shift = rng.uniform(-1, 1, size=2) * slack
        centre_O = np.array([-washer.front_thickness_m - 0.5 * washer.drum_depth_m + shift[0],
                             shift[1], -0.3 * washer.drum_radius_m])
        p_O = np.column_stack([centre_O[0] + xy[:, 1], centre_O[1] + xy[:, 0],
                               centre_O[2] + z])
        state = _settle(model, ClothState.at_rest(model, washer.to_W(p_O)), params,
                        colliders, X_WS, settle_s, dt)
        if washer.inside_drum(state.positions).all():
            gt = {"garment": garment.name, "placement": "drum", "yaw_rad": float(yaw),
                  "collar_indices": collar_indices(model)}
            return Scene(model, state, params, gt)
    raise ValueError(f"drop_into_drum: {garment.name} (seed {seed}) did not settle inside the "
                     f"drum in {_DRUM_ATTEMPTS} draws")


def _across_lip(xy: np.ndarray, z: np.ndarray, washer: WasherOpening, hang_m: float,
                 clearance_m: float) -> np.ndarray:
    """Positions in O of a folded strip (pattern y along it, pattern x across, layer heights
    ``z``) laid straight across the door's lower lip along the drum axis, ``hang_m`` of it
    in front of the front face and the rest inside: across the strip the cloth follows the
    opening's circle (arc length kept), each layer ``clearance_m`` + its height above it."""
    y = xy[:, 1] - xy[:, 1].min()
    x_O = hang_m - y
    rho = washer.opening_radius_m - clearance_m - z
    phi = xy[:, 0] / (washer.opening_radius_m - clearance_m)
    return np.column_stack([x_O, rho * np.sin(phi), -rho * np.cos(phi)])


def hang_over_door_rim(garment: GarmentSpec, colliders: Colliders, X_WS: np.ndarray,
                       washer: WasherOpening, seed: int = 0, settle_s: float = 1.0,
                       dt: float = 0.01, params: ClothParams | None = None) -> Scene:
    """A garment hanging over the door's lower lip: part inside the drum, part down the
    front face (the partial loading of §3, which §2.2's inspection must catch).

    The garment is folded into a strip (`_fold_to_strip`) narrower than the opening and at
    most 55 cm long, laid straight across the lip along the drum axis with 8–18 cm (but less
    than half of it) in front of the front face (`_across_lip`), and let fall: the outer end
    drapes down the front face, the inner end into the drum. Unless the settled cloth
    reaches at least 3 cm but at most 20 cm down the face past the lip (clear of the floor),
    with at least 5 % of its particles in front of the face and 5 % inside the drum (else it
    slid off the lip either way), the draw is repeated (up to 6 times). The seed draws the
    folds, which end hangs out, the hanging length and a sideways offset.

    Ground truth: ``garment``, ``placement`` = ``"door_rim"``, ``hang_m`` (the drawn length
    in front of the face), ``outside_indices`` (particles in front of the front face),
    ``collar_indices``.

    Raises:
        ValueError: bad arguments, or no draw that stays on the lip.
    """
    check_nonnegative("settle_s", settle_s)
    rng = np.random.default_rng(seed)
    params = params or ClothParams(self_collision=True)
    model = build_model([garment])
    r = fold_radius(model, params)
    width = 1.8 * washer.opening_radius_m
    clearance = 0.5 * float(model.thickness.max()) + 0.003
    for _ in range(_RIM_ATTEMPTS):
        xy, z = _fold_to_strip(model, width, 0.55, r, rng)
        if rng.uniform() < 0.5:
            xy = -xy  # the other end hangs out
        xy[:, 0] += rng.uniform(-0.5, 0.5) * max(0.0, width - float(np.ptp(xy[:, 0])))
        length = float(np.ptp(xy[:, 1]))
        hang = min(rng.uniform(0.08, 0.18), 0.45 * length)
        p_O = _across_lip(xy, z, washer, hang, clearance)
        state = _settle(model, ClothState.at_rest(model, washer.to_W(p_O)), params, colliders,
                        X_WS, settle_s, dt)
        p = washer.to_O(state.positions)
        outside = np.nonzero(p[:, 0] > 0.0)[0]
        radius = np.hypot(p[outside, 1], p[outside, 2])
        if (len(outside) >= _RIM_MIN_SHARE * len(p)
                and np.any(radius > washer.opening_radius_m + _RIM_COVER_M)
                and p[:, 2].min() > -washer.opening_radius_m - _RIM_MAX_DROP_M
                and washer.inside_drum(state.positions).mean() >= _RIM_MIN_SHARE):
            gt = {"garment": garment.name, "placement": "door_rim", "hang_m": float(hang),
                  "outside_indices": outside, "collar_indices": collar_indices(model)}
            return Scene(model, state, params, gt)
    raise ValueError(f"hang_over_door_rim: {garment.name} (seed {seed}) slid off the lip in "
                     f"{_RIM_ATTEMPTS} draws")


def drop_on_floor(garment: GarmentSpec, colliders: Colliders, X_WS: np.ndarray,
                  floor_z_m: float, center_xy_m: Sequence[float], seed: int = 0,
                  spread_m: float = 0.05, settle_s: float = 0.8, dt: float = 0.01,
                  params: ClothParams | None = None) -> Scene:
    """A garment fallen on the floor (§2.3): folded to a random size of 18–30 cm, at a random
    yaw, slightly tilted, dropped from 5–15 cm above the floor at ``center_xy_m`` (±
    ``spread_m`` each way) and settled. A draw whose layout would start inside a collider
    (the washer, the arm's pedestal) is drawn again (up to 6 times).

    Ground truth: ``garment``, ``placement`` = ``"floor"``, ``yaw_rad``, ``center_xy_m``
    (where it was dropped), ``collar_indices``.

    Raises:
        ValueError: bad arguments, or no draw clear of the colliders.
    """
    check_nonnegative("settle_s", settle_s)
    check_nonnegative("spread_m", spread_m)
    rng = np.random.default_rng(seed)
    params = params or ClothParams(self_collision=True)
    model = build_model([garment])
    r = fold_radius(model, params)
    for _ in range(_FLOOR_ATTEMPTS):
        xy, z = _folded(model, np.sort(rng.uniform(0.18, 0.3, size=2))[::-1], r, rng)
        yaw = rng.uniform(-np.pi, np.pi)
        centre = np.asarray(center_xy_m, dtype=float) + rng.uniform(-1, 1, size=2) * spread_m
        xy = xy @ rotation_2d(yaw).T
        lift = xy @ rng.uniform(-0.15, 0.15, size=2)  # so that it does not land flat
        height = floor_z_m + rng.uniform(0.05, 0.15) + lift - lift.min() + z
        positions = np.column_stack([xy + centre, height])
        if signed_distance(colliders, X_WS, positions).min() > float(model.thickness.max()):
            break
    else:
        raise ValueError(f"drop_on_floor: no layout of {garment.name} (seed {seed}) clear of "
                         f"the colliders around {np.round(center_xy_m, 3).tolist()} in "
                         f"{_FLOOR_ATTEMPTS} draws")
    state = _settle(model, ClothState.at_rest(model, positions), params, colliders, X_WS,
                    settle_s, dt)
    gt = {"garment": garment.name, "placement": "floor", "yaw_rad": float(yaw),
          "center_xy_m": centre, "collar_indices": collar_indices(model)}
    return Scene(model, state, params, gt)

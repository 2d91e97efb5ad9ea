"""One station step of the cloth: XPBD substeps with contact, friction, grasps and slip.

`step` is a pure function: it takes the model, a state, the rigid shapes' poses at the
start and end of the step, the pinches and the gripper frames' poses, and returns the new
state with the pinches that still hold. The substep loop is compiled (`systems.cloth.kernels`);
Python only prepares arrays once per step.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from systems.cloth import kernels
from systems.cloth.colliders import (
    Colliders,
    check_poses,
    colliders_subset,
    near_box,
    rigid_transform_errors,
)
from systems.cloth.grasp import Pinch, filtered_load, pinch_load_N, slips
from systems.cloth.model import ClothModel
from systems.cloth.self_collision import active_pairs, update_pairs
from systems.cloth.state import ClothParams, ClothState
from systems.cloth.validation import check_positive

_NO_PAIRS = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True)
class StepResult:
    """New state; the pinches that still hold (with their filtered loads updated); which
    input pinches slipped; each input pinch's load in this step (P, 3) N in world."""

    state: ClothState
    pinches: tuple[Pinch, ...]
    slipped: tuple[bool, ...]
    pinch_load_N: np.ndarray


def check_finite(model: ClothModel, state: ClothState, when: str) -> None:
    """Raise ``ValueError`` naming the garments and the step if the state has NaN or inf."""
    bad = ~(np.isfinite(state.positions).all(axis=1) & np.isfinite(state.velocities).all(axis=1))
    if bad.any():
        gids = np.unique(model.mesh.garment_id[bad])
        names = ", ".join(f"{g} ({model.garments[g].name})" for g in gids)
        raise ValueError(f"cloth state is not finite {when} step {state.step_count} "
                         f"(t = {state.time_s:.4f} s): {int(bad.sum())} particles of "
                         f"garment(s) {names}")


def _split(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(X[:, :3, :3]), np.ascontiguousarray(X[:, :3, 3])


def _frame_poses(X_WF, X_WF_prev, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    if n_frames == 0:
        return np.zeros((0, 4, 4)), np.zeros((0, 4, 4))
    if X_WF is None:
        raise ValueError("pinches need the gripper frames' poses X_WF")
    X1 = np.asarray(X_WF, dtype=np.float64).reshape(-1, 4, 4)
    X0 = X1 if X_WF_prev is None else np.asarray(X_WF_prev, dtype=np.float64).reshape(-1, 4, 4)
    if len(X1) < n_frames or X0.shape != X1.shape:
        raise ValueError(f"X_WF must hold {n_frames} poses, got {X1.shape}")
    for name, X in (("X_WF", X1), ("X_WF_prev", X0)):
        bad = rigid_transform_errors(X)
        if len(bad):
            raise ValueError(f"{name}[{int(bad[0])}] is not a rigid transform")
    return X0, X1


def _near_cloth(model: ClothModel, state: ClothState, colliders: Colliders, X0: np.ndarray,
                X1: np.ndarray, dt: float) -> np.ndarray:
    """(S,) mask of the shapes whose bounding spheres, at the start or the end of the step,
    reach the cloth's bounding box grown by how far a particle can move in the step: the
    others cannot touch the cloth, and skipping them keeps a station's many shapes cheap."""
    x, v = state.positions, state.velocities
    if len(x) == 0:
        return np.zeros(colliders.n_shapes, dtype=bool)
    reach = float(np.sqrt((v * v).sum(axis=1).max())) * dt + float(model.thickness.max()) + 0.02
    lo, hi = x.min(axis=0) - reach, x.max(axis=0) + reach
    return near_box(colliders, X0, lo, hi) | near_box(colliders, X1, lo, hi)


def step(
    model: ClothModel,
    state: ClothState,
    params: ClothParams,
    colliders: Colliders,
    X_WS: np.ndarray | None,
    dt: float,
    *,
    X_WS_prev: np.ndarray | None = None,
    pinches: Sequence[Pinch] = (),
    X_WF: np.ndarray | None = None,
    X_WF_prev: np.ndarray | None = None,
) -> StepResult:
    """Advance the cloth by ``dt`` seconds.

    Args:
        model, state, params: the cloth and its solver settings.
        colliders: rigid shapes; ``X_WS`` (S, 4, 4) their poses at the end of the step,
            ``X_WS_prev`` at its start (default: the same, i.e. still shapes).
        dt: station step (s), split into ``params.substeps`` substeps.
        pinches: attachments to gripper frames; ``X_WF`` (F, 4, 4) the frames' poses at the
            end of the step and ``X_WF_prev`` at its start.

    Raises:
        ValueError: bad arguments, or a NaN/inf in the state (naming garment and step).
    """
    check_positive("dt", dt)
    check_finite(model, state, "at the start of")
    X1 = check_poses(colliders, X_WS)
    X0 = X1 if X_WS_prev is None else check_poses(colliders, X_WS_prev)
    near = _near_cloth(model, state, colliders, X0, X1, dt)
    colliders, X0, X1 = colliders_subset(colliders, near), X0[near], X1[near]
    n_sub = params.substeps
    R0, t0 = _split(X0)
    R1, t1 = _split(X1)
    Rs, ts = kernels.interpolate_poses(R0, t0, R1, t1, n_sub)
    angle = np.arccos(np.clip((np.einsum("sji,sji->s", R0, R1) - 1.0) / 2.0, -1.0, 1.0))
    motion = np.linalg.norm(t1 - t0, axis=1) + angle * colliders.bound_radius

    x = np.array(state.positions, dtype=np.float64)
    v = np.array(state.velocities, dtype=np.float64)
    margin = 0.5 * model.thickness
    cand_p, cand_s = kernels.collider_candidates(
        x, v, margin, dt, colliders.kind, colliders.params, colliders.planes,
        colliders.n_planes, R1, t1, motion)

    w = 1.0 / model.mass
    n_frames = 1 + max((p.frame for p in pinches), default=-1)
    F0, F1 = _frame_poses(X_WF, X_WF_prev, n_frames)
    att_idx, targets = [], []
    if n_frames:
        FR, Ft = kernels.interpolate_poses(*_split(F0), *_split(F1), n_sub)
        for p in pinches:
            att_idx.append(p.indices)
            targets.append(np.einsum("kab,nb->kna", FR[:, p.frame], p.offsets_F)
                           + Ft[:, p.frame][:, None, :])
    att = np.concatenate(att_idx).astype(np.int64) if att_idx else _NO_PAIRS
    tether_i = np.concatenate([_NO_PAIRS] + [p.tether_i for p in pinches]).astype(np.int64)
    tether_a = np.concatenate([_NO_PAIRS] + [p.tether_a for p in pinches]).astype(np.int64)
    tether_len = np.concatenate([np.zeros(0)] + [p.tether_length for p in pinches])
    target = (np.concatenate(targets, axis=1) if targets else np.zeros((n_sub + 1, 0, 3)))
    w[att] = 0.0

    pairs = None
    if params.self_collision:
        # mesh neighbours are near in the neighbour layout, where plies (a collar on its
        # panel) are apart: they collide, though neighbours in the rest shape
        pairs = update_pairs(state.self_pairs, x, v, model.mesh.triangles,
                             model.mesh.neighbour_layout, model.mesh.garment_id,
                             params.self_collision_distance_m, dt, model.spacing_m)
        sp, st, side = active_pairs(x, v, model.mesh.triangles, pairs.pp, pairs.pt,
                                    params.self_collision_distance_m, dt)
    else:
        sp, st, side = _NO_PAIRS, _NO_PAIRS, np.zeros(0)

    rest_length = np.array(state.rest_length, dtype=np.float64)
    rest_angle = np.array(state.rest_angle, dtype=np.float64)
    force = kernels.run_substeps(
        x, v, w, np.asarray(params.gravity_m_s2, dtype=np.float64), float(dt), n_sub,
        params.iterations, params.bending_every, params.damping_per_s, params.max_speed_m_s,
        model.distance.i, model.distance.j, rest_length, model.distance.compliance,
        model.bending.quads, rest_angle, model.bending.compliance, model.bending.overlap,
        att, np.ascontiguousarray(target), tether_i, tether_a, tether_len,
        cand_p, cand_s, colliders.kind, colliders.params, colliders.planes, colliders.n_planes,
        Rs, ts, colliders.mu_static, colliders.mu_kinetic,
        margin, model.friction_static, model.friction_kinetic,
        model.mesh.triangles, sp, st, side, params.self_collision_distance_m)
    new = ClothState(x, v, rest_length, rest_angle, state.step_count + 1, state.time_s + dt,
                     pairs)
    check_finite(model, new, "after")

    g = np.asarray(params.gravity_m_s2, dtype=np.float64)
    loads = np.array([pinch_load_N(p, model, force, g) for p in pinches]).reshape(-1, 3)
    updated = [replace(p, load_W=filtered_load(p, loads[k], dt)) for k, p in enumerate(pinches)]
    slipped = tuple(slips(p, np.asarray(p.load_W), F1[p.frame]) for p in updated)
    kept = tuple(p for p, s in zip(updated, slipped, strict=True) if not s and not p.empty)
    return StepResult(new, kept, slipped, loads)


def simulate(model: ClothModel, state: ClothState, params: ClothParams, colliders: Colliders,
             X_WS: np.ndarray | None, duration_s: float, dt: float = 0.01) -> ClothState:
    """Step still shapes for ``duration_s`` (a convenience for settling scenes and tests)."""
    for _ in range(round(duration_s / dt)):
        state = step(model, state, params, colliders, X_WS, dt).state
    return state

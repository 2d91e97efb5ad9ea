"""Small pure helpers of the §4.2 controller: differential IK and tracking figures.

* ``damped_pseudoinverse_velocities``: q̇_cmd = J_A⁺(q) ẋ_d of §4.2 (velocity mode), with
  the Moore–Penrose pseudo-inverse replaced by the damped least-squares inverse
  Jᵀ (J Jᵀ + λ² I)⁻¹ (well defined near singularities; λ → 0 gives J⁺), then scaled down
  uniformly so that every |q̇ᵢ| stays within its limit (the direction of motion is kept).
* ``rotation_error``: the angular velocity that turns R into R_d in one second (axis-angle
  of R_d Rᵀ), to hold the soleplate level while c of eq. 9 moves it.
* ``level_rotation``: the soleplate orientation flat on the board with the current yaw.
* ``distance_to_path``: the distance in the board plane from a point to the waypoint
  polyline (the path-tracking error of the ironing metrics).
"""

from __future__ import annotations

import numpy as np


def damped_pseudoinverse_velocities(J: np.ndarray, V: np.ndarray, damping: float,
                                    qdot_max: np.ndarray) -> np.ndarray:
    """Joint velocities q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ V, scaled so that |q̇| ≤ ``qdot_max``.

    ``J`` (m, n) maps joint velocities to the task velocity ``V`` (m,); ``damping`` is λ ≥ 0.
    """
    J = np.asarray(J, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64).reshape(-1)
    if J.ndim != 2 or J.shape[0] != len(V):
        raise ValueError(f"Jacobian {J.shape} does not match the task velocity {V.shape}")
    if not damping >= 0:
        raise ValueError(f"damping must be non-negative, got {damping}")
    limits = np.broadcast_to(np.asarray(qdot_max, dtype=np.float64), (J.shape[1],))
    if not np.all(limits > 0):
        raise ValueError("joint velocity limits must be positive")
    if not (np.all(np.isfinite(J)) and np.all(np.isfinite(V))):
        return np.zeros(J.shape[1])
    A = J @ J.T + damping**2 * np.eye(J.shape[0])
    qdot = J.T @ np.linalg.solve(A, V)
    scale = np.max(np.abs(qdot) / limits)
    return qdot / scale if scale > 1.0 else qdot


def rotation_error(R: np.ndarray, R_desired: np.ndarray) -> np.ndarray:
    """ω (rad, world frame) with exp([ω]×) R = R_desired: the axis-angle of R_d Rᵀ."""
    E = np.asarray(R_desired, dtype=np.float64) @ np.asarray(R, dtype=np.float64).T
    cos = np.clip(0.5 * (np.trace(E) - 1.0), -1.0, 1.0)
    angle = float(np.arccos(cos))
    axis = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    s = np.linalg.norm(axis)
    if s < 1e-9:
        if angle < 1e-6:
            return np.zeros(3)
        # 180°: the axis is the eigenvector of E with eigenvalue 1.
        w, v = np.linalg.eigh(0.5 * (E + E.T))
        return angle * v[:, np.argmax(w)]
    return angle * axis / s


def level_rotation(R: np.ndarray, normal_W: np.ndarray) -> np.ndarray:
    """The rotation with +z = −n (the soleplate's outward axis toward the board) and x the
    projection of R's x axis on the board plane (the iron keeps its yaw)."""
    n = np.asarray(normal_W, dtype=np.float64)
    n = n / np.linalg.norm(n)
    z = -n
    x = np.asarray(R, dtype=np.float64)[:, 0]
    x = x - (x @ z) * z
    if np.linalg.norm(x) < 1e-6:  # x along the normal: take the y axis instead
        x = np.cross(np.asarray(R, dtype=np.float64)[:, 1], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def distance_to_path(p_W: np.ndarray, path_W: np.ndarray, normal_W: np.ndarray) -> float:
    """Distance (m) in the board plane from ``p_W`` to the polyline ``path_W`` (K, 3)."""
    path = np.asarray(path_W, dtype=np.float64).reshape(-1, 3)
    if len(path) == 0:
        return float("nan")
    n = np.asarray(normal_W, dtype=np.float64)
    n = n / np.linalg.norm(n)
    flat = np.eye(3) - np.outer(n, n)
    q = flat @ np.asarray(p_W, dtype=np.float64).reshape(3)
    pts = path @ flat.T
    if len(pts) == 1:
        return float(np.linalg.norm(q - pts[0]))
    a, b = pts[:-1], pts[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.maximum(
        np.einsum("ij,ij->i", ab, ab), 1e-18), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - q, axis=1)))

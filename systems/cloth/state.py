"""The time-varying cloth state and the solver parameters."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from systems.cloth.model import ClothModel
from systems.cloth.self_collision import PairList
from systems.cloth.validation import (
    check_array,
    check_int_at_least,
    check_nonnegative,
    check_positive,
)


@dataclass(frozen=True)
class ClothState:
    """Positions (N, 3) m and velocities (N, 3) m/s in world; rest lengths (E,) m and rest
    angles (B,) rad of the constraints (ironing resets them); steps taken; time (s); and the
    self-collision candidate list carried between steps (a cache, `update_pairs`)."""

    positions: np.ndarray
    velocities: np.ndarray
    rest_length: np.ndarray
    rest_angle: np.ndarray
    step_count: int = 0
    time_s: float = 0.0
    self_pairs: PairList | None = field(default=None, compare=False, repr=False)

    @staticmethod
    def at_rest(model: ClothModel, positions: np.ndarray | None = None) -> ClothState:
        """State with zero velocity at ``positions`` (default: the flat rest layout)."""
        x = model.mesh.rest_positions if positions is None else positions
        x = np.array(x, dtype=np.float64)
        if x.shape != (model.n_particles, 3):
            raise ValueError(f"positions must be ({model.n_particles}, 3), got {x.shape}")
        return ClothState(x, np.zeros_like(x), model.distance.rest_length.copy(),
                          model.bending.rest_angle.copy())


@dataclass(frozen=True)
class ClothParams:
    """Solver parameters.

    Defaults: 10 substeps of a 10 ms station step, i.e. h = 1 ms with one iteration each
    ("small steps", Macklin et al. 2019), which holds a hanging towel's mean strain near
    0.5 % with tethers; damping 0.5 /s is a light stand-in for air drag (a falling sheet's
    real drag is quadratic and larger); D = 4 mm is about a terry towel's thickness.

    Attributes:
        gravity_m_s2: (3,) gravitational acceleration g.
        substeps: n, substeps per station step (h = Δt / n).
        iterations: Gauss–Seidel passes over the constraints per substep.
        bending_every: m, bending constraints are solved on every m-th substep
            (`systems.cloth.kernels`); m > 1 is faster but makes tight folds in piles
            jitter, so the default solves them on every substep.
        damping_per_s: c, mass-proportional damping v ← e^(−c h) v (stands in for air drag).
        max_speed_m_s: particle speeds are clamped to this (a safety net, not physics).
        self_collision: solve particle–triangle contacts between layers (on for piles).
        self_collision_distance_m: D, the distance a particle keeps from the triangles of
            other layers (`systems.cloth.self_collision`): about a cloth thickness.
    """

    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, -9.81)
    substeps: int = 10
    iterations: int = 1
    bending_every: int = 1
    damping_per_s: float = 0.5
    max_speed_m_s: float = 20.0
    self_collision: bool = False
    self_collision_distance_m: float = 0.004

    def __post_init__(self) -> None:
        check_array("gravity_m_s2", np.asarray(self.gravity_m_s2), (3,))
        check_int_at_least("substeps", self.substeps, 1)
        check_int_at_least("iterations", self.iterations, 1)
        check_int_at_least("bending_every", self.bending_every, 1)
        check_nonnegative("damping_per_s", self.damping_per_s)
        check_positive("max_speed_m_s", self.max_speed_m_s)
        check_positive("self_collision_distance_m", self.self_collision_distance_m)

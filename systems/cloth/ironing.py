"""Ironing: a hot soleplate pressed hard enough flattens the cloth under it for good.

Where the soleplate's pressure p = F / (L · W) exceeds ``pressure_threshold_Pa`` and the
soleplate is down on the board, every particle under its footprint is pushed onto the board
plane (t/2 above it) and *heat-set*: the rest angle of every bending constraint whose four
particles are pressed is reset to the garment's own flat-laid angle (θ₀ = 0 within a panel,
±π at a seam where a ply is folded over, like a polo's collar), and the rest length of
every distance constraint whose two ends are pressed to its pressed length. So a wrinkle
that was ironed over stays flat (nothing drives it back up), and a wrinkle that was not
keeps its rest shape. Heat-setting the lengths keeps the pressed cloth free of compression,
which would otherwise buckle back into a smaller wrinkle beside the iron.

Soleplate frame I: origin at the centre of the soleplate's bottom face, +z away from the
board (the iron's up), x along the soleplate's length. Board frame B: z = 0 is the board's
top surface, +z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from systems.cloth.model import ClothModel
from systems.cloth.state import ClothState
from systems.cloth.validation import check_nonnegative, check_pose, check_positive


@dataclass(frozen=True)
class Soleplate:
    """Soleplate footprint and the pressing rule.

    Attributes:
        length_m, width_m: footprint L × W of a household iron (≈ 24 × 11 cm).
        pressure_threshold_Pa: pressure above which the cloth is flattened and heat-set;
            1 kPa ≈ 26 N on this footprint (the WiLD experiments press at 60 N).
        reach_m: cloth up to this high above the soleplate's bottom face still counts as
            under it (a ridge the rigid iron has not pushed down yet).
        max_gap_m: the soleplate presses only when its bottom face is at most this far
            above the board.
    """

    length_m: float = 0.24
    width_m: float = 0.11
    pressure_threshold_Pa: float = 1000.0
    reach_m: float = 0.04
    max_gap_m: float = 0.012

    def __post_init__(self) -> None:
        check_positive("length_m", self.length_m)
        check_positive("width_m", self.width_m)
        check_nonnegative("pressure_threshold_Pa", self.pressure_threshold_Pa)
        check_nonnegative("reach_m", self.reach_m)
        check_nonnegative("max_gap_m", self.max_gap_m)

    @property
    def area_m2(self) -> float:
        return self.length_m * self.width_m


@dataclass(frozen=True)
class IronResult:
    """New state, (N,) bool mask of the pressed particles, and the soleplate pressure (Pa)."""

    state: ClothState
    pressed: np.ndarray
    pressure_Pa: float


def iron_press(model: ClothModel, state: ClothState, X_WI: np.ndarray, X_WB: np.ndarray,
               force_N: float, soleplate: Soleplate = Soleplate()) -> IronResult:
    """Apply one ironing contact: soleplate pose X_WI, board top pose X_WB, normal force."""
    X_WI = check_pose("X_WI", X_WI)
    X_WB = check_pose("X_WB", X_WB)
    check_nonnegative("force_N", force_N)
    pressure = force_N / soleplate.area_m2
    n_B = X_WB[:3, 2]
    gap = float(np.dot(X_WI[:3, 3] - X_WB[:3, 3], n_B))
    none = np.zeros(model.n_particles, dtype=bool)
    if pressure <= soleplate.pressure_threshold_Pa or gap > soleplate.max_gap_m:
        return IronResult(state, none, pressure)
    x = state.positions
    p_I = (x - X_WI[:3, 3]) @ X_WI[:3, :3]
    height = (x - X_WB[:3, 3]) @ n_B
    pressed = ((np.abs(p_I[:, 0]) <= 0.5 * soleplate.length_m)
               & (np.abs(p_I[:, 1]) <= 0.5 * soleplate.width_m)
               & (height <= gap + soleplate.reach_m) & (height >= -0.5 * model.thickness))
    if not pressed.any():
        return IronResult(state, pressed, pressure)
    x = x.copy()
    v = state.velocities.copy()
    target = 0.5 * model.thickness[pressed]
    x[pressed] += (target - height[pressed])[:, None] * n_B
    v[pressed] -= (v[pressed] @ n_B)[:, None] * n_B
    rest_angle = state.rest_angle.copy()
    flat = pressed[model.bending.quads].all(axis=1)
    rest_angle[flat] = model.bending.rest_angle[flat]
    rest_length = state.rest_length.copy()
    both = pressed[model.distance.i] & pressed[model.distance.j]
    rest_length[both] = np.linalg.norm(x[model.distance.i[both]] - x[model.distance.j[both]],
                                       axis=1)
    return IronResult(ClothState(x, v, rest_length, rest_angle, state.step_count, state.time_s),
                      pressed, pressure)

"""``ArmPlan``: a timed joint-space plan of one arm with its gripper-width commands.

Every task motion (a top-down pick, a washer load, a correction) is a sequence of knots of
the arm's joint positions, each with the finger width commanded while moving *into* it and
the name of the phase it belongs to. Plans concatenate (`ArmPlan.then`); the arm follows a
cubic shape-preserving interpolation of the knots (no overshoot, zero end velocities).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from pydrake.trajectories import PiecewisePolynomial


@dataclass(frozen=True)
class ArmPlan:
    """The plan as knots of the arm's joint positions and the gripper width.

    ``times_s`` (K,) from the plan's start, ``q_knots`` (K, n); ``width_knots_m`` (K,) the
    finger width commanded during the motion into each knot; ``phase_of_knot`` the phase
    the motion *into* each knot belongs to (knot 0: ``start``); ``tool_points_W`` (K, 3) the
    TCP targets.
    """

    times_s: np.ndarray
    q_knots: np.ndarray
    width_knots_m: np.ndarray
    phase_of_knot: tuple[str, ...]
    tool_points_W: np.ndarray

    def __post_init__(self) -> None:
        k = len(self.times_s)
        if (self.q_knots.shape[0] != k or len(self.width_knots_m) != k
                or len(self.phase_of_knot) != k or len(self.tool_points_W) != k):
            raise ValueError("ArmPlan: times, knots, widths, phases and tool points differ in "
                             "length")
        if k < 2 or np.any(np.diff(self.times_s) <= 0):
            raise ValueError("ArmPlan: needs >= 2 knots at strictly increasing times")

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1])

    @cached_property
    def arm_trajectory(self) -> PiecewisePolynomial:
        """Joint positions: cubic, shape-preserving (no overshoot), zero end velocities."""
        return PiecewisePolynomial.CubicShapePreserving(self.times_s, self.q_knots.T, True)

    def width_at(self, t: float) -> float:
        """The gripper width command at ``t`` s from the start: the width of the segment
        being executed (the knot it moves into)."""
        k = int(np.searchsorted(self.times_s, t, side="right"))
        return float(self.width_knots_m[min(k, len(self.times_s) - 1)])

    def phase_at(self, t: float) -> str:
        if t >= self.duration_s:
            return "done"
        k = int(np.searchsorted(self.times_s, t, side="right"))
        return self.phase_of_knot[min(k, len(self.phase_of_knot) - 1)]

    def phase_times(self, phase: str) -> tuple[float, float] | None:
        """(start, end) in s of the first run of knots of ``phase``, or None."""
        idx = [k for k, p in enumerate(self.phase_of_knot) if p == phase]
        if not idx:
            return None
        return float(self.times_s[idx[0] - 1]), float(self.times_s[idx[-1]])

    def then(self, other: ArmPlan) -> ArmPlan:
        """This plan followed by ``other``, which must start where this one ends (its knot 0,
        the start, is dropped)."""
        if not np.allclose(other.q_knots[0], self.q_knots[-1], atol=1e-6):
            raise ValueError("ArmPlan.then: the next plan does not start where this one ends")
        return ArmPlan(
            np.concatenate([self.times_s, self.duration_s + other.times_s[1:]]),
            np.vstack([self.q_knots, other.q_knots[1:]]),
            np.concatenate([self.width_knots_m, other.width_knots_m[1:]]),
            self.phase_of_knot + other.phase_of_knot[1:],
            np.vstack([self.tool_points_W, other.tool_points_W[1:]]),
        )

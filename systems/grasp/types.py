"""Result types of the grasp selectors: one candidate, the ranked list (or why it is empty),
and the diagnostic maps that go with it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

METHODS = ("entropy", "mgac", "wrinkledness")  # need nothing but the camera's images
COLLAR_METHOD = "collar"  # Ramisa 2012 whole: needs a trained collar-detector model file
SELECTOR_METHODS = (*METHODS, COLLAR_METHOD)  # every method of GraspSelector

# Status codes of GraspResult (the reason text says more).
STATUS_OK = "ok"
STATUS_EMPTY_INPUT = "empty_input"  # no point / no valid depth at all
STATUS_NO_BIN = "no_bin"  # bin segmentation required but failed
STATUS_FLAT = "flat"  # nothing rises above the reference plane (flat garment, empty bin)
STATUS_NO_WRINKLE = "no_wrinkle"  # high-entropy areas, but no wrinkle curve
STATUS_NO_CLUSTER = "no_cluster"  # MGAC found no garment cluster (of the minimum area)
STATUS_NO_COLLAR = "no_collar"  # the collar detector found no collar window (with depth)
# The empty results that say no cloth is there at all.
NO_CLOTH_STATUSES = (STATUS_FLAT, STATUS_NO_CLUSTER)
# The empty results that saw cloth but no grasp on it: where a fallback method may find one.
CLOTH_WITHOUT_GRASP_STATUSES = (STATUS_NO_WRINKLE, STATUS_NO_COLLAR)
CHAIN_SEPARATOR = "+"  # "entropy+mgac": MGAC where the entropy method saw cloth, no grasp


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """One grasp pose in the world frame W.

    ``rotation_matrix`` columns are the gripper frame's axes in W: x along the wrinkle (or an
    arbitrary horizontal direction for point methods), y horizontal, z = x × y the approach
    direction (down, against world +z). ``score`` is method specific (documented where the
    method is); the list order is the ranking. ``pixel_rc`` is the [row, col] of the grasp
    point in the input image or organized cloud (None for an unorganized cloud);
    ``border_distance_m`` is the distance of the grasp point from the bin border or the ROI's
    edge (NaN when unknown).
    """

    position_m: NDArray[np.float64]
    rotation_matrix: NDArray[np.float64]
    score: float
    method: str
    pixel_rc: tuple[int, int] | None = None
    border_distance_m: float = float("nan")

    def __post_init__(self) -> None:
        p = np.asarray(self.position_m, dtype=float).reshape(3)
        R = np.asarray(self.rotation_matrix, dtype=float).reshape(3, 3)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R))):
            raise ValueError("GraspCandidate: position_m and rotation_matrix must be finite")
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ValueError("GraspCandidate: rotation_matrix is not a proper rotation")
        if self.method not in SELECTOR_METHODS:
            raise ValueError(
                f"GraspCandidate: method must be one of {SELECTOR_METHODS}, got {self.method!r}"
            )
        p.setflags(write=False)
        R.setflags(write=False)
        object.__setattr__(self, "position_m", p)
        object.__setattr__(self, "rotation_matrix", R)
        object.__setattr__(self, "score", float(self.score))

    def as_dict(self) -> dict:
        """The ``result.json`` record: position_m, rotation_matrix, score, method."""
        return {
            "position_m": self.position_m.tolist(),
            "rotation_matrix": self.rotation_matrix.tolist(),
            "score": self.score,
            "method": self.method,
        }


@dataclass(frozen=True, eq=False)
class GraspMaps:
    """Diagnostic images on the method's working grid (the input's pixel grid, subsampled by
    ``stride`` for the point-cloud method; a top-down raster for an unorganized cloud).

    ``score`` float32: the method's map (normalised weighted entropy, wrinkledness, or the
    SW-filter image for MGAC), NaN where not computed; ``convexity`` bool: convex points
    (entropy method only, else all False); ``mask`` bool: the segmented area (high entropy /
    union of clusters / cloth); ``labels`` int16: wrinkle or cluster id (0 = none).
    """

    score: NDArray[np.float32]
    convexity: NDArray[np.bool_]
    mask: NDArray[np.bool_]
    labels: NDArray[np.int16]
    stride: int = 1

    def upsampled(self, shape: tuple[int, int]) -> GraspMaps:
        """The maps repeated by ``stride`` and cut to ``shape`` (H, W) (nearest neighbour)."""
        s = self.stride

        def up(a, fill):
            b = np.repeat(np.repeat(a, s, axis=0), s, axis=1)[: shape[0], : shape[1]]
            if b.shape != shape:
                pad = ((0, shape[0] - b.shape[0]), (0, shape[1] - b.shape[1]))
                b = np.pad(b, pad, constant_values=fill)
            return b

        return GraspMaps(
            up(self.score, np.nan), up(self.convexity, False), up(self.mask, False),
            up(self.labels, 0), 1,
        )


@dataclass(frozen=True, eq=False)
class GraspResult:
    """The ranked grasp candidates of one method, or an explicit empty result.

    ``status`` is ``"ok"`` when there are candidates, else one of the ``STATUS_*`` codes of
    this module, and ``reason`` says in words why the list is empty. ``maps`` are the
    diagnostic images (None when the input had nothing to map); ``timings_s`` the wall time of
    each step.
    """

    candidates: tuple[GraspCandidate, ...]
    method: str
    status: str = STATUS_OK
    reason: str = ""
    maps: GraspMaps | None = None
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def is_empty(self) -> bool:
        return len(self.candidates) == 0

    @property
    def saw_no_cloth(self) -> bool:
        """Empty because there is no cloth to grasp (``flat``, ``no_cluster``), rather than
        because the cloth seen offered no grasp."""
        return self.is_empty and self.status in NO_CLOTH_STATUSES

    @property
    def saw_cloth_without_grasp(self) -> bool:
        """Empty although cloth was seen (``no_wrinkle``, ``no_collar``): another method may
        still find a grasp on it."""
        return self.is_empty and self.status in CLOTH_WITHOUT_GRASP_STATUSES

    @property
    def best(self) -> GraspCandidate | None:
        return self.candidates[0] if self.candidates else None

    @classmethod
    def empty(
        cls,
        method: str,
        status: str,
        reason: str,
        maps: GraspMaps | None = None,
        timings_s: dict[str, float] | None = None,
    ) -> GraspResult:
        """No candidate, because ``reason``."""
        if status == STATUS_OK:
            raise ValueError("GraspResult.empty: status must say why the result is empty")
        return cls((), method, status, reason, maps, dict(timings_s or {}))

    def as_dict(self) -> dict:
        """``{"grasps": [...], "status", "reason"}`` for ``result.json``."""
        return {
            "grasps": [c.as_dict() for c in self.candidates],
            "status": self.status,
            "reason": self.reason,
        }


def grasp_rotation(x_axis: NDArray[np.float64], up: NDArray[np.float64]) -> NDArray[np.float64]:
    """The grasp frame of §II-D: x along ``x_axis`` projected ⟂ ``up`` (the ground plane),
    z = −up (approach down, orthogonal to the ground), y = z × x (in the ground plane), so
    that z = x × y. Columns [x y z].

    Raises:
        ValueError: ``x_axis`` is (nearly) parallel to ``up``.
    """
    up = up / np.linalg.norm(up)
    x = x_axis - (x_axis @ up) * up
    n = np.linalg.norm(x)
    if n < 1e-9:
        raise ValueError("grasp_rotation: x_axis is parallel to up")
    x = x / n
    z = -up
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def parse_method_chain(method: str) -> tuple[str, ...]:
    """The methods of ``method``: one of :data:`SELECTOR_METHODS`, or a fallback chain of
    :data:`METHODS` joined by ``+`` (``"entropy+mgac"``), each at most once.

    Raises:
        ValueError: an unknown or repeated method, an empty part, or "collar" in a chain.
    """
    if not isinstance(method, str):
        raise ValueError(f"method must be a string, got {type(method).__name__}")
    if method in SELECTOR_METHODS:
        return (method,)
    parts = tuple(method.split(CHAIN_SEPARATOR))
    bad = [p for p in parts if p not in METHODS]
    if len(parts) < 2 or bad or len(set(parts)) != len(parts):
        raise ValueError(
            f"method must be one of {SELECTOR_METHODS} or a chain of distinct methods of "
            f"{METHODS} joined by '{CHAIN_SEPARATOR}' (e.g. 'entropy+mgac'), got {method!r}"
        )
    return parts


def first_grasps(chain: tuple[str, ...], select: Callable[[str], GraspResult]) -> GraspResult:
    """The result of the first method in ``chain`` that found grasps, ``select(method)``
    giving each method's result; a method runs only when every one before it saw cloth but
    found no grasp on it (:attr:`GraspResult.saw_cloth_without_grasp`).

    A chain that ends without grasps returns the first result that saw cloth, its reason
    followed by each later method's ("entropy: …; mgac: …"), so that cloth seen by one
    method is never reported as no cloth because a later one missed it; its ``timings_s``
    hold every step, the later methods' keys prefixed with their name ("mgac/total").
    """
    results: list[GraspResult] = []
    for method in chain:
        result = select(method)
        results.append(result)
        if not result.saw_cloth_without_grasp:
            break
    last = results[-1]
    if len(results) == 1:
        return last
    timings = dict(results[0].timings_s)
    for r in results[1:]:
        timings.update({f"{r.method}/{k}": v for k, v in r.timings_s.items()})
    timings["total"] = sum(r.timings_s.get("total", 0.0) for r in results)
    if not last.is_empty:
        return replace(last, timings_s=timings)
    reason = "; ".join(f"{r.method}: {r.reason}" for r in results)
    return replace(results[0], reason=reason, timings_s=timings)

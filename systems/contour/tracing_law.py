"""Contour tracing motions and chain-code joining: Osawa, Kanou & Yamada 2014, §3.2–3.3.

One tracing cycle per finger-camera image j:

* motion 1 (eq. 1): ^c r = [g_h − g_h^ref, 0, 0]^T drives the grip depth g_h to g_h^ref;
* motion 2 (eq. 2): ^c r = [^c x_m − ^c x_k, ^c y_m − ^c y_k, 0]^T moves along P_k → P_m;
* posture (§3.2): the hand turns about its optical axis z_c so that the contour's tangent is
  perpendicular to Z_h, i.e. parallel to y_c: by β = −(τ + Δ), the chord's tilt τ plus the
  turn Δ the contour is predicted to make over the next step (constant curvature: the turn
  it made from P_k to P_m, ``LocalContour.chord_turn_rad``), so that on a curve the next view
  is centred rather than one step behind; |β| ≤ ``max_turn_rad`` per cycle;
* grip width: g_w > c_th (eq. 3) is checked on the parameters and commanded every cycle.

The cycle's camera motion is the planar rigid motion (turn β about z_c, new origin o in the
old Σ_c) that carries the old P_m onto P_k's column, o = P_m − R(β)·[L_x, ^c y_k], with
L_x = ^c x_k − e + h·(tan τ − tan τ′): e = depth_gain·(g_h − g_h^ref) (motion 1), τ′ = τ + Δ + β
the chord's predicted tilt in the next view, h the distance from P_k to the Z_h axis. (When
the contour misses the Z_h axis, g_h is unknown and L_x aims the predicted contour at
g_h^ref instead.) For an aligned straight edge (τ = Δ = β = 0) o is exactly eq. 1 + eq. 2.
The h-term removes the grip-depth error that the literal eq. 1 + eq. 2 makes in the cycle
after each turn: in our kinematic simulation at the paper's scale the literal law's g_h fell
from 29 to 9 mm on a 40° edge, and on a Ø180 mm circle it swung by up to 14 mm, where this
law stays within 0.2 mm. Either way the motion keeps the paper's connectivity assumption
p_m^{j−1} = p_k^j (§3.3), so the chain codes of consecutive images can simply be concatenated
(``join_chain_codes``). The command is the constant body twist of the finger camera frame
that performs the motion in ``cycle_s`` seconds.

Frames: Σ_c = (x_c, y_c, z_c) = (−y_C, +x_C, +z_C) with C the Drake finger camera frame
(see ``local_image``). Joined contours are drawn in the plane frame D of the first image,
x_D = ^c y (to the right in the image), y_D = ^c x (up, toward the palm): the cloth as the
finger camera sees it, traced clockwise, so convex corners have θ_i > 0 in eq. 4.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from systems.contour.local_image import FREEMAN_STEPS_XY, FingerCameraGeometry, LocalContour


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class TracingParams:
    """Parameters of the tracing motions (§3.2, §4.2)."""

    g_h_ref_m: float = 0.025  # g_h^ref in eq. 1 (§4.2: pinching depth 25 mm)
    grip_width_m: float = 2.0e-3  # g_w in eq. 3 (§4.2: 2 mm)
    cloth_thickness_m: float = 0.89e-3  # c_th in eq. 3 (§4.2: 0.89 mm cloth)
    max_grip_width_m: float = 0.033  # §3.1: the tracing hand's 33 mm open-close stroke
    cycle_s: float = 1.0  # ours: time to execute one motion 1 + motion 2 step
    depth_gain: float = 1.0  # ours: fraction of eq. 1's deviation corrected per cycle
    posture_gain: float = 1.0  # ours: fraction of the tangent misalignment removed per cycle
    max_turn_rad: float = float(np.radians(30.0))  # ours: |β| per cycle at most

    def __post_init__(self) -> None:
        for name in ("g_h_ref_m", "grip_width_m", "cloth_thickness_m", "max_grip_width_m",
                     "cycle_s", "max_turn_rad"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"TracingParams.{name} must be positive, got {v}")
        for name in ("depth_gain", "posture_gain"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and 0 <= v <= 2):
                raise ValueError(f"TracingParams.{name} must be in [0, 2], got {v}")
        if not self.grip_width_m > self.cloth_thickness_m:
            raise ValueError(f"TracingParams.grip_width_m ({self.grip_width_m}) must exceed "
                             f"cloth_thickness_m ({self.cloth_thickness_m}): eq. 3, g_w > c_th")
        if self.grip_width_m > self.max_grip_width_m:
            raise ValueError(f"TracingParams.grip_width_m ({self.grip_width_m}) exceeds the "
                             f"hand's stroke max_grip_width_m ({self.max_grip_width_m})")


@dataclass(frozen=True, eq=False)
class TracingCommand:
    """One cycle's hand command, or a stop with the reason.

    ``r_c`` is the cycle's displacement of the camera origin in Σ_c (eq. 1 + eq. 2 for an
    aligned straight edge), ``turn_rad`` the rotation β about z_c (posture, §3.2). ``V_C`` is the
    constant spatial velocity [ω; v] of the finger camera frame C, expressed in C (Drake's
    ``SpatialVelocity`` order: rad/s, m/s), that performs it in ``cycle_s``.
    """

    ok: bool
    reason: str
    r_c: NDArray[np.float64]  # (3,) m, Σ_c
    turn_rad: float
    V_C: NDArray[np.float64]  # (6,) [ω_C; v_C]
    grip_width_m: float  # g_w (eq. 3)
    grip_depth_error_m: float | None  # g_h − g_h^ref (eq. 1), None if g_h is unknown
    cycle_s: float

    @classmethod
    def stop(cls, reason: str, params: TracingParams) -> TracingCommand:
        """Zero motion, grip width held: the tracer stops and says why."""
        return cls(ok=False, reason=reason, r_c=_frozen(np.zeros(3)), turn_rad=0.0,
                   V_C=_frozen(np.zeros(6)), grip_width_m=params.grip_width_m,
                   grip_depth_error_m=None, cycle_s=params.cycle_s)

    def as_vector(self) -> NDArray[np.float64]:
        """[ω_C (3), v_C (3), g_w] — the ``ContourTracer``'s ``tracing_command`` port."""
        return np.concatenate([self.V_C, [self.grip_width_m]])


def _tilt(d: NDArray) -> float:
    """Direction of a Σ_c vector, from y_c toward x_c."""
    return float(np.arctan2(d[0], d[1]))


def _rot(beta: float) -> NDArray[np.float64]:
    c, s = np.cos(beta), np.sin(beta)
    return np.array([[c, -s], [s, c]])


def se2_body_velocity(turn_rad: float, origin: NDArray, duration_s: float
                      ) -> tuple[float, NDArray[np.float64]]:
    """Constant body twist (ω, v) that moves a planar frame to rotation ``turn_rad`` and
    origin ``origin`` (in the start frame) in ``duration_s``: the SE(2) logarithm."""
    b = float(turn_rad)
    if abs(b) < 1e-6:
        a, c = 1.0 - b * b / 6.0, b / 2.0
    else:
        a, c = np.sin(b) / b, (1.0 - np.cos(b)) / b
    V = np.array([[a, -c], [c, a]])
    return b / duration_s, np.linalg.solve(V, np.asarray(origin, float)) / duration_s


def tracing_command(contour: LocalContour, params: TracingParams | None = None
                    ) -> TracingCommand:
    """The hand command of one tracing cycle from a local contour (eqs. 1–3, §3.2; the
    motion is described in the module docstring). A lost contour gives ``stop``."""
    params = TracingParams() if params is None else params
    if not isinstance(contour, LocalContour):
        raise ValueError(f"contour must be a LocalContour, got {type(contour).__name__}")
    if not contour.ok:
        return TracingCommand.stop(f"lost contour: {contour.reason}", params)
    P_k, P_m = np.asarray(contour.P_k_c, float), np.asarray(contour.P_m_c, float)
    if contour.grip_depth_m is None:
        err, e = None, 0.0  # the contour misses the Z_h axis: g_h is unknown (see below)
    else:
        err = contour.grip_depth_m - params.g_h_ref_m  # eq. 1
        e = params.depth_gain * err
    tau = _tilt(P_m - P_k)  # the chord of eq. 2, from y_c toward x_c
    # Predicted turn of the contour over the next step (constant curvature): the turn it made
    # from P_k to P_m (0 on a straight edge, the step's arc angle on a circle).
    delta = float(contour.chord_turn_rad)
    beta = float(np.clip(-params.posture_gain * (tau + delta), -params.max_turn_rad,
                         params.max_turn_rad))
    # The old P_m lands on P_k's column (p_m^{j-1} = p_k^j, eq. 2) at P_k's height less e
    # (eq. 1), corrected by the change of the chord's height at the Z_h axis from this view
    # (tilt τ) to the next (tilt τ' = τ + Δ + β): zero for an aligned straight edge. When the
    # contour misses the Z_h axis (g_h unknown, e.g. a corner in view), the predicted contour
    # is aimed at the reference depth instead.
    land = P_k - np.array([e, 0.0])
    tau_next = tau + delta + beta
    if max(abs(tau), abs(tau_next)) < np.radians(75.0):
        half = float(contour.grip_point_c[1]) - P_k[1]
        if err is not None:
            land[0] += half * (np.tan(tau) - np.tan(tau_next))
        else:
            land[0] = params.g_h_ref_m - contour.fingertip_offset_m - half * np.tan(tau_next)
    origin = P_m - _rot(beta) @ land
    w, v = se2_body_velocity(beta, origin, params.cycle_s)
    V_C = np.array([0.0, 0.0, w, v[1], -v[0], 0.0])  # Σ_c (a, b, c) → C (b, −a, c)
    return TracingCommand(ok=True, reason="", r_c=_frozen(np.array([*origin, 0.0])),
                          turn_rad=beta, V_C=_frozen(V_C), grip_width_m=params.grip_width_m,
                          grip_depth_error_m=err, cycle_s=params.cycle_s)


def join_chain_codes(contours: Sequence[LocalContour]) -> NDArray[np.uint8]:
    """The chain code from P_k of the first image to P_m of the last, assuming
    p_m^{j−1} = p_k^j (§3.3): the images' P_k → P_m codes, concatenated."""
    if isinstance(contours, LocalContour):
        raise ValueError("contours must be a sequence of LocalContour, got one LocalContour")
    parts = []
    for j, c in enumerate(contours):
        if not isinstance(c, LocalContour):
            raise ValueError(f"contours[{j}] is a {type(c).__name__}, not a LocalContour")
        if not c.ok:
            raise ValueError(f"contours[{j}] is a lost contour ({c.reason}); it cannot be "
                             "joined")
        parts.append(c.segment_chain)
    return np.concatenate(parts).astype(np.uint8) if parts else np.zeros(0, np.uint8)


def segment_headings(contours: Sequence[LocalContour], image_headings_rad: Sequence[float]
                     ) -> NDArray[np.float64]:
    """Per-code headings for ``chain_to_points_m``: image j's camera rotation about z_c
    (relative to the first image) repeated over that image's P_k → P_m codes."""
    h = np.asarray(image_headings_rad, dtype=float).reshape(-1)
    if len(h) != len(contours):
        raise ValueError(f"image_headings_rad has {len(h)} entries for {len(contours)} "
                         "contours")
    return np.repeat(h, [len(c.segment_chain) for c in contours])


def _check_chain(chain: NDArray) -> NDArray[np.intp]:
    c = np.asarray(chain)
    if c.ndim != 1:
        raise ValueError(f"chain must be 1-D, got shape {c.shape}")
    if c.size and (not np.issubdtype(c.dtype, np.integer) or c.min() < 0 or c.max() > 7):
        raise ValueError("chain must hold Freeman codes 0…7")
    return c.astype(np.intp)


def chain_to_pixels(chain: NDArray, start_rc: Sequence[int]) -> NDArray[np.int64]:
    """Pixel coordinates [row, col] of the chain's pixel row, from ``start_rc`` (§3.3)."""
    c = _check_chain(chain)
    start = np.asarray(start_rc, dtype=np.int64).reshape(-1)
    if start.shape != (2,):
        raise ValueError(f"start_rc must be [row, col], got {start_rc!r}")
    steps = FREEMAN_STEPS_XY[c]
    d_rc = np.stack([-steps[:, 1], steps[:, 0]], axis=1)
    return start + np.concatenate([np.zeros((1, 2), np.int64), np.cumsum(d_rc, axis=0)])


def chain_to_points_m(chain: NDArray, camera: FingerCameraGeometry | None = None,
                      start_m: Sequence[float] = (0.0, 0.0),
                      headings_rad: NDArray | None = None) -> NDArray[np.float64]:
    """The chain's points in metres in the plane frame D (x_D = ^c y, y_D = ^c x) of the
    first image, from ``start_m`` (§3.3: "mapping the chain code in the coordinates of pixel
    rows and converting the outcome to real coordinates").

    ``headings_rad`` (one per code, optional) is the camera's rotation about z_c, relative to
    the first image, when that code was imaged; a step seen by a camera turned by H is
    turned by −H in D (D is Σ_c's mirror).
    """
    camera = FingerCameraGeometry() if camera is None else camera
    c = _check_chain(chain)
    start = np.asarray(start_m, dtype=float).reshape(-1)
    if start.shape != (2,) or not np.all(np.isfinite(start)):
        raise ValueError(f"start_m must be a finite [x, y], got {start_m!r}")
    steps = FREEMAN_STEPS_XY[c].astype(float) * [camera.m_per_px_col, camera.m_per_px_row]
    if headings_rad is not None:
        h = np.asarray(headings_rad, dtype=float).reshape(-1)
        if h.shape != c.shape or not np.all(np.isfinite(h)):
            raise ValueError(f"headings_rad must hold one finite angle per code "
                             f"({len(c)}), got shape {h.shape}")
        ch, sh = np.cos(-h), np.sin(-h)
        steps = np.stack([ch * steps[:, 0] - sh * steps[:, 1],
                          sh * steps[:, 0] + ch * steps[:, 1]], axis=1)
    return start + np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])

"""The bumpiness of a path over the clustered depth image D (§3.3, eqs. 1–4).

* eq. 4: ``path(r) = [u(r), v(r)]``, the straight line from the highest region's centroid,
  r the distance from it (here in pixels of D);
* eq. 2: a path of length L is cut into segments of constant length l: m = ⌊L / l⌋;
* eq. 3: ``s_i = D(path(i · l))`` for "i = 0, 1, …, m": the path's start, path(0), is
  sampled too (eqs. 1–2 count m samples from s_1 and leave s_0 open; without it, a path that
  starts at the highest region's border and is off it by its first sample, l further, would
  not count the step down from the region: see ``pick_place.path_origin``);
* eq. 1: ``B_path = Σ_{i=2}^{m} |s_i − s_{i−1}|``.

D is read at the pixel nearest to path(i·l). D is defined on the garment only (§3.2 writes
region medians over the garment's clusters): a sample that falls off the mask (the path's
last sample may land just outside the outline it ends on) is not part of S.
"""

from __future__ import annotations

import math

import numpy as np


def sample_count(length: float, spacing: float) -> int:
    """m = ⌊L / l⌋ (eq. 2)."""
    if not (spacing > 0 and math.isfinite(spacing)):
        raise ValueError(f"the sample spacing l must be positive, got {spacing!r}")
    return math.floor(length / spacing + 1e-9)


def path_points(start: np.ndarray, end: np.ndarray, spacing: float) -> np.ndarray:
    """path(i · l) for i = 1…m (eqs. 2 and 4): (m, 2) points from ``start`` towards ``end``."""
    start = np.asarray(start, dtype=np.float64)
    end = np.asarray(end, dtype=np.float64)
    length = float(np.linalg.norm(end - start))
    m = sample_count(length, spacing)
    if m == 0:
        return np.zeros((0, 2))
    direction = (end - start) / length
    r = spacing * np.arange(1, m + 1)
    return start + r[:, None] * direction


def sample_depth(D: np.ndarray, points_rc: np.ndarray) -> np.ndarray:
    """s_i = D(path(i · l)) (eq. 3) at the nearest pixels, samples off D (NaN, or outside
    the image) left out."""
    if len(points_rc) == 0:
        return np.zeros(0)
    rc = np.rint(points_rc).astype(np.int64)
    inside = ((rc[:, 0] >= 0) & (rc[:, 0] < D.shape[0]) & (rc[:, 1] >= 0)
              & (rc[:, 1] < D.shape[1]))
    s = D[rc[inside, 0], rc[inside, 1]]
    return s[np.isfinite(s)]


def bumpiness(samples: np.ndarray) -> float:
    """B = Σ_{i=2}^{m} |s_i − s_{i−1}| (eq. 1), in the samples' unit."""
    s = np.asarray(samples, dtype=np.float64)
    return float(np.abs(np.diff(s)).sum()) if s.size > 1 else 0.0


def path_bumpiness(D: np.ndarray, start: np.ndarray, end: np.ndarray,
                   spacing: float) -> float:
    """B of the path from ``start`` to ``end`` over D sampled every ``spacing`` (eqs. 1–4),
    from s_0 = D(path(0)), the start itself (eq. 3's i = 0), on."""
    start = np.asarray(start, dtype=np.float64)
    points = np.vstack([start[None], path_points(start, end, spacing)])
    return bumpiness(sample_depth(D, points))

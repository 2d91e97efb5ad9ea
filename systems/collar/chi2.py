"""The χ² extended Gaussian kernel of the refinement layer, §II-C eq. 4:

    K(x, t) = exp(−γ Σ_j (x_j − t_j)² / (x_j + t_j))

(terms with x_j + t_j = 0 are 0), with "γ the inverse of the average of the χ² distance
between the elements on the training set" (the mean over distinct pairs i ≠ j, ours).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.metrics.pairwise import additive_chi2_kernel

FloatArray = NDArray[np.float64]


def _histograms(x: ArrayLike, name: str) -> FloatArray:
    a = np.atleast_2d(np.asarray(x, dtype=np.float64))
    if a.ndim != 2:
        raise ValueError(f"{name} must be an (n, D) array of histograms, got {a.shape}")
    if not np.all(np.isfinite(a)) or (a < 0).any():
        raise ValueError(f"{name} must hold finite non-negative histogram bins")
    return a


def chi2_distances(x: ArrayLike, t: ArrayLike) -> FloatArray:
    """``(n, m)`` χ² distances Σ_j (x_j − t_j)² / (x_j + t_j) between the rows of x and t."""
    X, T = _histograms(x, "x"), _histograms(t, "t")
    if X.shape[1] != T.shape[1]:
        raise ValueError(f"x has {X.shape[1]} bins, t {T.shape[1]}")
    D = additive_chi2_kernel(X, T)  # −χ²; negated and clipped in place (n·m floats once)
    np.negative(D, out=D)
    return np.maximum(D, 0.0, out=D)


def chi2_kernel(x: ArrayLike, t: ArrayLike, gamma: float) -> FloatArray:
    """Eq. 4: ``(n, m)`` kernel values exp(−γ χ²(x_i, t_k))."""
    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma must be a positive finite number, got {gamma!r}")
    K = chi2_distances(x, t)
    K *= -gamma
    return np.exp(K, out=K)


def chi2_gamma(distances: ArrayLike) -> float:
    """γ = 1 / mean χ² distance over the distinct pairs of a square training distance
    matrix.

    Raises:
        ValueError: fewer than two elements, or all of them equal (mean distance 0).
    """
    D = np.asarray(distances, dtype=np.float64)
    if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] < 2:
        raise ValueError(f"distances must be a square matrix of ≥ 2 elements, got {D.shape}")
    n = D.shape[0]
    mean = (D.sum() - np.trace(D)) / (n * (n - 1))
    if not mean > 0:
        raise ValueError("every training histogram is the same: the mean χ² distance is 0")
    return float(1.0 / mean)

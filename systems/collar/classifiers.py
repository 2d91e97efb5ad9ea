"""The two classifiers of the detector, trained with scikit-learn and kept as their learned
arrays only (so a saved model needs no pickle and is applied with numpy):

* §II-B: logistic regression (LIBLINEAR), eq. 1–2, ``p(C1 | x) = 1 / (1 + e^{−(wᵀx + b)})``
  (the paper writes ``e^{wᵀx}``, the sign folded into w), C "adjusted by cross-validation";
* §II-C: the SVM with the χ² extended Gaussian kernel (eq. 4), a precomputed-kernel SVC;
  its score ``f(x) = Σ_i α_i y_i K(s_i, x) + b`` over the support vectors s_i.

Cross-validation folds group the examples by image (all boxes of an image in one fold), so
that a C is not chosen for recognising boxes of images it has already seen; the score is the
average precision, the paper's figure of merit.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV, StratifiedGroupKFold
from sklearn.svm import SVC

from systems.collar.chi2 import chi2_distances, chi2_gamma, chi2_kernel

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LogisticModel:
    """Eq. 1 with learned ``coef`` w (D,) and ``intercept`` b; ``C`` the chosen eq. 2
    regularisation."""

    coef: FloatArray
    intercept: float
    C: float

    def probability(self, X: ArrayLike) -> FloatArray:
        """p(collar | x) of each row of the (n, D) BoF matrix."""
        z = np.asarray(X, dtype=np.float64) @ self.coef + self.intercept
        return 0.5 * (1.0 + np.tanh(0.5 * z))  # = 1 / (1 + e^{−z}), without overflow


@dataclass(frozen=True, eq=False)
class Chi2Svm:
    """The χ²-kernel SVM: ``support_vectors`` (n_sv, D), ``dual_coef`` α_i y_i (n_sv,),
    ``intercept`` b, kernel ``gamma`` γ, and its ``C``."""

    support_vectors: FloatArray
    dual_coef: FloatArray
    intercept: float
    gamma: float
    C: float

    def decision(self, X: ArrayLike) -> FloatArray:
        """f(x) of each row of the (n, D) BoF matrix (> 0: collar)."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        if X.shape[0] == 0:
            return np.zeros(0)
        return chi2_kernel(X, self.support_vectors, self.gamma) @ self.dual_coef + self.intercept


def _folds(y: NDArray[np.int64], groups: NDArray[np.int64], folds: int) -> int:
    """Folds possible with these labels and groups (0: too few for cross-validation)."""
    pos_groups = len(np.unique(groups[y == 1]))
    neg_groups = len(np.unique(groups[y == 0]))
    return min(folds, pos_groups, neg_groups)


def _check_xy(X: ArrayLike, y: ArrayLike, groups: ArrayLike) -> tuple[FloatArray, NDArray, NDArray]:
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y).astype(np.int64)
    groups = np.asarray(groups).astype(np.int64)
    if X.ndim != 2 or y.shape != (X.shape[0],) or groups.shape != y.shape:
        raise ValueError(f"X {X.shape}, y {y.shape} and groups {groups.shape} do not match")
    if set(np.unique(y)) != {0, 1}:
        raise ValueError("training needs both positive (1) and negative (0) examples")
    return X, y, groups


def _grid_search(estimator, Cs, X, y, groups, folds: int, seed: int):
    """The estimator refitted on all data with the C of best cross-validated AP (the middle
    C of the grid when there are too few groups for two folds)."""
    n_splits = _folds(y, groups, folds)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        if n_splits < 2:
            estimator.set_params(C=float(sorted(Cs)[len(Cs) // 2]))
            return estimator.fit(X, y)
        cv = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=seed)
        search = GridSearchCV(estimator, {"C": [float(c) for c in Cs]},
                              scoring="average_precision", cv=cv, refit=True)
        search.fit(X, y, groups=groups)
        return search.best_estimator_


def train_logistic(X: ArrayLike, y: ArrayLike, groups: ArrayLike, Cs: tuple[float, ...],
                   *, folds: int = 5, balanced: bool = True, seed: int = 0) -> LogisticModel:
    """§II-B: liblinear logistic regression on BoF rows ``X``, labels ``y`` ∈ {0, 1}, C from
    ``Cs`` by grouped cross-validation (``groups``: the image of each row).

    Raises:
        ValueError: mismatched shapes or a single class.
    """
    X, y, groups = _check_xy(X, y, groups)
    est = LogisticRegression(solver="liblinear", class_weight="balanced" if balanced else None,
                             max_iter=1000, random_state=seed)
    fitted = _grid_search(est, Cs, X, y, groups, folds, seed)
    return LogisticModel(fitted.coef_[0].astype(np.float64), float(fitted.intercept_[0]),
                         float(fitted.C))


def train_chi2_svm(X: ArrayLike, y: ArrayLike, groups: ArrayLike, Cs: tuple[float, ...],
                   *, folds: int = 5, balanced: bool = True, seed: int = 0) -> Chi2Svm:
    """§II-C: SVM with the χ² kernel (eq. 4) on BoF rows ``X``, γ = 1 / mean training χ²
    distance, C from ``Cs`` by grouped cross-validation.

    Raises:
        ValueError: mismatched shapes, a single class, or identical histograms.
    """
    X, y, groups = _check_xy(X, y, groups)
    K = chi2_distances(X, X)
    gamma = chi2_gamma(K)
    K *= -gamma  # in place: the n × n distances become the kernel (eq. 4) without a copy
    np.exp(K, out=K)
    est = SVC(kernel="precomputed", class_weight="balanced" if balanced else None,
              random_state=seed)
    fitted = _grid_search(est, Cs, K, y, groups, folds, seed)
    if list(fitted.classes_) != [0, 1]:
        raise RuntimeError(f"unexpected SVC classes {fitted.classes_}")
    return Chi2Svm(X[fitted.support_].copy(), fitted.dual_coef_[0].astype(np.float64),
                   float(fitted.intercept_[0]), gamma, float(fitted.C))

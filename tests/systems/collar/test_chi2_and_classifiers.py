"""The χ² extended Gaussian kernel (Ramisa §II-C eq. 4) against hand-computed values, and the
classifiers' exported arrays against scikit-learn's own predictions."""

import math

import numpy as np
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.svm import SVC

from systems.collar import chi2 as mut
from systems.collar.classifiers import train_chi2_svm, train_logistic

X = np.array([[0.5, 0.5, 0.0], [1.0, 0.0, 0.0]])
T = np.array([[0.25, 0.25, 0.5], [0.5, 0.5, 0.0]])


def test_chi2_distance_hand_computed():
    D = mut.chi2_distances(X, T)
    # x0 vs t0: 2 · (0.25² / 0.75) + 0.5² / 0.5 = 1/6 + 1/2; the empty-bin pairs add 0
    assert D[0, 0] == pytest.approx(2 * 0.0625 / 0.75 + 0.5)
    assert D[0, 1] == pytest.approx(0.0)
    # x1 vs t0: 0.75² / 1.25 + 0.25² / 0.25 + 0.5² / 0.5
    assert D[1, 0] == pytest.approx(0.5625 / 1.25 + 0.25 + 0.5)
    # x1 vs t1: 0.5² / 1.5 + 0.5² / 0.5, bin 3 is 0 + 0
    assert D[1, 1] == pytest.approx(0.25 / 1.5 + 0.5)


def test_chi2_kernel_is_exp_minus_gamma_chi2():
    K = mut.chi2_kernel(X, T, gamma=2.0)
    assert K[0, 0] == pytest.approx(math.exp(-2.0 * (2 * 0.0625 / 0.75 + 0.5)))
    assert K[0, 1] == pytest.approx(1.0)
    assert K[1, 1] == pytest.approx(math.exp(-2.0 * (0.25 / 1.5 + 0.5)))


def test_gamma_is_inverse_mean_distance_over_distinct_pairs():
    H = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    D = mut.chi2_distances(H, H)
    # d(0,1) = 1 + 1 = 2; d(0,2) = 0.25/1.5 + 0.25/0.5 = 2/3; d(1,2) = 2/3
    assert D[0, 1] == pytest.approx(2.0) and D[0, 2] == pytest.approx(2 / 3)
    assert mut.chi2_gamma(D) == pytest.approx(1.0 / ((2.0 + 2 / 3 + 2 / 3) / 3))


def test_bad_histograms_refused():
    with pytest.raises(ValueError, match="non-negative"):
        mut.chi2_distances([[-0.1, 1.1]], [[0.5, 0.5]])
    with pytest.raises(ValueError, match="bins"):
        mut.chi2_distances([[0.5, 0.5]], [[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="same"):
        mut.chi2_gamma(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="gamma"):
        mut.chi2_kernel(X, T, gamma=0.0)


def _toy(rng, n=120, d=10):
    """Positives concentrate on the first bins, negatives on the last."""
    y = (np.arange(n) % 3 == 0).astype(int)
    a = rng.gamma(1.0, size=(n, d)) + np.where(y[:, None] == 1, np.linspace(2, 0, d),
                                               np.linspace(0, 2, d))
    return a / a.sum(axis=1, keepdims=True), y, np.arange(n) // 4


def test_exported_svm_reproduces_sklearn():
    rng = np.random.default_rng(3)
    Xtr, y, groups = _toy(rng)
    Xte = _toy(rng, 30)[0]
    svm = train_chi2_svm(Xtr, y, groups, (1.0,), folds=3, seed=0)
    ref = SVC(kernel="precomputed", C=1.0, class_weight="balanced")
    ref.fit(mut.chi2_kernel(Xtr, Xtr, svm.gamma), y)
    expected = ref.decision_function(mut.chi2_kernel(Xte, Xtr, svm.gamma))
    assert np.allclose(svm.decision(Xte), expected, atol=1e-9)
    assert svm.gamma == pytest.approx(mut.chi2_gamma(mut.chi2_distances(Xtr, Xtr)))
    assert (svm.decision(Xte) > 0).mean() > 0.2  # it does separate the classes
    assert ((svm.decision(Xtr) > 0) == (y == 1)).mean() > 0.9


def test_exported_logistic_reproduces_sklearn_and_cv_picks_a_grid_c():
    rng = np.random.default_rng(4)
    Xtr, y, groups = _toy(rng)
    Xte = _toy(rng, 30)[0]
    lr = train_logistic(Xtr, y, groups, (1.0, 100.0, 10000.0), folds=3, seed=0)
    assert lr.C in (1.0, 100.0, 10000.0)
    ref = LogisticRegression(solver="liblinear", C=lr.C, class_weight="balanced",
                             max_iter=1000).fit(Xtr, y)
    assert np.allclose(lr.probability(Xte), ref.predict_proba(Xte)[:, 1], atol=1e-9)
    with pytest.raises(ValueError, match="both"):
        train_logistic(Xtr, np.ones_like(y), groups, (1.0,))

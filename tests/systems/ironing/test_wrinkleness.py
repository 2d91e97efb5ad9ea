"""Wrinkleness (eq. 11) and the Jaccard similarity index (eq. 10)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis.extra.numpy import arrays

import systems.ironing.wrinkleness as mut


def test_wrinkleness_is_the_wrinkle_fraction_of_the_garment():
    g = np.zeros((10, 10), bool)
    g[:, :5] = True  # 50 garment pixels
    w = np.zeros_like(g)
    w[0, :8] = True  # 5 on the garment, 3 outside it
    assert mut.wrinkleness(w, g) == pytest.approx(5 / 50)
    assert mut.wrinkleness(np.zeros_like(g), g) == 0.0
    assert mut.wrinkleness(g, g) == 1.0
    with pytest.raises(ValueError, match="empty garment"):
        mut.wrinkleness(w, np.zeros_like(g))
    with pytest.raises(ValueError, match="shape"):
        mut.wrinkleness(w, g[:5])


@settings(max_examples=50, deadline=None)
@given(a=arrays(bool, (6, 7)), b=arrays(bool, (6, 7)))
def test_jaccard_index_properties(a, b):
    j = mut.jaccard_index(a, b)
    assert 0.0 <= j <= 1.0
    assert j == mut.jaccard_index(b, a)
    assert mut.jaccard_index(a, a) == 1.0
    if (a | b).any():
        assert j == pytest.approx((a & b).sum() / (a | b).sum())
    if not (a & b).any() and (a | b).any():
        assert j == 0.0

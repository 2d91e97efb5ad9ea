"""Wrinkleness (eq. 11) and the Jaccard similarity index (eq. 10) of §5.2.

    wrinkleness = Σ_{x∈G} wrinkle(x) / |G|                                    (eq. 11)
    JSI(A, B) = |A ∩ B| / |A ∪ B|                                             (eq. 10)

G is the garment: here the pixels of the processed garment mask (the projection's points
after the closing of §4.1, so the outer border that the closing removes counts neither in
G nor as wrinkle), and wrinkle(x) is eq. 8.
"""

from __future__ import annotations

import numpy as np


def wrinkleness(wrinkle_mask: np.ndarray, garment_mask: np.ndarray) -> float:
    """Eq. 11: the fraction of garment pixels that are wrinkle pixels (eq. 8).

    Wrinkle pixels outside the garment mask are not counted. ValueError when the garment
    is empty (|G| = 0: eq. 11 is undefined) or the shapes differ.
    """
    w = np.asarray(wrinkle_mask, dtype=bool)
    g = np.asarray(garment_mask, dtype=bool)
    if w.shape != g.shape:
        raise ValueError(f"wrinkle mask {w.shape} and garment mask {g.shape} differ in shape")
    n_g = int(g.sum())
    if n_g == 0:
        raise ValueError("wrinkleness (eq. 11) is undefined for an empty garment (|G| = 0)")
    return float((w & g).sum()) / n_g


def jaccard_index(a: np.ndarray, b: np.ndarray) -> float:
    """Eq. 10: |A ∩ B| / |A ∪ B| of two masks of one shape; 1.0 when both are empty."""
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise ValueError(f"masks differ in shape: {a.shape} vs {b.shape}")
    union = int((a | b).sum())
    return 1.0 if union == 0 else float((a & b).sum()) / union

"""Visual vocabularies, §II-A: "both types of features are quantized using visual
vocabularies learned with K-Means from a large training database of descriptors".

k-means runs on one thread (``threadpoolctl``, scikit-learn's own dependency): on a busy
2-core machine its OpenMP threads made it 20× slower than one thread.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from sklearn.cluster import KMeans
from threadpoolctl import threadpool_limits


def learn_vocabulary(descriptors: NDArray[np.floating], size: int, rng: np.random.Generator,
                     *, sample_size: int = 50_000, n_init: int = 2) -> NDArray[np.float32]:
    """``size`` k-means centres (the visual words) of the (N, D) descriptors; at most
    ``sample_size`` of them, drawn with ``rng``, enter the clustering.

    Raises:
        ValueError: fewer distinct descriptors than words.
    """
    X = np.asarray(descriptors, dtype=np.float32)
    if X.ndim != 2 or X.shape[0] == 0:
        raise ValueError(f"descriptors must be a non-empty (N, D) array, got {X.shape}")
    if len(X) > sample_size:
        X = X[rng.choice(len(X), size=sample_size, replace=False)]
    distinct = len(np.unique(X, axis=0))
    if distinct < size:
        raise ValueError(f"a vocabulary of {size} words needs at least {size} distinct "
                         f"descriptors, the training images give {distinct}")
    km = KMeans(n_clusters=size, n_init=n_init, random_state=int(rng.integers(2**31 - 1)))
    with threadpool_limits(1):
        km.fit(X)
    return km.cluster_centers_.astype(np.float32)


def assign_words(descriptors: NDArray[np.floating], vocabulary: NDArray[np.floating],
                 valid: NDArray[np.bool_] | None = None) -> NDArray[np.int64]:
    """Index of the nearest word (Euclidean) of each descriptor; −1 where ``valid`` is
    False."""
    X = np.asarray(descriptors, dtype=np.float32)
    V = np.asarray(vocabulary, dtype=np.float32)
    if X.ndim != 2 or V.ndim != 2 or X.shape[1] != V.shape[1]:
        raise ValueError(f"descriptors {X.shape} and vocabulary {V.shape} must be (N, D) and "
                         "(K, D)")
    words = np.full(len(X), -1, dtype=np.int64)
    if len(X) == 0:
        return words
    # ‖x − v‖² = ‖x‖² − 2 x·v + ‖v‖²; ‖x‖² is the same for every word.
    d2 = (V * V).sum(axis=1)[None, :] - 2.0 * (X @ V.T)
    words[:] = np.argmin(d2, axis=1)
    if valid is not None:
        words[~np.asarray(valid, dtype=bool)] = -1
    return words

"""Bag-of-Features over boxes by integral images (§II-A) against direct counting; boxes,
Jaccard (eq. 3), negatives (§II-B), peaks, refinement windows (§II-C)."""

import numpy as np
import pytest

from systems.collar import bof as mut
from systems.collar.boxes import as_box_array, box_centered, jaccard, jaccard_matrix
from systems.collar.features import ImageWords
from systems.collar.grid import dense_grid
from systems.collar.params import FeatureParams
from systems.collar.sampling import sample_negative_boxes
from systems.collar.windows import (
    local_peaks,
    non_max_suppression,
    probability_map,
    refinement_windows,
    sliding_windows,
    window_shapes,
)

P = FeatureParams(grid_step_px=6, patch_px=24)


def _random_words(rng, grid, K):
    words = rng.integers(-1, K, size=grid.shape)  # −1: no word (off the cloth, no depth)
    return words


def _direct_counts(words, grid, box, K):
    r0, r1, c0, c1 = box
    counts = np.zeros(K, int)
    for i, r in enumerate(grid.rows):
        for j, c in enumerate(grid.cols):
            if r0 <= r < r1 and c0 <= c < c1 and words[i, j] >= 0:
                counts[words[i, j]] += 1
    return counts


def test_integral_image_counts_equal_direct_counting():
    rng = np.random.default_rng(0)
    grid = dense_grid((97, 131), P)
    K = 7
    words = _random_words(rng, grid, K)
    integral = mut.word_integral_images(words, K)
    boxes = []
    for _ in range(300):  # random boxes, many reaching past the grid or the image
        r0, c0 = rng.integers(-20, 110), rng.integers(-20, 140)
        boxes.append((r0, r0 + rng.integers(1, 70), c0, c0 + rng.integers(1, 90)))
    boxes += [(0, 97, 0, 131), (grid.rows[2], grid.rows[2] + 1, 0, 131),  # one grid row
              (grid.rows[2] + 1, grid.rows[3], 0, 131)]  # between two grid rows: none
    counts = mut.box_word_counts(integral, grid.index_ranges(np.array(boxes)))
    direct = np.array([_direct_counts(words, grid, b, K) for b in boxes])
    assert np.array_equal(counts, direct)
    assert counts[-3].sum() == (words >= 0).sum() and counts[-1].sum() == 0
    assert counts[-2].sum() == (words[2] >= 0).sum()


def test_box_vectors_normalise_each_vocabulary():
    rng = np.random.default_rng(1)
    grid = dense_grid((97, 131), P)
    ws, wg = _random_words(rng, grid, 5), _random_words(rng, grid, 3)
    iw = ImageWords(grid, ("sift", "gdh"), {"sift": mut.word_integral_images(ws, 5),
                                            "gdh": mut.word_integral_images(wg, 3)})
    box = (10, 60, 20, 90)
    X, total = iw.box_vectors(np.array([box]))
    cs, cg = _direct_counts(ws, grid, box, 5), _direct_counts(wg, grid, box, 3)
    assert total[0] == cs.sum() + cg.sum()
    assert np.allclose(X[0], np.concatenate([0.5 * cs / cs.sum(), 0.5 * cg / cg.sum()]))
    assert iw.dim == 8
    assert np.array_equal(mut.l1_normalise(np.zeros((1, 3))), np.zeros((1, 3)))


def test_jaccard_eq3():
    assert jaccard((0, 10, 0, 10), (0, 10, 0, 10)) == 1.0
    assert jaccard((0, 10, 0, 10), (0, 10, 5, 15)) == pytest.approx(50 / 150)
    assert jaccard((0, 10, 0, 10), (10, 20, 0, 10)) == 0.0
    assert jaccard_matrix(np.zeros((0, 4)), [(0, 1, 0, 1)]).shape == (0, 1)
    with pytest.raises(ValueError, match=r"boxes\[1\]"):
        as_box_array([(0, 5, 0, 5), (5, 5, 0, 5)])
    assert box_centered((20.0, 30.0), (11, 7)) == (15, 26, 27, 34)


def test_negatives_respect_jaccard_and_mask():
    rng = np.random.default_rng(2)
    gt = np.array([[40, 70, 50, 100]])
    sizes = np.array([[30, 50], [50, 30]])
    mask = np.zeros((120, 160), bool)
    mask[:, 20:] = True
    negs = sample_negative_boxes(gt, (120, 160), sizes, 60, rng, max_jaccard=0.5,
                                 near_fraction=0.5, mask=mask)
    assert len(negs) == 60
    J = jaccard_matrix(negs, gt)[:, 0]
    assert J.max() <= 0.5
    assert (J[:30] > 0.1).all()  # the near ones overlap the collar
    assert (negs[:, 0] >= 0).all() and (negs[:, 1] <= 120).all() and (negs[:, 3] <= 160).all()
    centre_cols = (negs[:, 2] + negs[:, 3] - 1) // 2
    assert (centre_cols >= 20).all()


def test_window_shapes_peaks_refinement_and_nms():
    rng = np.random.default_rng(3)
    boxes = [(0, 30, 0, 50)] * 3 + [(0, 50, 0, 30)] * 2
    assert window_shapes(boxes, 6, rng).tolist() == [[30, 50], [50, 30]]
    many = [(0, h, 0, w) for h, w in rng.integers(20, 60, size=(40, 2))]
    assert len(window_shapes(many, 4, rng)) == 4

    grid = dense_grid((120, 160), P)
    wboxes, centre, shape = sliding_windows(grid, [[30, 50], [50, 30]])
    assert ((wboxes[:, 1] - wboxes[:, 0]) == np.where(shape == 0, 30, 50)).all()
    assert (wboxes[:, 0] >= 0).all() and (wboxes[:, 3] <= 160).all()
    # two bumps in the probability, the higher one first, and nothing within the distance
    pts = grid.points_rc()
    prob = (np.exp(-((pts[centre, 0] - 40) ** 2 + (pts[centre, 1] - 50) ** 2) / 200.0)
            + 0.6 * np.exp(-((pts[centre, 0] - 80) ** 2 + (pts[centre, 1] - 110) ** 2) / 200.0))
    pmap = probability_map(grid, centre, prob)
    peaks = local_peaks(pmap, grid, min_distance_px=24, max_peaks=5)
    rc = [(grid.rows[i], grid.cols[j]) for i, j in peaks]
    assert np.hypot(rc[0][0] - 40, rc[0][1] - 50) < 5
    assert np.hypot(rc[1][0] - 80, rc[1][1] - 110) < 5
    assert len(local_peaks(pmap, grid, min_distance_px=24, max_peaks=5, min_value=0.7)) == 1

    cand = refinement_windows((60.0, 80.0), [[30, 50]], 0.25, 1, (120, 160))
    assert len(cand) == 9 and box_centered((60.0, 80.0), (30, 50)) in map(tuple, cand)
    assert {tuple(b) for b in cand} == {box_centered((60.0 + 7.5 * a, 80.0 + 12.5 * b), (30, 50))
                                        for a in (-1, 0, 1) for b in (-1, 0, 1)}
    # about a peak at the corner the windows are moved inside the image, not lost
    corner = refinement_windows((2.0, 3.0), [[30, 50], [200, 10]], 0.25, 1, (120, 160))
    assert len(corner) >= 1 and (corner[:, 0] >= 0).all() and (corner[:, 2] >= 0).all()
    assert ((corner[:, 1] - corner[:, 0]) == 30).all()  # the 200-px window cannot fit
    keep = non_max_suppression([(0, 10, 0, 10), (0, 10, 1, 11), (50, 60, 0, 10)],
                               [0.5, 0.9, 0.1], 0.5)
    assert keep.tolist() == [1, 2]

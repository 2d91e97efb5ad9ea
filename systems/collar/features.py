"""One image's features for the detector: dense descriptors (§II-A) → visual words →
per-word integral images → the BoF vector of any box.

The feature set ("sift", "gdh" or "both") picks the vocabularies; with "both" a box's vector
is the two BoF histograms side by side, each a distribution (sum 1) scaled by ½, so that
the two feature types weigh the same whatever their vocabulary sizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from systems.collar.bof import box_word_counts, l1_normalise, word_integral_images
from systems.collar.gdh import dense_gdh
from systems.collar.grid import DenseGrid, dense_grid
from systems.collar.params import FeatureParams
from systems.collar.sift import dense_sift
from systems.collar.vocabulary import assign_words

KINDS = ("sift", "gdh")


def feature_kinds(feature_set: str) -> tuple[str, ...]:
    """("sift",), ("gdh",) or ("sift", "gdh") for "both"."""
    if feature_set == "both":
        return KINDS
    if feature_set in KINDS:
        return (feature_set,)
    raise ValueError(f"feature_set must be 'sift', 'gdh' or 'both', got {feature_set!r}")


@dataclass(frozen=True, eq=False)
class Descriptors:
    """Dense descriptors of one image: the grid, and per kind the (N, D) descriptors and
    their (N,) validity (False off the cloth mask, or where GDH has no depth)."""

    grid: DenseGrid
    descriptors: dict[str, NDArray[np.float32]]
    valid: dict[str, NDArray[np.bool_]]


def compute_descriptors(rgb: NDArray[np.uint8], depth: NDArray[np.float64],
                        params: FeatureParams, kinds: tuple[str, ...],
                        mask: NDArray[np.bool_] | None = None) -> Descriptors:
    """Dense SIFT and/or GDH at every grid point of a checked image pair (see
    :mod:`systems.collar.inputs`)."""
    grid = dense_grid(rgb.shape[:2], params)
    on_cloth = np.ones(grid.size, bool)
    if mask is not None and grid.size:
        pts = grid.points_rc()
        on_cloth = mask[pts[:, 0], pts[:, 1]]
    desc: dict[str, NDArray[np.float32]] = {}
    valid: dict[str, NDArray[np.bool_]] = {}
    for kind in kinds:
        if kind == "sift":
            desc[kind] = dense_sift(rgb, grid, params)
            valid[kind] = on_cloth.copy()
        elif kind == "gdh":
            desc[kind], ok = dense_gdh(depth, grid, params)
            valid[kind] = ok & on_cloth
        else:
            raise ValueError(f"unknown feature kind {kind!r}")
    return Descriptors(grid, desc, valid)


def reuse_descriptors(descriptors: Descriptors, image_hw: tuple[int, int],
                      params: FeatureParams, kinds: tuple[str, ...]) -> Descriptors:
    """Precomputed descriptors (e.g. cached across models that share ``params``) checked
    against an image of ``image_hw`` and cut to ``kinds``.

    Raises:
        ValueError: another grid than ``params`` gives for the image, or a kind missing.
    """
    grid = dense_grid(image_hw, params)
    g = descriptors.grid
    if (g.image_hw != grid.image_hw or g.step != grid.step
            or not np.array_equal(g.rows, grid.rows) or not np.array_equal(g.cols, grid.cols)):
        raise ValueError(f"descriptors were computed on another grid (image {g.image_hw}, "
                         f"step {g.step}) than this image's {grid.image_hw}, step {grid.step}")
    missing = [k for k in kinds if k not in descriptors.descriptors]
    if missing:
        raise ValueError(f"descriptors lack the kind(s) {missing}")
    for k in kinds:
        if len(descriptors.descriptors[k]) != grid.size or len(descriptors.valid[k]) != grid.size:
            raise ValueError(f"descriptors[{k!r}] has {len(descriptors.descriptors[k])} rows, "
                             f"the grid {grid.size} points")
    return Descriptors(g, {k: descriptors.descriptors[k] for k in kinds},
                       {k: descriptors.valid[k] for k in kinds})


@dataclass(frozen=True, eq=False)
class ImageWords:
    """Visual words of one image, as per-kind integral images over its grid (see
    :mod:`systems.collar.bof`); ``kinds`` in vector order."""

    grid: DenseGrid
    kinds: tuple[str, ...]
    integrals: dict[str, NDArray[np.int32]]

    @property
    def dim(self) -> int:
        """Length of a box's BoF vector (the vocabulary sizes summed)."""
        return sum(self.integrals[k].shape[0] for k in self.kinds)

    def box_vectors(self, boxes: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """The (n, D) BoF vectors of an (n, 4) box array and the (n,) number of words
        (all kinds) inside each box."""
        ranges = self.grid.index_ranges(boxes)
        parts, total = [], np.zeros(len(ranges), np.int64)
        scale = 1.0 / len(self.kinds)
        for kind in self.kinds:
            counts = box_word_counts(self.integrals[kind], ranges)
            total += counts.sum(axis=1)
            parts.append(scale * l1_normalise(counts))
        return np.concatenate(parts, axis=1), total


def image_words(descriptors: Descriptors,
                vocabularies: dict[str, NDArray[np.float32]]) -> ImageWords:
    """Quantises each kind's descriptors with its vocabulary (§II-A) into integral images."""
    kinds = tuple(k for k in KINDS if k in descriptors.descriptors)
    gh, gw = descriptors.grid.shape
    integrals = {}
    for kind in kinds:
        vocab = vocabularies[kind]
        words = assign_words(descriptors.descriptors[kind], vocab, descriptors.valid[kind])
        integrals[kind] = word_integral_images(words.reshape(gh, gw), vocab.shape[0])
    return ImageWords(descriptors.grid, kinds, integrals)

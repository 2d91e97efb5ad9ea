"""Collar detection for informed grasping of wrinkled polo shirts: Ramisa, Alenyà,
Moreno-Noguer and Torras 2012 (``../shared/papers/ramisa2012_collar_bof_wrinkledness.md``).

* §II-A features: dense SIFT (:mod:`~systems.collar.sift`) and the Geodesic-Depth Histogram
  (:mod:`~systems.collar.gdh`, fast marching in :mod:`~systems.collar.geodesic`) on a dense
  grid (:mod:`~systems.collar.grid`), k-means vocabularies (:mod:`~systems.collar.vocabulary`),
  Bag-of-Features over boxes by per-word integral images (:mod:`~systems.collar.bof`);
* §II-B logistic regression over sliding windows → probability map → peaks
  (:mod:`~systems.collar.classifiers`, :mod:`~systems.collar.windows`), negatives with
  Jaccard ≤ 0.5 (:mod:`~systems.collar.sampling`, :mod:`~systems.collar.boxes`);
* §II-C χ² extended Gaussian kernel SVM refinement (:mod:`~systems.collar.chi2`);
* §II-D the most wrinkled point of the best window (:mod:`~systems.collar.grasp_point`,
  reusing :mod:`systems.grasp.wrinkledness`);
* :func:`train_collar_detector` → :class:`CollarModel` (:func:`save_model` /
  :func:`load_model`, npz + JSON, no pickle) → :class:`CollarDetector`.
"""

from systems.collar.boxes import Box, jaccard, jaccard_matrix
from systems.collar.detector import CollarDetector, Detection, DetectionResult
from systems.collar.grasp_point import CollarGraspPoint
from systems.collar.model import CollarModel, CollarModelError, load_model, save_model
from systems.collar.params import (
    FEATURE_SETS,
    CollarParams,
    DetectionParams,
    FeatureParams,
    TrainingParams,
)
from systems.collar.train import CollarSample, train_collar_detector

__all__ = [
    "FEATURE_SETS",
    "Box",
    "CollarDetector",
    "CollarGraspPoint",
    "CollarModel",
    "CollarModelError",
    "CollarParams",
    "CollarSample",
    "Detection",
    "DetectionParams",
    "DetectionResult",
    "FeatureParams",
    "TrainingParams",
    "jaccard",
    "jaccard_matrix",
    "load_model",
    "save_model",
    "train_collar_detector",
]

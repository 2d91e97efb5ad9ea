"""Collar-detector figures (issue #10) as Ramisa et al. 2012 §III measures them (Figs. 4–5):
train on 70 % of the blue polo, test on the other 30 %, on "others" and on "mixed"; 10
complete runs (training and testing, the negatives and vocabularies re-sampled) per feature
set (SIFT, GDH, both) and vocabulary size; precision–recall and average precision; the top-1
… top-5 true-positive rates (a hit: the grasp point inside an annotated collar box); the
average precision without the χ² layer (Fig. 4d); a random-window baseline; detection time.

* ``data``: renders the dataset (``laundry dataset collars``) with the paper's subset sizes
  (117 blue polo, 48 others, 29 mixed) into ``--data`` (resumes an interrupted render).
* ``runs``: for each ``--configs`` entry and run ``--start-run`` … ``+ --runs − 1``, trains
  and tests; each (config, run) record is appended to
  ``benchmarks/results/collars_runs{--file-tag}.json`` as it finishes, and finished ones are
  skipped, so the work can be split over processes and resumed. ``--extra-train DIR`` adds
  the blue polo images of another dataset folder (rendered with another seed) to every
  run's training set; the test images stay the split's. The dense descriptors
  (SIFT + GDH, the slow part) do not depend on the run or configuration: they are computed
  once per image and cached in ``DATA/.descriptors/``.
* ``summary``: merges the run files into ``benchmarks/results/collars.json`` and draws
  ``collars_pr_{subset}.png`` (mean PR curves, marker size = share of runs reaching that
  recall, as in Fig. 4), ``collars_no_chi2.png`` (Fig. 4d) and ``collars_topk.png``
  (Fig. 5's stacked top-1…5 rates), and prints the table. Without a subcommand: the summary
  of the saved results.

Matching: detections of all test images of a subset, sorted by score; a detection is a true
positive when its grasp point lies inside an annotated box of its image not matched yet
(each collar counts once); precision = TP / detections so far, recall = matched collars / all
collars; AP is the area under the interpolated (monotone) PR curve (PASCAL VOC, all points).
The top-k rate at rank k is the share of test images whose k-th window is a hit (images with
at least one annotated collar); "top_k_cumulative" the share with a hit in the first k.

    .venv/bin/python benchmarks/collars.py data
    .venv/bin/python benchmarks/collars.py runs --configs sift:128,gdh:32,both:128:32 --runs 10
    .venv/bin/python benchmarks/collars.py runs --configs sift:64,both:64:16 --file-tag b
    .venv/bin/python benchmarks/collars.py summary
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
import warnings
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

from diagrams.collar_dataset import (
    SUBSETS,
    CollarScenes,
    DatasetImage,
    dataset_focal_px,
    generate_subset,
    load_collar_dataset,
)
from systems.collar import (
    CollarDetector,
    CollarParams,
    FeatureParams,
    TrainingParams,
    train_collar_detector,
)
from systems.collar.cloth_mask import ClothMaskParams, segment_cloth
from systems.collar.features import Descriptors, compute_descriptors
from systems.collar.grid import dense_grid
from systems.collar.inputs import check_depth
from systems.collar.windows import window_shapes

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DEFAULT_DATA = ROOT / "out" / "datasets" / "collars"
PAPER_SIZES = {"blue_polo": 117, "others": 48, "mixed": 29}  # §III
PAPER_TOP1 = {"blue_polo": 0.70, "others": 0.60, "mixed": 0.30}  # Fig. 5, first choice
AIM_TOP1 = {"blue_polo": 0.85, "others": 0.75, "mixed": 0.50}  # ARCHITECTURE §12
DEFAULT_CONFIGS = "sift:128,gdh:32,both:128:32,sift:64,gdh:16,both:64:16"
TRAIN_SHARE = 0.7
SPLIT_SEED = 0  # "the training set is used consistently for all experiments"
TOP_K = 5
SEGMENTED = "segmented"  # the --cloth-mask mode of the station's own segmentation
RECALL_GRID = np.linspace(0.0, 1.0, 51)


# --- configurations and the split ---------------------------------------------------------


def parse_config(text: str) -> dict:
    """"sift:128", "gdh:32" or "both:128:32" → {name, feature_set, sift_words, gdh_words}."""
    parts = text.strip().split(":")
    fs = parts[0]
    try:
        if fs == "sift" and len(parts) == 2:
            sift, gdh = int(parts[1]), 32
        elif fs == "gdh" and len(parts) == 2:
            sift, gdh = 128, int(parts[1])
        elif fs == "both" and len(parts) == 3:
            sift, gdh = int(parts[1]), int(parts[2])
        else:
            raise ValueError
    except ValueError:
        raise ValueError(f"config {text!r}: expected sift:K, gdh:K or both:K_SIFT:K_GDH") from None
    name = {"sift": f"sift_k{sift}", "gdh": f"gdh_k{gdh}", "both": f"both_k{sift}_k{gdh}"}[fs]
    return {"name": name, "feature_set": fs, "sift_words": sift, "gdh_words": gdh}


def split_blue_polo(images: list[DatasetImage]) -> tuple[list[DatasetImage], list[DatasetImage]]:
    """The fixed 70 / 30 split of the blue polo's images (same for every run and config)."""
    order = np.random.default_rng(SPLIT_SEED).permutation(len(images))
    n = round(TRAIN_SHARE * len(images))
    train = sorted((images[k] for k in order[:n]), key=lambda im: im.index)
    test = sorted((images[k] for k in order[n:]), key=lambda im: im.index)
    return train, test


# --- the descriptor cache -----------------------------------------------------------------


MASKS = (False, True, SEGMENTED)  # no mask, the dataset's label masks, the segmentation


class DescriptorCache:
    """SIFT + GDH descriptors of every dataset image, computed once (float16 on disk), with
    the cloth mask ``cloth_mask`` (one of ``MASKS``)."""

    def __init__(self, folder: Path, features: FeatureParams, cloth_mask: bool | str) -> None:
        if cloth_mask not in MASKS:
            raise ValueError(f"cloth_mask must be one of {MASKS}, got {cloth_mask!r}")
        what = {"features": asdict(features), "mask": cloth_mask}
        if cloth_mask == SEGMENTED:
            what["segmentation"] = asdict(ClothMaskParams())
        key = json.dumps(what, sort_keys=True)
        self.folder = folder / hashlib.sha256(key.encode()).hexdigest()[:12]
        self.folder.mkdir(parents=True, exist_ok=True)
        self.features, self.cloth_mask = features, cloth_mask
        self.seconds: dict[tuple[str, int], float] = {}
        self._masks: dict[tuple[str, int], np.ndarray] = {}

    def mask(self, image: DatasetImage) -> np.ndarray | None:
        """The image's cloth mask in this cache's mode: None, the labels', or segmented
        from the image (``systems.collar.cloth_mask``, what the station does)."""
        if not self.cloth_mask:
            return None
        if self.cloth_mask is True:
            return image.cloth_mask()
        key = (image.subset, image.index)
        if key not in self._masks:
            self._masks[key] = segment_cloth(image.rgb(), image.depth_m(), image.intrinsics,
                                             image.X_WC).mask
        return self._masks[key]

    def get(self, image: DatasetImage) -> Descriptors:
        path = self.folder / f"{image.subset}_{image.index:04d}.npz"
        rgb = image.rgb()
        grid = dense_grid(rgb.shape[:2], self.features)
        if path.is_file():
            with np.load(path, allow_pickle=False) as f:
                self.seconds[(image.subset, image.index)] = float(f["seconds"])
                return Descriptors(grid, {k: f[k].astype(np.float32) for k in ("sift", "gdh")},
                                   {k: f[f"valid_{k}"] for k in ("sift", "gdh")})
        t0 = time.perf_counter()
        depth = check_depth(image.depth_m(), rgb.shape[:2])
        d = compute_descriptors(rgb, depth, self.features, ("sift", "gdh"), self.mask(image))
        seconds = time.perf_counter() - t0
        np.savez(path, seconds=seconds, **{k: d.descriptors[k].astype(np.float16)
                                          for k in ("sift", "gdh")},
                 **{f"valid_{k}": d.valid[k] for k in ("sift", "gdh")})
        self.seconds[(image.subset, image.index)] = seconds
        return Descriptors(grid, {k: d.descriptors[k].astype(np.float16).astype(np.float32)
                                  for k in ("sift", "gdh")}, d.valid)


# --- scoring ------------------------------------------------------------------------------


def inside(point_rc, box) -> bool:
    r, c = point_rc
    return box[0] <= r < box[1] and box[2] <= c < box[3]


def image_record(image: DatasetImage, detections: list[dict], seconds: float) -> dict:
    """An image's annotated boxes and its (at most TOP_K) detections with their hits."""
    boxes = image.boxes.tolist()
    dets = [{**d, "hit": any(inside(d["grasp_px"], b) for b in boxes)}
            for d in detections[:TOP_K]]
    return {"index": image.index, "boxes": boxes, "detections": dets,
            "time_s": round(seconds, 4)}


def pr_curve(images: list[dict]) -> tuple[np.ndarray, np.ndarray, float]:
    """Precision and recall after each detection (all images, by score) and the AP."""
    n_boxes = sum(len(im["boxes"]) for im in images)
    dets = [(d["score"], i, d["grasp_px"]) for i, im in enumerate(images)
            for d in im["detections"]]
    dets.sort(key=lambda t: -t[0])
    matched = [set() for _ in images]
    tp = np.zeros(len(dets))
    for k, (_, i, p) in enumerate(dets):
        for b, box in enumerate(images[i]["boxes"]):
            if b not in matched[i] and inside(p, box):
                matched[i].add(b)
                tp[k] = 1.0
                break
    if not len(dets) or n_boxes == 0:
        return np.zeros(0), np.zeros(0), 0.0
    ctp = np.cumsum(tp)
    precision = ctp / np.arange(1, len(dets) + 1)
    recall = ctp / n_boxes
    return precision, recall, average_precision(precision, recall)


def average_precision(precision: np.ndarray, recall: np.ndarray) -> float:
    """PASCAL VOC (all points): the area under the monotone envelope of the PR curve."""
    if len(precision) == 0:
        return 0.0
    r = np.concatenate([[0.0], recall, [recall[-1]]])
    p = np.concatenate([[0.0], precision, [0.0]])
    p = np.maximum.accumulate(p[::-1])[::-1]
    steps = np.nonzero(r[1:] != r[:-1])[0]
    return float(np.sum((r[steps + 1] - r[steps]) * p[steps + 1]))


def precision_at_recall(precision: np.ndarray, recall: np.ndarray) -> np.ndarray:
    """Interpolated precision on RECALL_GRID (NaN beyond the highest recall reached)."""
    out = np.full(len(RECALL_GRID), np.nan)
    if len(precision) == 0:
        return out
    env = np.maximum.accumulate(precision[::-1])[::-1]
    for k, level in enumerate(RECALL_GRID):
        reach = recall >= level - 1e-12
        if reach.any():
            out[k] = env[np.argmax(reach)]
    return out


def top_k_rates(images: list[dict]) -> tuple[list[float], list[float]]:
    """Rank-k hit rates and cumulative top-k rates, k = 1 … TOP_K, over images with a
    collar."""
    scored = [im for im in images if im["boxes"]]
    if not scored:
        return [0.0] * TOP_K, [0.0] * TOP_K
    at = np.zeros((len(scored), TOP_K), bool)
    for i, im in enumerate(scored):
        for k, d in enumerate(im["detections"][:TOP_K]):
            at[i, k] = d["hit"]
    return at.mean(0).round(4).tolist(), np.logical_or.accumulate(at, 1).mean(0).round(4).tolist()


def random_windows(image: DatasetImage, shapes: np.ndarray, rng: np.random.Generator
                   ) -> list[dict]:
    """The baseline: TOP_K windows of the model's shapes centred on random cloth pixels,
    the grasp point at the centre, random scores."""
    mask = image.cloth_mask()
    H, W = mask.shape
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        rows, cols = np.nonzero(np.ones_like(mask))
    out = []
    for _ in range(TOP_K):
        k = int(rng.integers(len(rows)))
        h, w = (int(v) for v in shapes[int(rng.integers(len(shapes)))])
        r, c = int(rows[k]), int(cols[k])
        r0, c0 = min(max(r - h // 2, 0), max(H - h, 0)), min(max(c - w // 2, 0), max(W - w, 0))
        out.append({"score": float(rng.random()), "box": [r0, r0 + h, c0, c0 + w],
                    "grasp_px": [r, c]})
    out.sort(key=lambda d: -d["score"])
    return out


# --- one (config, run) --------------------------------------------------------------------


def _detect(detector: CollarDetector, image: DatasetImage, cache: DescriptorCache,
            refine: bool | None = None) -> dict:
    rgb = image.rgb()
    desc = cache.get(image)
    mask = cache.mask(image)
    result = detector.detect_with_maps(rgb, image.depth_m(), mask=mask, refine=refine,
                                       descriptors=desc)
    seconds = cache.seconds[(image.subset, image.index)] + result.timings_s.get("total_s", 0.0)
    dets = [{"score": d.score, "probability": d.probability, "box": list(d.box),
             "grasp_px": list(d.grasp_px)} for d in result.detections]
    record = image_record(image, dets, seconds)
    if cache.cloth_mask == SEGMENTED:  # how well the segmentation matched the labels
        truth = image.cloth_mask()
        record["mask_iou"] = round(float((mask & truth).sum() / max((mask | truth).sum(), 1)),
                                   4)
    return record


def run_one(dataset: dict[str, list[DatasetImage]], config: dict, run: int,
            cache: DescriptorCache, training: DescriptorCache | None = None,
            extra: tuple[list[DatasetImage], DescriptorCache] | None = None) -> dict:
    """Trains one model (the run's negatives and vocabularies; on ``training``'s
    descriptors, default ``cache``'s) and scores it on the test images of every subset (on
    ``cache``'s), without χ² on the blue polo, and the random baseline. ``extra``: more
    training images (another dataset's blue polo, with its own descriptor cache) added to
    the 70 % of the split; the test images stay the same."""
    training = cache if training is None else training
    train, blue_test = split_blue_polo(dataset["blue_polo"])
    sources = [(im, training) for im in train]
    if extra is not None:
        sources += [(im, extra[1]) for im in extra[0]]
    params = CollarParams(
        features=cache.features,
        training=TrainingParams(feature_set=config["feature_set"],
                                sift_vocabulary_size=config["sift_words"],
                                gdh_vocabulary_size=config["gdh_words"]))
    seed = int.from_bytes(hashlib.sha256(f"{config['name']}/{run}".encode()).digest()[:4],
                          "little")
    t0 = time.perf_counter()
    model = train_collar_detector(
        [im.sample(bool(c.cloth_mask)) for im, c in sources], params,
        np.random.default_rng(seed), descriptors=[c.get(im) for im, c in sources])
    train_s = time.perf_counter() - t0
    detector = CollarDetector(model)
    tests = {"blue_polo": blue_test, **{s: dataset[s] for s in ("others", "mixed")
                                        if s in dataset}}
    rng = np.random.default_rng([run, 1])  # the baseline: the same windows for every config
    baseline_shapes = window_shapes(np.concatenate([im.boxes for im in train]), 6,
                                    np.random.default_rng(0))
    record = {"config": config["name"], **config, "run": run, "seed": seed,
              "train_images": [im.index for im in train],
              "extra_train_images": 0 if extra is None else len(extra[0]),
              "train_time_s": round(train_s, 2),
              "train_info": {k: v for k, v in model.info.items() if k != "timings"},
              "cloth_mask": cache.cloth_mask, "subsets": {}, "no_chi2": {}, "random": {}}
    for name, images in tests.items():
        record["subsets"][name] = [_detect(detector, im, cache) for im in images]
        record["random"][name] = [image_record(im, random_windows(im, baseline_shapes, rng),
                                               0.0) for im in images]
    record["no_chi2"]["blue_polo"] = [_detect(detector, im, cache, refine=False)
                                      for im in blue_test]
    return record


def runs(data: Path, configs: list[dict], start: int, count: int, path: Path,
         cloth_mask: bool | str, extra_train: Path | None = None) -> None:
    """The (config, run) records (module docstring). With ``cloth_mask`` = SEGMENTED the
    models train on the label masks (the annotation) and are tested on the segmentation.
    ``extra_train``: a dataset folder (another seed) whose blue polo images are added to
    every run's training set."""
    dataset = load_collar_dataset(data)
    if "blue_polo" not in dataset:
        raise SystemExit(f"{data}: no blue_polo subset (run `benchmarks/collars.py data`)")
    images = [im for ims in dataset.values() for im in ims]
    features = FeatureParams(focal_px=dataset_focal_px(images))
    cache = DescriptorCache(data / ".descriptors", features, cloth_mask)
    train_mask = True if cloth_mask == SEGMENTED else cloth_mask
    training = DescriptorCache(data / ".descriptors", features, train_mask) \
        if cloth_mask == SEGMENTED else cache
    extra = None
    if extra_train is not None:
        more = load_collar_dataset(extra_train).get("blue_polo", [])
        if not more:
            raise SystemExit(f"{extra_train}: no blue_polo subset to train on")
        if dataset_focal_px(more) != features.focal_px:
            raise SystemExit(f"{extra_train}: its camera's focal length "
                             f"{dataset_focal_px(more)} px is not {data}'s {features.focal_px}")
        extra = (more, DescriptorCache(extra_train / ".descriptors", features, train_mask))
    n_extra = 0 if extra is None else len(extra[0])
    done = json.loads(path.read_text()) if path.exists() else []
    have = {(r["config"], r["run"], r["cloth_mask"], r.get("extra_train_images", 0))
            for r in done}
    for config in configs:
        for run in range(start, start + count):
            if (config["name"], run, cloth_mask, n_extra) in have:
                continue
            record = run_one(dataset, config, run, cache, training, extra)
            done.append(record)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(done) + "\n")
            figures = {s: top_k_rates(v)[0][0] for s, v in record["subsets"].items()}
            print(f"{config['name']} run {run}: train {record['train_time_s']} s, top-1 "
                  f"{figures}", flush=True)


# --- the summary --------------------------------------------------------------------------


def _mean_std(values: list[float]) -> dict:
    a = np.asarray(values, dtype=float)
    return {"mean": round(float(a.mean()), 4) if len(a) else None,
            "std": round(float(a.std()), 4) if len(a) else None, "runs": len(a)}


def _nanmean(curves: np.ndarray) -> np.ndarray:
    """Column means over the runs that reach each recall (NaN where none does)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(curves, axis=0)


def figures_of(records: list[dict]) -> dict:
    """Per subset: AP, top-k rates, the PR curve on RECALL_GRID (mean over runs and the
    share of runs reaching each recall), detection time; AP without χ²; the baseline."""
    out: dict = {"runs": len(records), "subsets": {}}
    subsets = [s for s in SUBSETS if all(s in r["subsets"] for r in records)]
    for s in subsets:
        aps, curves, at, cum, times = [], [], [], [], []
        base_ap, base_at, base_cum = [], [], []
        for r in records:
            p, rc, ap = pr_curve(r["subsets"][s])
            aps.append(ap)
            curves.append(precision_at_recall(p, rc))
            a, c = top_k_rates(r["subsets"][s])
            at.append(a)
            cum.append(c)
            times += [im["time_s"] for im in r["subsets"][s]]
            base_ap.append(pr_curve(r["random"][s])[2])
            base_a, base_c = top_k_rates(r["random"][s])
            base_at.append(base_a)
            base_cum.append(base_c)
        curves = np.array(curves)
        reached = np.isfinite(curves).mean(0)
        mean_curve = _nanmean(curves)
        out["subsets"][s] = {
            "images": len(records[0]["subsets"][s]),
            "collars": sum(len(im["boxes"]) for im in records[0]["subsets"][s]),
            "ap": _mean_std(aps),
            "top_k_rate": np.mean(at, 0).round(4).tolist(),
            "top_k_cumulative": np.mean(cum, 0).round(4).tolist(),
            "top1": _mean_std([a[0] for a in at]),
            "pr_recall": RECALL_GRID.round(3).tolist(),
            "pr_precision": [None if not np.isfinite(v) else round(float(v), 4)
                             for v in mean_curve],
            "pr_runs_reaching": reached.round(3).tolist(),
            "detection_time_s": _mean_std(times),
            "mask_iou": _mean_std([im["mask_iou"] for im in records[0]["subsets"][s]
                                   if "mask_iou" in im]),
            "random_baseline": {"ap": _mean_std(base_ap),
                                "top_k_rate": np.mean(base_at, 0).round(4).tolist(),
                                "top_k_cumulative": np.mean(base_cum, 0).round(4).tolist()},
        }
    plain = [pr_curve(r["no_chi2"]["blue_polo"]) for r in records if "blue_polo" in r["no_chi2"]]
    if plain:
        refined = out["subsets"]["blue_polo"]["ap"]["mean"]
        ap_plain = _mean_std([p[2] for p in plain])
        curves = np.array([precision_at_recall(p[0], p[1]) for p in plain])
        mean_curve = _nanmean(curves)
        out["no_chi2_blue_polo"] = {
            "ap": ap_plain, "ap_drop": round(refined - ap_plain["mean"], 4),
            "ap_drop_relative": round((refined - ap_plain["mean"]) / refined, 4)
            if refined else None,
            "top_k_rate": np.mean([top_k_rates(r["no_chi2"]["blue_polo"])[0]
                                   for r in records], 0).round(4).tolist(),
            "pr_precision": [None if not np.isfinite(v) else round(float(v), 4)
                             for v in mean_curve],
            "pr_runs_reaching": np.isfinite(curves).mean(0).round(3).tolist()}
    out["train_time_s"] = _mean_std([r["train_time_s"] for r in records])
    return out


_COLOURS = [(200, 60, 20), (30, 140, 30), (20, 40, 200), (160, 30, 160), (20, 160, 200),
            (120, 120, 0), (90, 90, 90), (0, 120, 255)]


def plot_curves(series: list[tuple[str, list, list]], title: str, path: Path) -> None:
    """PR curves (label, precision on RECALL_GRID, share of runs reaching) as a PNG."""
    W, H, left, r, t, b = 760, 520, 60, 20, 40, 170
    img = np.full((H, W, 3), 255, np.uint8)

    def xy(rec, prec):
        return (int(left + rec * (W - left - r)), int(t + (1 - prec) * (H - t - b)))

    for v in np.linspace(0, 1, 6):
        cv2.line(img, xy(v, 0), xy(v, 1), (225, 225, 225), 1)
        cv2.line(img, xy(0, v), xy(1, v), (225, 225, 225), 1)
        cv2.putText(img, f"{v:.1f}", (xy(v, 0)[0] - 10, xy(v, 0)[1] + 16),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, f"{v:.1f}", (left - 30, xy(0, v)[1] + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (0, 0, 0), 1, cv2.LINE_AA)
    cv2.rectangle(img, xy(0, 1), xy(1, 0), (0, 0, 0), 1)
    cv2.putText(img, title, (left, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "recall", (W // 2 - 20, H - b + 34), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "precision", (4, t - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1,
                cv2.LINE_AA)
    for k, (label, prec, reach) in enumerate(series):
        colour = _COLOURS[k % len(_COLOURS)]
        pts = [xy(rc, p) for rc, p in zip(RECALL_GRID, prec, strict=True) if p is not None]
        if len(pts) > 1:
            cv2.polylines(img, [np.array(pts, np.int32)], False, colour, 2, cv2.LINE_AA)
        for rc, p, share in zip(RECALL_GRID, prec, reach, strict=True):
            if p is not None and share > 0:
                cv2.circle(img, xy(rc, p), max(1, round(4 * share)), colour, -1, cv2.LINE_AA)
        y = H - b + 56 + 16 * k
        cv2.line(img, (left, y - 4), (left + 24, y - 4), colour, 3)
        cv2.putText(img, label, (left + 32, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1,
                    cv2.LINE_AA)
    cv2.imwrite(str(path), img)


def plot_top_k(rows: list[tuple[str, list[float]]], title: str, path: Path) -> None:
    """Fig. 5's stacked bars, one per label: ``rows`` hold the cumulative top-1 … top-5
    rates (the share of images with a hit within the first k windows), so the bar's k-th
    segment is what the k-th window adds and the whole bar is the top-5 rate (≤ 1)."""
    font, scale_txt = cv2.FONT_HERSHEY_SIMPLEX, 0.36
    widest = max([cv2.getTextSize(part, font, scale_txt, 1)[0][0]
                  for label, _ in rows for part in label.split("/")] + [60])
    step = max(100, widest + 16)
    W, H, left, t, b = max(420, step * len(rows) + 120), 460, 60, 40, 150
    img = np.full((H, W, 3), 255, np.uint8)
    rows = [(label, np.diff(np.concatenate([[0.0], cum])).clip(0).tolist())
            for label, cum in rows]
    top = max([sum(v) for _, v in rows] + [0.1])
    scale = (H - t - b) / top
    for v in np.linspace(0, top, 5):
        y = int(H - b - v * scale)
        cv2.line(img, (left, y), (W - 10, y), (225, 225, 225), 1)
        cv2.putText(img, f"{v:.2f}", (8, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1,
                    cv2.LINE_AA)
    cv2.putText(img, title, (left, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    shades = [(40, 40, 200), (60, 120, 230), (80, 170, 240), (120, 210, 250), (180, 235, 255)]
    for i, (label, rates) in enumerate(rows):
        x0, base = left + 20 + step * i, H - b
        for k, rate in enumerate(rates):
            h = round(rate * scale)
            cv2.rectangle(img, (x0, base - h), (x0 + 40, base), shades[k], -1)
            base -= h
        cv2.putText(img, f"{rates[0]:.2f}", (x0, H - b + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.38,
                    (0, 0, 0), 1, cv2.LINE_AA)
        for j, part in enumerate(label.split("/")):
            cv2.putText(img, part, (x0 - 6, H - b + 30 + 14 * j), font, scale_txt, (0, 0, 0),
                        1, cv2.LINE_AA)
    cv2.putText(img, "bars: share of images with a hit in the top 1 (bottom, number) ... top 5",
                (left, H - 12),
                cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.imwrite(str(path), img)


def summary(run_files: list[Path], out: Path, pictures: Path) -> dict:
    records = [r for f in run_files if f.exists() for r in json.loads(f.read_text())]
    seen, unique = set(), []
    for r in records:  # split runs may overlap
        key = (r["config"], r["run"], r["cloth_mask"])
        if key not in seen:
            seen.add(key)
            unique.append(r)
    groups: dict[str, list[dict]] = {}
    for r in unique:
        suffix = {False: "", True: "_mask", SEGMENTED: "_segmented"}[r["cloth_mask"]]
        groups.setdefault(r["config"] + suffix, []).append(r)
    figures = {"configs": {name: figures_of(rs) for name, rs in sorted(groups.items())},
               "paper_top1": PAPER_TOP1, "aim_top1": AIM_TOP1,
               "paper_subset_sizes": PAPER_SIZES}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=1) + "\n")
    configs = figures["configs"]
    for s in SUBSETS:
        series = [(f"{n} (ap={f['subsets'][s]['ap']['mean']:.3f})",
                   f["subsets"][s]["pr_precision"], f["subsets"][s]["pr_runs_reaching"])
                  for n, f in configs.items() if s in f["subsets"]]
        if series:
            plot_curves(series, f"collars, {s}: precision-recall (mean of runs)",
                        pictures / f"collars_pr_{s}.png")
    chi = [(n, f) for n, f in configs.items() if "no_chi2_blue_polo" in f]
    if chi:
        series = []
        for n, f in chi:
            series.append((f"{n} (ap={f['subsets']['blue_polo']['ap']['mean']:.3f})",
                           f["subsets"]["blue_polo"]["pr_precision"],
                           f["subsets"]["blue_polo"]["pr_runs_reaching"]))
            series.append((f"no chi2 {n} (ap={f['no_chi2_blue_polo']['ap']['mean']:.3f})",
                           f["no_chi2_blue_polo"]["pr_precision"],
                           f["no_chi2_blue_polo"]["pr_runs_reaching"]))
        plot_curves(series[:8], "collars, blue polo: with and without the chi2 layer",
                    pictures / "collars_no_chi2.png")
    rows = [(f"{s[:5]}/{n}", f["subsets"][s]["top_k_cumulative"]) for s in SUBSETS
            for n, f in configs.items() if s in f["subsets"]]
    rows += [(f"{s[:5]}/random", f["subsets"][s]["random_baseline"]["top_k_cumulative"])
             for s in SUBSETS for f in list(configs.values())[:1] if s in f["subsets"]]
    if rows:
        plot_top_k(rows, "collars: top-k true-positive rates", pictures / "collars_topk.png")
    for n, f in configs.items():
        line = "  ".join(f"{s}: AP {v['ap']['mean']:.3f} top-1 {v['top1']['mean']:.2f} "
                         f"(random {v['random_baseline']['top_k_rate'][0]:.2f})"
                         for s, v in f["subsets"].items())
        chi2 = f.get("no_chi2_blue_polo")
        extra = f"  no-χ² AP drop {chi2['ap_drop']:+.3f}" if chi2 else ""
        print(f"{n:18s} runs {f['runs']}  {line}{extra}", flush=True)
    return figures


# --- the data -----------------------------------------------------------------------------


def data(folder: Path, sizes: dict[str, int], seed: int) -> None:
    scenes = CollarScenes(seed)
    for name, n in sizes.items():
        if n < 1:
            continue
        t0 = time.perf_counter()
        generate_subset(scenes, folder / name, name, n, seed,
                        progress=lambda done, total, s=name: print(
                            f"\r{s}: {done}/{total}", end="", file=sys.stderr, flush=True))
        print(f"\n{name}: {n} images in {time.perf_counter() - t0:.0f} s", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")  # none: the summary of the saved results
    d = sub.add_parser("data")
    d.add_argument("--data", type=Path, default=DEFAULT_DATA)
    d.add_argument("--seed", type=int, default=0)
    for s, n in PAPER_SIZES.items():
        d.add_argument(f"--{s.replace('_', '-')}", type=int, default=n, dest=s)
    r = sub.add_parser("runs")
    r.add_argument("--data", type=Path, default=DEFAULT_DATA)
    r.add_argument("--configs", default=DEFAULT_CONFIGS)
    r.add_argument("--start-run", type=int, default=0)
    r.add_argument("--runs", type=int, default=10)
    r.add_argument("--cloth-mask", nargs="?", const="labels", default=None,
                   choices=("labels", SEGMENTED),
                   help="the paper's segmented cloth: 'labels' (the default when given: the "
                        "dataset's label masks in training and testing) or 'segmented' (label "
                        "masks in training, systems.collar.cloth_mask's segmentation in "
                        "testing, as the station does)")
    r.add_argument("--extra-train", type=Path, default=None,
                   help="a dataset folder rendered with another seed (`laundry dataset "
                        "collars --subset blue_polo`): its blue polo images join every run's "
                        "training set; the test images stay the split's")
    r.add_argument("--file-tag", default="")
    r.add_argument("--results", type=Path, default=RESULTS)
    s = sub.add_parser("summary")
    s.add_argument("--results", type=Path, default=RESULTS)
    args = parser.parse_args()
    if args.command == "data":
        data(args.data, {k: getattr(args, k) for k in PAPER_SIZES}, args.seed)
    elif args.command == "runs":
        configs = [parse_config(c) for c in args.configs.split(",") if c.strip()]
        tag = f"_{args.file_tag}" if args.file_tag else ""
        runs(args.data, configs, args.start_run, args.runs,
             args.results / f"collars_runs{tag}.json",
             {None: False, "labels": True, SEGMENTED: SEGMENTED}[args.cloth_mask],
             args.extra_train)
    else:
        results = getattr(args, "results", RESULTS)
        summary(sorted(results.glob("collars_runs*.json")), results / "collars.json", results)


if __name__ == "__main__":
    main()

"""Time per 224 × 171 frame of the point-cloud method, all-points vs convexity-restricted
entropy (not a test; run it directly, a starting point for ``benchmarks/grasp.py``)::

    .venv/bin/python -m tests.systems.grasp.bench_entropy_frame [--runs 30] [--noise 0.01]

Scene: the bin-picking scenario's basket (0.55 × 0.40 × 0.30 m) seen by its Pico Flexx
(224 × 171, 62° × 45°) from 0.5 m above the rim, a crumpled garment of random ridges and
bumps on the floor, depth noise σ = 1 % of the distance (the station's Pico Flexx model;
``--noise``) and 1 mm quantisation. Prints per-step medians (wall time), the process CPU
time, the fastest frame (the least disturbed by other load on a shared machine) and the
ratios convex-only / all points.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from systems.grasp.cloud import depth_to_points
from systems.grasp.entropy_method import EntropyGraspParams, entropy_pipeline
from tests.systems.grasp import scenes

D = 0.8


def garment(seed: int):
    rng = np.random.default_rng(seed)
    parts = [
        scenes.ridge_fn(rng.uniform(0.03, 0.07), rng.uniform(0.01, 0.02), rng.uniform(0, math.pi),
                        through=rng.uniform(-0.12, 0.12, 2), length=rng.uniform(0.1, 0.25))
        for _ in range(4)
    ]

    def h(x, y):
        base = 0.01 + 0.005 * np.sin(9 * x) * np.cos(7 * y)
        return base + np.max([p(x, y) for p in parts], axis=0)

    return h


def frame(seed: int, noise: float = 0.01) -> np.ndarray:
    box = scenes.Box()
    depth = scenes.render_depth(box.height_fn(garment(seed)), scenes.PICO, D, z_min=0.45,
                                z_max=D + 0.02, step=0.001)
    rng = np.random.default_rng(seed + 100)
    depth = depth + noise * depth * rng.standard_normal(depth.shape)
    return depth_to_points(np.round(depth / 0.001) * 0.001, scenes.PICO)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--noise", type=float, default=0.01, help="depth σ / distance")
    args = ap.parse_args()
    grids = [frame(s, args.noise) for s in range(args.frames)]
    variants = {"all_points": EntropyGraspParams(),
                "convex_only": EntropyGraspParams(convex_only=True)}
    for p in variants.values():  # compile / warm up
        entropy_pipeline(grids[0], X_WC=scenes.X_WC(D), params=p)
    report = {}
    for name, params in variants.items():
        steps: dict[str, list[float]] = {}
        found, evaluated = [], []
        for _ in range(args.runs):
            for g in grids:
                t0, c0 = time.perf_counter(), time.process_time()
                pl = entropy_pipeline(g, X_WC=scenes.X_WC(D), params=params)
                wall = time.perf_counter() - t0
                steps.setdefault("cpu", []).append(time.process_time() - c0)
                for k, v in pl.result.timings_s.items():
                    steps.setdefault(k, []).append(v)
                steps.setdefault("wall", []).append(wall)
                found.append(len(pl.result.candidates))
                evaluated.append(pl.evaluated_points)
        report[name] = {
            "median_ms": {k: 1e3 * float(np.median(v)) for k, v in steps.items()},
            "min_total_ms": 1e3 * float(np.min(steps["total"])),
            "mean_candidates": float(np.mean(found)),
            "mean_entropy_points": float(np.mean(evaluated)),
        }
    a, b = report["all_points"], report["convex_only"]
    report["ratio_convex_over_all"] = {
        "total": b["median_ms"]["total"] / a["median_ms"]["total"],
        "cpu": b["median_ms"]["cpu"] / a["median_ms"]["cpu"],
        "entropy_step": b["median_ms"]["entropy"] / a["median_ms"]["entropy"],
    }
    report["noise"] = args.noise
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()

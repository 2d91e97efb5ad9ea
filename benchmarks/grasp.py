"""Grasp-selection figures (issue #4): first-attempt pick success, selection time, and the
convexity-only saving.

* ``picks``: seeded bins of the bin-picking station (1–5 garments each, drawn by
  ``diagrams.bin_picking.episode_garments``), each picked once by each method through the
  whole task diagram (select → approach → close → lift 30 cm → hold 2 s), scored from the
  cloth's ground truth. Results are appended to the JSON after every pick, so a long run can
  be split (``--start``, ``--bins``) over processes and resumed.
* ``timing``: selection time per frame of each method on rendered bins at the Pico Flexx's
  224 × 171 and at 512 × 424 (the same camera, finer sensor), and the time of the entropy
  method with entropy on all points vs only on convex points (paper: saves a third).
* ``summary``: merges the pick files and the timing into ``benchmarks/results/grasp.json``
  and prints the table.

    .venv/bin/python benchmarks/grasp.py picks --methods entropy --bins 50
    .venv/bin/python benchmarks/grasp.py picks --methods mgac,wrinkledness --bins 50
    .venv/bin/python benchmarks/grasp.py picks --methods mgac,wrinkledness --start 30 \
        --bins 20 --file-tag b   # a second process on the upper bins
    .venv/bin/python benchmarks/grasp.py timing
    .venv/bin/python benchmarks/grasp.py summary
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from diagrams.bin_picking import CAMERA, episode_garments, parse_methods, run_episode, summarize
from stations.cameras import camera_info
from stations.scenario import load_scenario, scenario_file
from stations.station import hold_default_commands, make_station
from systems.grasp import EntropyGraspParams, GraspSelector

RESULTS = Path(__file__).resolve().parent / "results"
SEED0 = 1000  # bins are seeds SEED0, SEED0 + 1, ...


def _scenario(text: str = "{}"):
    return load_scenario(filename=scenario_file("bin_picking"), scenario_name="default",
                         scenario_text=text)


def picks(methods: list[str], start: int, bins: int, path: Path) -> None:
    done = json.loads(path.read_text()) if path.exists() else []
    have = {(r["seed"], r["method"]) for r in done}
    scenario = _scenario()
    for k in range(start, start + bins):
        seed = SEED0 + k
        episode = replace(scenario, random_seed=seed, garments=episode_garments(seed))
        for method in methods:
            if (seed, method) in have:
                continue
            outcome = run_episode(episode, method)
            done.append(outcome.as_metrics())
            path.write_text(json.dumps(done, indent=1) + "\n")
            print(f"bin {k} seed {seed} {method:12s} garments {len(outcome.garments)} "
                  f"success {outcome.success} held {outcome.garments_held} "
                  f"select {outcome.selection_time_s:.3f} s wall {outcome.wall_time_s:.0f} s "
                  f"{outcome.reason[:80]}", flush=True)


def _rendered_bin(seed: int, width: int, height: int):
    """Depth/colour of a settled bin at the given sensor size (same field of view)."""
    scenario = _scenario(f"{{cameras: {{bin_camera: {{width: {width}, height: {height}}}}}}}")
    scenario = replace(scenario, random_seed=seed, garments=episode_garments(seed))
    builder = DiagramBuilder()
    station = builder.AddSystem(make_station(scenario))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    hold_default_commands(station, station.GetMyMutableContextFromRoot(context))
    simulator.AdvanceTo(0.15)
    sc = station.GetMyContextFromRoot(context)
    images = {p: station.GetOutputPort(f"{CAMERA}.{p}").Eval(sc)
              for p in ("rgb_image", "depth_image", "body_pose_in_world")}
    return scenario, images


def _select_time(scenario, images, method: str, params=None, repeats: int = 3
                 ) -> tuple[float, float]:
    """Median wall and CPU time (s) of one selection on fixed images. CPU time (all threads
    of this process) is what the selection costs when other work shares the cores."""
    selector = GraspSelector(camera_info(scenario.cameras[CAMERA]), method, params)
    context = selector.CreateDefaultContext()
    selector.GetInputPort("rgb_image").FixValue(context, images["rgb_image"])
    selector.GetInputPort("X_WC").FixValue(context, images["body_pose_in_world"])
    wall, cpu = [], []
    for _ in range(repeats + 1):
        selector.GetInputPort("depth_image").FixValue(context, images["depth_image"])  # recompute
        w0, c0 = time.perf_counter(), time.process_time()
        selector.GetOutputPort("grasp_candidates").Eval(context)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall[1:])), float(np.median(cpu[1:]))  # the first call warms up


def timing(bins: int, path: Path) -> None:
    rows = {}
    variants = {"entropy": ("entropy", None), "mgac": ("mgac", None),
                "wrinkledness": ("wrinkledness", None),
                "entropy_convex_only": ("entropy", EntropyGraspParams(convex_only=True))}
    for width, height in ((224, 171), (512, 424)):
        wall = {name: [] for name in variants}
        cpu = {name: [] for name in variants}
        for k in range(bins):
            scenario, images = _rendered_bin(SEED0 + k, width, height)
            for name, (method, params) in variants.items():
                w, c = _select_time(scenario, images, method, params)
                wall[name].append(w)
                cpu[name].append(c)
        row = {"wall_s": {n: round(float(np.mean(v)), 4) for n, v in wall.items()},
               "cpu_s": {n: round(float(np.mean(v)), 4) for n, v in cpu.items()}}
        row["convex_only_time_ratio_wall"] = round(
            row["wall_s"]["entropy_convex_only"] / row["wall_s"]["entropy"], 3)
        row["convex_only_time_ratio_cpu"] = round(
            row["cpu_s"]["entropy_convex_only"] / row["cpu_s"]["entropy"], 3)
        rows[f"{width}x{height}"] = row
        print(f"{width}x{height}: {json.dumps(row)}", flush=True)
    path.write_text(json.dumps({"selection_time": rows, "bins": bins}, indent=2) + "\n")


def summary(path: Path) -> None:
    records, seen = [], set()
    for f in sorted(RESULTS.glob("grasp_picks_*.json")):
        for r in json.loads(f.read_text()):
            if (r["seed"], r["method"]) not in seen:  # files of split runs may overlap
                seen.add((r["seed"], r["method"]))
                records.append(r)
    methods = sorted({r["method"] for r in records})
    out = {"methods": summarize(records, methods)}
    for m, row in out["methods"].items():
        print(f"{m:14s} {row['successes']}/{row['attempts']} = {row['success_rate']}  "
              f"select {row['mean_selection_time_s']} s", flush=True)
    timing_file = RESULTS / "grasp_timing.json"
    if timing_file.exists():
        out.update(json.loads(timing_file.read_text()))
    path.write_text(json.dumps(out, indent=2) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")  # none: the summary of the saved results
    p = sub.add_parser("picks")
    p.add_argument("--methods", default="entropy,mgac,wrinkledness")
    p.add_argument("--start", type=int, default=0)
    p.add_argument("--bins", type=int, default=50)
    p.add_argument("--file-tag", default="", help="suffix of the result file (split runs)")
    t = sub.add_parser("timing")
    t.add_argument("--bins", type=int, default=3)
    sub.add_parser("summary")
    args = parser.parse_args()
    RESULTS.mkdir(exist_ok=True)
    if args.command == "picks":
        methods = parse_methods(args.methods)
        tag = f"_{args.file_tag}" if args.file_tag else ""
        picks(methods, args.start, args.bins,
              RESULTS / f"grasp_picks_{'_'.join(methods)}{tag}.json")
    elif args.command == "timing":
        timing(args.bins, RESULTS / "grasp_timing.json")
    else:
        summary(RESULTS / "grasp.json")


if __name__ == "__main__":
    main()

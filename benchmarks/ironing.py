"""Ironing benchmark (Estévez et al. Tables 3 and 4, ARCHITECTURE §12): prints a table and
writes ``benchmarks/results/ironing.json``.

1. **Perception** (Table 3): 10 garments on the station's board (5 with one wrinkle, 5 with
   two; seeds 0–4), seen by the station's Kinect v2 cameras (their noise model on) with the
   iron parked; WiLD and RSD masks (eq. 8 through the same projection and thresholds)
   against the generator's ground-truth wrinkle mask: JSI (eq. 10) over the garment, and
   the descriptor times on those clouds, on two clouds of the same capture: the overhead
   camera's single view (organized, as before fusion existed) and the TSDF fusion of all
   the scenario's views (what the task diagram perceives). Baseline: "the highest point"
   (cells above the garment's 90th height percentile, the same area share as a 10 %
   wrinkle guess). With ``--sweep``, WiLD's JSI at several H_t (eq. 8) on both clouds.
2. **Speed on 1 M and 3 M points**: exact WiLD (``wild.wild_descriptor``), the voxel WiLD
   (``wild_voxel.voxel_wild``) and RSD on a synthetic wrinkled garment sampled that densely
   (2 cores).
3. **Iterations to zero wrinkleness** (Table 4): 5 two-wrinkle trials of the full loop
   (``diagrams.ironing``), wrinkleness per iteration, force error and path error while
   following. Baseline: one straight stroke along the board's long axis through the
   garment's centre, then the same perception.

``python benchmarks/ironing.py [--quick] [--perception-only] [--sweep]`` (``--quick``: 2+2
perception cases, 1 trial, no 3 M points; ``--perception-only``: part 1 alone, merged into
the existing results file).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pydrake.systems.analysis import Simulator  # noqa: E402

from diagrams.ironing import (  # noqa: E402
    IroningTaskParams,
    board_fusion_volume,
    ironing_views,
    run_ironing,
)
from stations.cameras import camera_info  # noqa: E402
from stations.cloth_setup import cloth_grippers, default_collider_poses, generate_scene  # noqa: E402
from stations.planning_model import make_planning_model  # noqa: E402
from stations.scenario import load_scenario, scenario_file  # noqa: E402
from stations.station import hold_default_commands, make_station, station_plant  # noqa: E402
from systems.cloth.scene_graph_colliders import colliders_from_scene_graph  # noqa: E402
from systems.ironing.clouds import cloud_arrays  # noqa: E402
from systems.ironing.fusion import CameraIntrinsics, depth_to_cloud, fuse_with_params  # noqa: E402
from systems.ironing.hybrid_force_controller import HybridForceControllerParams  # noqa: E402
from systems.ironing.planner import PlannerParams, plan_ironing  # noqa: E402
from systems.ironing.rsd import rsd_descriptor  # noqa: E402
from systems.ironing.wild import wild_descriptor  # noqa: E402
from systems.ironing.wild_voxel import VoxelWildParams, voxel_wild  # noqa: E402
from systems.ironing.wrinkleness import jaccard_index  # noqa: E402
from systems.planning.tool_ik import solve_tool_ik  # noqa: E402

GARMENT = "osawa_triangle"
PAPER = {"jsi_wild": 0.6443, "jsi_rsd": 0.3810, "time_wild_s": 35.67, "time_rsd_s": 51.22,
         "iterations": 2}


def station_capture(wrinkles: int, seed: int, scenario_name: str = "default"):
    """The clouds of a wrinkled garment on the board with the iron parked: the overhead
    camera's single view (organized) and the TSDF fusion of every view of the task
    diagram (``diagrams.ironing``: its cameras, volume and parameters), with the fusion's
    wall time; and the generator's ground-truth mask (raster, origin, pixel)."""
    scenario = load_scenario(
        filename=scenario_file("ironing"), scenario_name=scenario_name,
        scenario_text=f"{{random_seed: {seed}, garments: [{{kind: {GARMENT}, "
                      f"placement: board, wrinkles: {wrinkles}}}]}}")
    station = make_station(scenario)
    plant = station_plant(station)
    scene_graph = station.GetSubsystemByName("scene_graph")
    sc = colliders_from_scene_graph(scene_graph.model_inspector())
    X_WS = default_collider_poses(plant, scene_graph, sc.geometry_ids)
    scene = generate_scene(scenario, plant, sc.colliders, X_WS, cloth_grippers(plant,
                                                                               scene_graph, []))
    gt = scene.ground_truth
    context0 = plant.CreateDefaultContext()
    arm = plant.GetModelInstanceByName("arm")
    sole = plant.GetFrameByName("soleplate", plant.GetModelInstanceByName("iron"))
    park = solve_tool_ik(plant, context0, arm, sole, HybridForceControllerParams().park_p_W,
                         [0, 0, -1.0], restarts=0)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    hold_default_commands(station, context)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), arm, park.q)
    station.GetInputPort("arm.position").FixValue(context, park.q)
    simulator.AdvanceTo(0.3)
    task = IroningTaskParams()
    views = []
    for name in ironing_views(scenario, task):
        views.append((
            np.asarray(station.GetOutputPort(f"{name}.depth_image").Eval(context).data)[..., 0],
            np.asarray(station.GetOutputPort(f"{name}.rgb_image").Eval(context).data),
            station.GetOutputPort(f"{name}.body_pose_in_world").Eval(context),
            CameraIntrinsics.from_camera_info(camera_info(scenario.cameras[name]))))
    depth, rgb, X_WC, K = views[0]  # the overhead camera
    single = depth_to_cloud(depth, K, X_WC, rgb, organized=True)
    fusion = replace(task.fusion, bounds_W=board_fusion_volume(make_planning_model(scenario), task))
    start = time.perf_counter()
    fused = fuse_with_params([v[0] for v in views], [v[3] for v in views],
                             [v[2] for v in views], fusion, colors=[v[1] for v in views])
    fusion_s = time.perf_counter() - start
    return {"single": cloud_arrays(single), "fused": cloud_arrays(fused),
            "views": len(views), "fusion_time_s": fusion_s}, gt


def truth_in_plan(plan, gt) -> np.ndarray:
    """The generator's wrinkle mask resampled on the plan's projection grid (bool, H × W)."""
    H, W = plan.garment_mask.shape
    rows, cols = np.mgrid[0:H, 0:W]
    p_W = plan.projection.pixel_to_world(np.column_stack([rows.ravel(), cols.ravel()]))
    mask = gt["wrinkle_mask"]
    pix = float(gt.get("mask_pixel_m", 0.002))
    j = np.round((p_W[:, 0] - gt["mask_origin_xy_m"][0]) / pix).astype(int)
    i = np.round((p_W[:, 1] - gt["mask_origin_xy_m"][1]) / pix).astype(int)
    inside = (i >= 0) & (i < mask.shape[0]) & (j >= 0) & (j < mask.shape[1])
    out = np.zeros(len(p_W), bool)
    out[inside] = mask[i[inside], j[inside]] >= 0
    return out.reshape(H, W)


def jsi_on_garment(pred: np.ndarray, truth: np.ndarray, garment: np.ndarray) -> float:
    if pred.shape != garment.shape:  # an empty plan's (0, 0) mask: nothing predicted
        pred = np.zeros_like(garment)
    return float(jaccard_index(pred & garment, truth & garment))


def highest_point_mask(plan) -> np.ndarray:
    """Baseline: the garment cells above its 90th height percentile."""
    h = plan.projection.height
    g = plan.garment_mask & np.isfinite(h)
    if not g.any():
        return np.zeros_like(plan.garment_mask)
    return g & (h >= np.percentile(h[g], 90))


SWEEP_WILD_HIGH = (0.97, 0.98, 0.985, 0.99)


def perception_row(arrays, gt, planner: PlannerParams, sweep: bool) -> dict:
    """JSI and descriptor times of WiLD, RSD and the highest-point baseline on one cloud."""
    row = {"points": len(arrays.points)}
    for name, params in (("wild", planner), ("rsd", replace(planner, descriptor="rsd"))):
        plan = plan_ironing(arrays, params)
        if plan.projection is None:
            row[name] = {"jsi": 0.0, "reason": plan.reason}
            continue
        truth = truth_in_plan(plan, gt)
        row[name] = {"jsi": round(jsi_on_garment(plan.wrinkle_mask, truth,
                                                 plan.garment_mask), 4),
                     "descriptor_time_s": round(plan.timings_s.get("descriptor", 0.0), 4),
                     "wrinkleness": round(float(plan.wrinkleness), 5),
                     "garment_points": plan.n_garment_points}
        if name == "wild":
            row["highest_point"] = {"jsi": round(jsi_on_garment(
                highest_point_mask(plan), truth, plan.garment_mask), 4)}
    if sweep:
        row["wild_jsi_by_wild_high"] = {}
        for high in SWEEP_WILD_HIGH:
            plan = plan_ironing(arrays, replace(planner, projection=replace(
                planner.projection, wild_high=high)))
            row["wild_jsi_by_wild_high"][str(high)] = 0.0 if plan.projection is None else round(
                jsi_on_garment(plan.wrinkle_mask, truth_in_plan(plan, gt), plan.garment_mask), 4)
    return row


def _mean_jsi(rows) -> dict:
    return {k: round(float(np.mean([r[k]["jsi"] if k in r else 0.0 for r in rows])), 4)
            for k in ("wild", "rsd", "highest_point")}


def _mean_times(rows) -> dict:
    return {k: round(float(np.mean([r[k].get("descriptor_time_s", np.nan) for r in rows])), 4)
            for k in ("wild", "rsd")}


def perception_benchmark(cases, planner: PlannerParams, sweep: bool = False) -> dict:
    """Part 1 on the single overhead view (top-level keys, as before fusion) and on the
    fused views (``fused``)."""
    rows, fused_rows = [], []
    for wrinkles, seed in cases:
        capture, gt = station_capture(wrinkles, seed)
        row = {"wrinkles": wrinkles, "seed": seed,
               **perception_row(capture["single"], gt, planner, sweep)}
        fused = {"wrinkles": wrinkles, "seed": seed, "views": capture["views"],
                 "fusion_time_s": round(capture["fusion_time_s"], 3),
                 **perception_row(capture["fused"], gt, planner, sweep)}
        rows.append(row)
        fused_rows.append(fused)
        print(f"  perception {wrinkles} wrinkle(s) seed {seed}: JSI WiLD / RSD / highest: "
              f"single view {row['wild']['jsi']:.3f} / {row['rsd']['jsi']:.3f} / "
              f"{row.get('highest_point', {}).get('jsi', 0):.3f} ({row['points']} points), "
              f"{fused['views']} views fused {fused['wild']['jsi']:.3f} / "
              f"{fused['rsd']['jsi']:.3f} / {fused.get('highest_point', {}).get('jsi', 0):.3f}"
              f" ({fused['points']} points, fusion {fused['fusion_time_s']:.2f} s)",
              flush=True)
    out = {"cases": rows, "mean_jsi": _mean_jsi(rows),
           "mean_descriptor_time_s": _mean_times(rows),
           "fused": {"cases": fused_rows, "mean_jsi": _mean_jsi(fused_rows),
                     "mean_descriptor_time_s": _mean_times(fused_rows),
                     "views": fused_rows[0]["views"] if fused_rows else 0,
                     "mean_points": round(float(np.mean([r["points"] for r in fused_rows]))),
                     "mean_fusion_time_s": round(float(np.mean(
                         [r["fusion_time_s"] for r in fused_rows])), 3)}}
    out["mean_points"] = round(float(np.mean([r["points"] for r in rows])))
    if sweep:
        for part, part_rows in (("single", rows), ("fused", fused_rows)):
            (out if part == "single" else out["fused"])["mean_wild_jsi_by_wild_high"] = {
                str(h): round(float(np.mean([r["wild_jsi_by_wild_high"][str(h)]
                                             for r in part_rows])), 4)
                for h in SWEEP_WILD_HIGH}
    return out


def synthetic_garment(n_points: int, seed: int = 0) -> np.ndarray:
    """A 0.5 × 0.4 m garment with two Gaussian ridges (15 mm high, σ 12 mm), ``n_points``
    random samples (the density of a fused reconstruction), 0.5 mm noise."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform([-0.25, -0.2], [0.25, 0.2], size=(n_points, 2))
    z = 0.9 + 0.015 * np.exp(-0.5 * ((xy[:, 0] - 0.3 * xy[:, 1] - 0.05) / 0.012) ** 2)
    z += 0.015 * np.exp(-0.5 * ((xy[:, 1] + 0.08) / 0.012) ** 2) * (xy[:, 0] < 0.1)
    return np.column_stack([xy, z + rng.normal(0, 0.0005, n_points)])


def speed_benchmark(sizes, rsd_sizes) -> dict:
    out = {}
    for n in sizes:
        pts = synthetic_garment(n)
        row = {}
        t = time.perf_counter()
        voxel_wild(pts, VoxelWildParams(), np.array([0, 0, 1.0]))
        row["wild_voxel_s"] = round(time.perf_counter() - t, 3)
        t = time.perf_counter()
        exact = wild_descriptor(pts[: min(n, 1_000_000)]) if n <= 1_000_000 else None
        if exact is not None:
            row["wild_exact_s"] = round(time.perf_counter() - t, 3)
        if n in rsd_sizes:
            t = time.perf_counter()
            rsd_descriptor(pts)
            row["rsd_s"] = round(time.perf_counter() - t, 3)
        row["speedup_vs_paper_wild_35.7s"] = round(PAPER["time_wild_s"] / row["wild_voxel_s"], 1)
        out[str(n)] = row
        print(f"  speed {n:>9,d} points: {row}", flush=True)
    return out


def ironing_trials(seeds, planner: PlannerParams) -> dict:
    trials = []
    for seed in seeds:
        scenario = load_scenario(
            filename=scenario_file("ironing"), scenario_name="default",
            scenario_text=f"{{random_seed: {seed}, simulation_duration: 150.0, garments: "
                          f"[{{kind: {GARMENT}, placement: board, wrinkles: 2}}]}}")
        start = time.perf_counter()
        m = run_ironing(scenario, IroningTaskParams(planner=planner), None)
        w = m["wrinkleness"]
        zero_at = next((k for k, v in enumerate(w) if v is not None and v == 0.0), None)
        trials.append({
            "seed": seed, "wrinkleness": w, "iterations": m["iterations"],
            "iterations_to_zero": zero_at,
            "force_error_rms_frac": m["force_error_rms_frac"],
            "force_error_max_frac": m["force_error_max_frac"],
            "force_error_rms_frac_unfiltered": m["force_error_rms_frac_unfiltered"],
            "path_error_rms_m": m["path_error_rms_m"],
            "time_per_iteration_s": m["time_per_iteration_s"],
            "ground_truth_wrinkle_height_m": m["ground_truth_wrinkle_height_m"],
            "faults": m["faults"], "stop_reason": m["stop_reason"],
            "wall_s": round(time.perf_counter() - start, 1)})
        print(f"  trial seed {seed}: wrinkleness {w}, iterations {m['iterations']}, force "
              f"RMS {m['force_error_rms_frac']}, path RMS {m['path_error_rms_m']} m, GT height "
              f"{m['ground_truth_wrinkle_height_m']}", flush=True)
    reached = [t["iterations_to_zero"] for t in trials]
    ok = [r for r in reached if r is not None]
    fe = [t["force_error_rms_frac"] for t in trials if t["force_error_rms_frac"] is not None]
    return {"trials": trials,
            "reached_zero": f"{len(ok)}/{len(trials)}",
            "mean_iterations_to_zero": round(float(np.mean(ok)), 2) if ok else None,
            "max_iterations_to_zero": max(ok) if ok else None,
            "force_error_rms_frac_mean": round(float(np.mean(fe)), 4) if fe else None,
            "force_error_rms_frac_worst": round(float(np.max(fe)), 4) if fe else None,
            "ground_truth_height_before_after_mm": _heights_mm(trials)}


def straight_stroke_baseline(seeds, planner: PlannerParams) -> dict:
    """One straight stroke along the board through the garment's centre, then perceive."""
    trials = []
    for seed in seeds:
        scenario = load_scenario(
            filename=scenario_file("ironing"), scenario_name="default",
            scenario_text=f"{{random_seed: {seed}, simulation_duration: 80.0, garments: "
                          f"[{{kind: {GARMENT}, placement: board, wrinkles: 2}}]}}")
        m = run_ironing(scenario, IroningTaskParams(planner=planner, strokes="straight",
                                                    max_iterations=1), None)
        trials.append({"seed": seed, "wrinkleness": m["wrinkleness"],
                       "ground_truth_wrinkle_height_m": m["ground_truth_wrinkle_height_m"],
                       "force_error_rms_frac": m["force_error_rms_frac"]})
        print(f"  straight-stroke baseline seed {seed}: wrinkleness {m['wrinkleness']}, GT "
              f"height {m['ground_truth_wrinkle_height_m']}", flush=True)
    after = [t["wrinkleness"][1] for t in trials if len(t["wrinkleness"]) > 1]
    return {"trials": trials,
            "zero_after_one_stroke": f"{sum(1 for w in after if w == 0.0)}/{len(trials)}",
            "ground_truth_height_before_after_mm": _heights_mm(trials)}


def _heights_mm(trials) -> list[float]:
    """Mean ground-truth wrinkle height (mm) before and after ironing over the trials."""
    h = [t["ground_truth_wrinkle_height_m"] for t in trials]
    return [round(1000 * float(np.mean([x[0] for x in h])), 2),
            round(1000 * float(np.mean([x[-1] for x in h])), 2)]


def perception_table(p: dict) -> None:
    f = p["fused"]
    print("| perception (10 garments) | paper | aim | single overhead view | "
          f"{f['views']} views, TSDF-fused |")
    print("| --- | --- | --- | --- | --- |")
    print(f"| JSI WiLD / RSD / highest point | 64.4 % / 38.1 % / – | WiLD ≥ 80 % | "
          f"{100 * p['mean_jsi']['wild']:.1f} % / {100 * p['mean_jsi']['rsd']:.1f} % / "
          f"{100 * p['mean_jsi']['highest_point']:.1f} % | {100 * f['mean_jsi']['wild']:.1f} % / "
          f"{100 * f['mean_jsi']['rsd']:.1f} % / {100 * f['mean_jsi']['highest_point']:.1f} % |")
    print(f"| descriptor time WiLD / RSD | 35.7 s / 51.2 s | – | "
          f"{p['mean_descriptor_time_s']['wild']:.3f} s / {p['mean_descriptor_time_s']['rsd']:.3f}"
          f" s | {f['mean_descriptor_time_s']['wild']:.3f} s / "
          f"{f['mean_descriptor_time_s']['rsd']:.3f} s |")
    print(f"| cloud points (mean) / fusion time | – | – | {p['mean_points']:,} (organized) | "
          f"{f['mean_points']:,} / {f['mean_fusion_time_s']:.2f} s |")
    if "mean_wild_jsi_by_wild_high" in p:
        for h, v in p["mean_wild_jsi_by_wild_high"].items():
            print(f"| JSI WiLD at H_t = {h} | – | – | {100 * v:.1f} % | "
                  f"{100 * f['mean_wild_jsi_by_wild_high'][h]:.1f} % |")


def write_perception_only(result: dict, out: Path) -> int:
    """Prints part 1 and merges it into ``out`` (the other parts kept as they were)."""
    print()
    perception_table(result["perception"])
    merged = json.loads(out.read_text()) if out.is_file() else {}
    merged.update(result)
    kept = [k for k in ("speed", "ironing", "ironing_baseline_straight_stroke") if k in merged]
    merged["parts_not_rerun"] = {
        "parts": kept, "note": "kept from the last full run of this script"}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(merged, indent=2) + "\n")
    print(f"wrote {out} (perception only; the other parts kept)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--perception-only", action="store_true",
                    help="run part 1 alone and merge it into the existing results file")
    ap.add_argument("--sweep", action="store_true", help="WiLD JSI at several H_t (eq. 8)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "ironing.json")
    args = ap.parse_args(argv)
    planner = IroningTaskParams().planner
    n = 2 if args.quick else 5
    cases = [(1, s) for s in range(n)] + [(2, s) for s in range(n)]
    print("Ironing benchmark (osawa_triangle on the ironing station's board)")
    result = {"benchmark": "ironing", "machine": {"processor": platform.machine(),
                                                  "python": platform.python_version()},
              "garment": GARMENT, "paper": PAPER,
              "planner": {"wild_high": planner.projection.wild_high,
                          "wild_low": planner.projection.wild_low,
                          "erosion_px": planner.projection.erosion_px}}
    result["perception"] = perception_benchmark(cases, planner, args.sweep)
    if args.perception_only:
        return write_perception_only(result, args.out)
    sizes = (1_000_000,) if args.quick else (100_000, 1_000_000, 3_000_000)
    result["speed"] = speed_benchmark(sizes, rsd_sizes=(100_000, 1_000_000))
    result["ironing"] = ironing_trials(range(1 if args.quick else 5), planner)
    result["ironing_baseline_straight_stroke"] = straight_stroke_baseline(
        range(1 if args.quick else 5), planner)
    p, s, it = result["perception"], result["speed"], result["ironing"]
    big = s.get("3000000") or s.get("1000000")
    print()
    perception_table(p)
    print()
    print("| figure | paper | aim | measured |")
    print("| --- | --- | --- | --- |")
    print(f"| JSI WiLD / RSD / highest point | 64.4 % / 38.1 % / – | WiLD ≥ 80 % | "
          f"{100 * p['mean_jsi']['wild']:.1f} % / {100 * p['mean_jsi']['rsd']:.1f} % / "
          f"{100 * p['mean_jsi']['highest_point']:.1f} % |")
    print(f"| descriptor time on the station clouds WiLD / RSD | 35.7 s / 51.2 s | – | "
          f"{p['mean_descriptor_time_s']['wild']:.3f} s / {p['mean_descriptor_time_s']['rsd']:.3f}"
          f" s |")
    print(f"| voxel WiLD on {max(int(k) for k in s):,} points | 35.7 s | ≥ 20× faster | "
          f"{big['wild_voxel_s']} s ({big['speedup_vs_paper_wild_35.7s']}×) |")
    print(f"| iterations to zero wrinkleness | 2 | ≤ 2 | reached {it['reached_zero']}, mean "
          f"{it['mean_iterations_to_zero']}, max {it['max_iterations_to_zero']} |")
    b = result["ironing_baseline_straight_stroke"]
    print(f"| baseline: one straight stroke → zero wrinkleness | – | – | "
          f"{b['zero_after_one_stroke']} |")
    print(f"| true wrinkle height before → after (mm), WiLD loop / straight stroke | – | – | "
          f"{it['ground_truth_height_before_after_mm']} / "
          f"{b['ground_truth_height_before_after_mm']} |")
    print(f"| force error RMS while following | – | ≤ 5 % | mean "
          f"{it['force_error_rms_frac_mean']}, worst {it['force_error_rms_frac_worst']} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

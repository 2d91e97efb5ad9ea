"""The unfolding planner's per-stage success (issue #9's pick & place figure) on saved first
captures: the planner alone, without the pick and place that follows.

The paper's Table 2 scores each stage on the first capture of a trial; ``unfolding.py
trials`` does the same inside whole episodes, which take minutes each. Here the first
capture of every benchmark trial (the same seeds, garments and folds as ``unfolding.py``)
is simulated once and saved, and the planner is then run on the saved captures, so that a
change to the planner is measured on all 100 trials in a few minutes:

* ``captures --dir DIR``: runs each trial's task diagram up to its first perception and
  saves ``DIR/{garment}_{seed}.npz``: the averaged depth image the planner reads, the RGB
  image, ``X_WC``, the intrinsics, the cloth's particle positions and mesh triangles, and
  the scene truth (per-particle ``layers``, ``fold_edges_W``). It checks that re-planning
  the saved capture gives the plan the diagram's sequencer made.
* ``plans --dir DIR``: plans every capture, scores it with the episodes' own
  ``diagrams.unfolding.score_stages``, prints the per-stage rates (all, single and double
  folds, per category) and writes ``benchmarks/results/unfolding_plans.json`` and, per
  capture, the paths picture into ``DIR/pictures/``.

    .venv/bin/python benchmarks/unfolding_plans.py captures --dir out/unfolding_captures
    .venv/bin/python benchmarks/unfolding_plans.py plans --dir out/unfolding_captures
    .venv/bin/python benchmarks/unfolding_plans.py captures --flat --dir out/unfolding_flat
    .venv/bin/python benchmarks/unfolding_plans.py plans --flat --dir out/unfolding_flat

``--params`` takes ``UnfoldParams`` overrides as JSON (an A/B of a planner change on the same
captures), ``--file-tag`` keeps its results apart.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.unfolding import SEED0, trial_folds, trial_order  # noqa: E402
from diagrams.runner import make_simulator  # noqa: E402
from diagrams.unfolding import (  # noqa: E402
    CAMERA,
    GARMENTS,
    build_unfolding,
    episode_scenario,
    first_perception_s,
    score_stages,
)
from stations.scenario import load_scenario, scenario_file  # noqa: E402
from systems.camera import CameraIntrinsics  # noqa: E402
from systems.unfolding.params import UnfoldParams  # noqa: E402
from systems.unfolding.pictures import write_pictures  # noqa: E402
from systems.unfolding.planner import (  # noqa: E402
    ALREADY_UNFOLDED,
    UnfoldPlan,
    plan_unfold_depth,
)

RESULTS = Path(__file__).resolve().parent / "results"
STAGES = ("segmentation", "clustering", "pick_place")


def capture(scenario, path: Path) -> dict:
    """Simulates ``scenario``'s unfolding diagram to its first perception and saves what the
    planner saw (module docstring); returns the sequencer's first plan's pick and status."""
    diagram, systems = build_unfolding(scenario)
    station, averager, sequencer = systems["station"], systems["averager"], systems["sequencer"]
    simulator = make_simulator(diagram, scenario)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    station_ctx = station.GetMyContextFromRoot(context)
    cloth = station.GetSubsystemByName("cloth")
    positions = station.GetOutputPort("cloth.positions").Eval(station_ctx).reshape(-1, 3).copy()
    perceive_s = first_perception_s(scenario)
    simulator.AdvanceTo(perceive_s - 1e-3)  # every averaged frame taken, the plan not yet made
    depth = averager.GetOutputPort("depth_image").Eval(
        averager.GetMyContextFromRoot(context)).data[:, :, 0].copy()
    rgb = station.GetOutputPort(f"{CAMERA}.rgb_image").Eval(station_ctx).data[:, :, :3].copy()
    X_WC = station.GetOutputPort(f"{CAMERA}.body_pose_in_world").Eval(
        station_ctx).GetAsMatrix4()
    simulator.AdvanceTo(perceive_s + 0.1)
    steps = sequencer.GetOutputPort("status").Eval(sequencer.GetMyContextFromRoot(context)).steps
    intrinsics = systems["planner"].intrinsics
    truth = cloth.scene_truth
    np.savez_compressed(
        path, depth=depth, rgb=rgb, X_WC=X_WC,
        intrinsics=np.array([intrinsics.width, intrinsics.height, intrinsics.fx,
                             intrinsics.fy, intrinsics.cx, intrinsics.cy]),
        positions=positions, triangles=cloth.model.mesh.triangles,
        layers=np.asarray(truth["layers"]),
        fold_edges_W=np.asarray(truth["fold_edges_W"]).reshape(-1, 2, 3),
        flap_share=truth["flap_shares"][-1] if truth["flap_shares"] else np.nan)
    plan = steps[0].plan if steps else None
    return {"status": None if plan is None else plan.status,
            "pick_W": None if plan is None else plan.pick_W}


def load_capture(path: Path) -> dict:
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def plan_capture(cap: dict, params: UnfoldParams | None = None) -> UnfoldPlan:
    """The planner on a saved capture, as ``UnfoldPlanner`` runs it on its inputs."""
    w, h, fx, fy, cx, cy = cap["intrinsics"]
    intrinsics = CameraIntrinsics(int(w), int(h), float(fx), float(fy), float(cx), float(cy))
    return plan_unfold_depth(cap["depth"], intrinsics, cap["X_WC"], params, cap["rgb"])


def trials(flat: bool = False) -> list[tuple[str, int, int]]:
    """(category, seed, folds) of ``unfolding.py``'s 100 trials, in its order; ``flat``: the
    same garments and seeds laid flat and not folded (folds 0), which should all plan as
    "already unfolded"."""
    return [(name, SEED0 + k, 0 if flat else trial_folds(k, 20)) for k in trial_order(20)
            for name in GARMENTS]


def captures(directory: Path, start: int, count: int | None, flat: bool) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(filename=scenario_file("unfolding"), scenario_name="default")
    todo = trials(flat)[start:None if count is None else start + count]
    for name, seed, folds in todo:
        path = directory / f"{name}_{seed}.npz"
        if path.exists():
            continue
        t0 = time.perf_counter()
        first = capture(episode_scenario(scenario, name, folds, seed), path)
        again = plan_capture(load_capture(path))
        same = (first["status"] == again.status and (
            first["pick_W"] is None or np.allclose(first["pick_W"], again.pick_W, atol=1e-6,
                                                   equal_nan=True)))
        print(f"{name} seed {seed} folds {folds}: {again.status}, re-planned "
              f"{'as the sequencer did' if same else 'DIFFERENTLY from the sequencer'} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)


def plans(directory: Path, out: Path, pictures: bool, flat: bool,
          params: UnfoldParams | None = None) -> dict:
    records = []
    for name, seed, folds in trials(flat):
        path = directory / f"{name}_{seed}.npz"
        if not path.exists():
            continue
        cap = load_capture(path)
        plan = plan_capture(cap, params)
        truth = {"layers": cap["layers"], "fold_edges_W": list(cap["fold_edges_W"])}
        stages = score_stages(plan, cap["positions"], cap["triangles"], truth)
        share = float(cap["flap_share"])
        records.append({"category": name, "seed": seed, "folds": folds,
                        "flap_share": round(share, 3) if np.isfinite(share) else None,
                        "status": plan.status, "reason": plan.reason, "stages": stages,
                        "planning_time_s": round(plan.info.get("time_total_s", 0.0), 3)})
        if pictures:
            write_pictures(plan, directory / "pictures", prefix=f"{name}_{seed}_")
        print(f"{name} {seed} x{folds}: {plan.status:16s} {stages}", flush=True)

    if not records:
        raise SystemExit(f"unfolding_plans: no captures in {directory} (make them with "
                         f"captures --dir {directory}{' --flat' if flat else ''})")

    def rates(rows: list[dict]) -> dict:
        n = len(rows)
        return {"trials": n, **{k: round(sum(r["stages"][k] for r in rows) / n, 4) if n
                                 else None for k in STAGES},
                "already_unfolded": round(sum(r["status"] == ALREADY_UNFOLDED for r in rows) / n,
                                          4) if n else None,
                "mean_planning_time_s": round(float(np.mean(
                    [r["planning_time_s"] for r in rows])), 3) if n else None}

    if flat:  # a flat garment has no fold to score: only how often it is seen as flat
        def seen_flat(rows: list[dict]) -> dict:
            return {k: v for k, v in rates(rows).items() if k not in STAGES}

        figures = {"flat": seen_flat(records),
                   "by_category": {c: seen_flat([r for r in records if r["category"] == c])
                                   for c in GARMENTS}, "trials": records}
        out = out.with_name(out.stem + "_flat.json")
        out.write_text(json.dumps(figures, indent=1))
        print(json.dumps({k: v for k, v in figures.items() if k != "trials"}, indent=1))
        return figures
    figures = {
        "params": {k: v for k, v in vars(params or UnfoldParams()).items()},
        "all": rates(records),
        "single_fold": rates([r for r in records if r["folds"] == 1]),
        "double_fold": rates([r for r in records if r["folds"] == 2]),
        "by_category": {c: rates([r for r in records if r["category"] == c])
                        for c in GARMENTS},
        "paper": {"pick_place_stage_success": 0.703},
        "aim": {"pick_place_stage_success": 0.9},
        "trials": records,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=1))
    print(json.dumps({k: v for k, v in figures.items() if k != "trials"}, indent=1))
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("captures")
    c.add_argument("--dir", type=Path, required=True)
    c.add_argument("--start", type=int, default=0, help="first trial (of 100) to capture")
    c.add_argument("--count", type=int, default=None)
    c.add_argument("--flat", action="store_true",
                   help="the same garments and seeds laid flat, not folded")
    p = sub.add_parser("plans")
    p.add_argument("--dir", type=Path, required=True)
    p.add_argument("--no-pictures", action="store_true")
    p.add_argument("--flat", action="store_true", help="captures made with captures --flat")
    p.add_argument("--params", default="{}",
                   help='UnfoldParams overrides as JSON, e.g. \'{"pick_inset_m": 0}\'')
    p.add_argument("--file-tag", default="", help="appended to the results' file name")
    args = parser.parse_args()
    if args.command == "captures":
        captures(args.dir, args.start, args.count, args.flat)
    else:
        try:
            overrides = json.loads(args.params)
            params = UnfoldParams(**{k: tuple(v) if isinstance(v, list) else v
                                     for k, v in overrides.items()})
        except (json.JSONDecodeError, TypeError, ValueError) as e:
            parser.error(f"--params: {e}")
        plans(args.dir, RESULTS / f"unfolding_plans{args.file_tag}.json", not args.no_pictures,
              args.flat, params)


if __name__ == "__main__":
    main()

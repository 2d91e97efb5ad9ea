"""The ``laundry`` command line (ARCHITECTURE §10).

``laundry run TASK [--seed N] [--episodes K] [--garments G] [--scenario-file F]
[--scenario-name S] [--scenario-text YAML] [--out DIR] [--meshcat] [--hardware]``

``laundry perceive METHOD INPUT [--out DIR] [--intrinsics fx,fy,cx,cy] [--camera-pose ...]``

Exit status 0 when the run completed (whatever the task's outcome), 2 with a one-line reason
on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from diagrams.camera_pictures import write_camera_pictures
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import RunOutputs, make_simulator, simulate
from stations.scenario import ScenarioError, load_scenario, scenario_file

TASKS = ("washer-loading", "ironing", "bin-picking", "unfolding", "contour-tracing")
BUILT_TASKS = ("washer-loading",)


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit status 2."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="laundry", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run a task diagram in the simulated station")
    run.add_argument("task", choices=TASKS)
    run.add_argument("--seed", type=int, default=None, help="overrides the scenario's seed")
    run.add_argument("--episodes", type=int, default=1)
    run.add_argument("--garments", type=int, default=None)
    run.add_argument("--scenario-file", type=Path, default=None)
    run.add_argument("--scenario-name", default="default")
    run.add_argument("--scenario-text", default="{}", help="YAML overrides of the scenario")
    run.add_argument("--out", type=Path, default=None, help="output folder (out/TASK/)")
    run.add_argument("--meshcat", action="store_true",
                     help="show the run live in Meshcat (localhost) at real-time rate")
    run.add_argument("--hardware", action="store_true",
                     help="run against hardware driver interfaces")
    run.add_argument("--no-progress", action="store_true")
    perceive = commands.add_parser("perceive", help="run a perception method on a capture")
    perceive.add_argument("method", choices=("wild", "grasp"))
    perceive.add_argument("input", type=Path, help="PCD/PLY cloud or 16-bit depth PNG (mm)")
    perceive.add_argument("--out", type=Path, default=None, help="output folder "
                          "(out/perceive/METHOD/)")
    perceive.add_argument("--intrinsics", default=None, help="fx,fy,cx,cy for a depth PNG")
    perceive.add_argument("--camera-pose", default=None,
                          help="x,y,z,roll,pitch,yaw (m, deg) of the camera in a z-up world; "
                               "default 1.2 m above the origin looking down")
    return parser


def run_task(args: argparse.Namespace) -> dict:
    """Runs one ``laundry run`` invocation and returns its metrics (also written to disk)."""
    if args.task not in BUILT_TASKS:
        raise UsageError(f"task '{args.task}' is not built yet (built: {', '.join(BUILT_TASKS)})")
    if args.hardware:
        raise UsageError("--hardware: hardware mode is not built yet")
    if args.episodes != 1:
        raise UsageError(f"--episodes {args.episodes}: task '{args.task}' runs one episode")
    if args.garments not in (None, 0):
        raise UsageError("--garments: this task has no garments yet (the cloth model is not in "
                         "the station)")
    scenario = load_scenario(
        filename=args.scenario_file or scenario_file(args.task),
        scenario_name=args.scenario_name,
        scenario_text=args.scenario_text,
    )
    if args.seed is not None:
        scenario.random_seed = args.seed
    out = RunOutputs(args.out or Path("out") / args.task)

    from diagrams.washer_loading import build_washer_loading

    meshcat = make_meshcat()
    if args.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    build_start = time.perf_counter()
    diagram, station, _ = build_washer_loading(scenario, meshcat)
    build_s = time.perf_counter() - build_start
    simulator = make_simulator(diagram, scenario)
    if args.meshcat:
        simulator.set_target_realtime_rate(1.0)
    start_recording(meshcat, live=args.meshcat)
    timing = simulate(simulator, scenario.simulation_duration, progress=not args.no_progress,
                      label=args.task)
    out.files.append(save_replay(meshcat, out.out_dir / "replay.html"))
    station_context = station.GetMyContextFromRoot(simulator.get_context())
    out.files += write_camera_pictures(station, station_context, out.out_dir)
    garments = sum(g.count for g in scenario.garments)
    metrics = {
        "task": args.task,
        "seed": scenario.random_seed,
        **timing.as_metrics(),
        "build_time_s": round(build_s, 4),
        "mode": "scripted_reach",
        "garments": garments,  # the scripted reach loads none of them
        "attempts": 0,
        "complete": 0,
        "partial": 0,
        "fell": 0,
        "recoveries": 0,
        "garments_left": garments,
        "all_loaded": garments == 0,
    }
    out.write_metrics(metrics)
    if args.meshcat and sys.stdin.isatty():
        input(f"Meshcat still serves {meshcat.web_url()} (replay: Open Controls → Animation); "
              "press Enter to exit. ")
    return metrics


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "perceive":
            from diagrams.perceive import perceive

            metrics = perceive(args.method, args.input,
                               args.out or Path("out") / "perceive" / args.method,
                               camera_pose_text=args.camera_pose,
                               intrinsics_text=args.intrinsics)
        else:
            metrics = run_task(args)
    except (UsageError, ScenarioError, FileNotFoundError, ValueError) as e:
        print(f"laundry: {e}", file=sys.stderr)
        return 2
    print(json.dumps(metrics))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The ``laundry`` command line (ARCHITECTURE §10).

``laundry run TASK [--seed N] [--episodes K] [--garments G] [--scenario-file F]
[--scenario-name S] [--scenario-text YAML] [--out DIR] [--meshcat] [--hardware]``

``laundry perceive METHOD INPUT [--out DIR] [--intrinsics fx,fy,cx,cy] [--camera-pose ...]``

Exit status 0 when the run completed (whatever the task's outcome), 2 with a one-line reason
on bad input.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys
from pathlib import Path

from diagrams.runner import RunOutputs
from diagrams.task_run import RunOptions
from stations.scenario import ScenarioError, load_scenario, scenario_file

TASKS = ("washer-loading", "ironing", "bin-picking", "unfolding", "contour-tracing")
# The scenario a task runs when no --scenario-name is given (else "default").
DEFAULT_SCENARIOS = {"ironing": "wrinkled"}
TASK_MODULES = {task: "diagrams." + task.replace("-", "_") for task in TASKS}
# Task-specific options: name → (argparse kwargs); each task reads the ones it knows.
TASK_OPTIONS: dict[str, dict] = {
    "method": {"help": "bin-picking: grasp method(s), comma-separated "
                       "(entropy,mgac,wrinkledness); washer-loading: one of them "
                       "(default entropy)"},
    "shape": {"help": "contour-tracing: cloth shape (triangle, rectangle, circle)"},
    "varsigma": {"type": int, "help": "contour-tracing: ς of eq. 4 in pixels (50 or 200)"},
    "garment": {"help": "unfolding: garment (towel, tshirt, trousers, polo, skirt)"},
    "folds": {"type": int, "help": "unfolding: number of folds (1 or 2)"},
}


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
    run.add_argument("--scenario-name", default=None,
                     help="scenario in the file (default: the task's, see DEFAULT_SCENARIOS)")
    run.add_argument("--scenario-text", default="{}", help="YAML overrides of the scenario")
    run.add_argument("--out", type=Path, default=None, help="output folder (out/TASK/)")
    run.add_argument("--meshcat", action="store_true",
                     help="show the run live in Meshcat (localhost) at real-time rate")
    run.add_argument("--hardware", action="store_true",
                     help="run against hardware driver interfaces")
    run.add_argument("--no-progress", action="store_true")
    for name, kwargs in TASK_OPTIONS.items():
        run.add_argument(f"--{name}", default=None, **kwargs)
    perceive = commands.add_parser("perceive", help="run a perception method on a capture")
    perceive.add_argument("method", choices=("wild", "grasp"))
    perceive.add_argument("input", type=Path, help="PCD/PLY cloud or 16-bit depth PNG (mm)")
    perceive.add_argument("--out", type=Path, default=None, help="output folder "
                          "(out/perceive/METHOD/)")
    perceive.add_argument("--intrinsics", default=None, help="fx,fy,cx,cy for a depth PNG")
    perceive.add_argument("--method", dest="grasp_method", default=None,
                          help="grasp: entropy (default), mgac or wrinkledness")
    perceive.add_argument("--camera-pose", default=None,
                          help="x,y,z,roll,pitch,yaw (m, deg) of the camera in a z-up world; "
                               "default 1.2 m above the origin looking down")
    return parser


def _extra_options(args: argparse.Namespace) -> tuple[tuple[str, str], ...]:
    return tuple((k, str(v)) for k in TASK_OPTIONS if (v := getattr(args, k, None)) is not None)


def run_task(args: argparse.Namespace) -> dict:
    """Runs one ``laundry run`` invocation and returns its metrics (also written to disk)."""
    module_name = TASK_MODULES[args.task]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        if e.name != module_name:
            raise
        built = [t for t, m in TASK_MODULES.items() if importlib.util.find_spec(m)]
        raise UsageError(f"task '{args.task}' is not built yet (built: {', '.join(built)})"
                         ) from None
    if args.hardware:
        raise UsageError("--hardware: hardware mode is not built yet")
    if args.episodes < 1:
        raise UsageError(f"--episodes {args.episodes}: must be at least 1")
    scenario = load_scenario(
        filename=args.scenario_file or scenario_file(args.task),
        scenario_name=args.scenario_name or DEFAULT_SCENARIOS.get(args.task, "default"),
        scenario_text=args.scenario_text,
    )
    if args.seed is not None:
        scenario.random_seed = args.seed
    options = RunOptions(
        task=args.task, seed=scenario.random_seed, episodes=args.episodes,
        garments=args.garments, meshcat=args.meshcat, progress=not args.no_progress,
        hardware=args.hardware, extra=_extra_options(args),
    )
    out = RunOutputs(args.out or Path("out") / args.task)
    metrics = {"task": args.task, "seed": scenario.random_seed,
               **module.run_task(scenario, options, out)}
    out.write_metrics(metrics)
    return metrics


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "perceive":
            from diagrams.perceive import perceive

            metrics = perceive(args.method, args.input,
                               args.out or Path("out") / "perceive" / args.method,
                               camera_pose_text=args.camera_pose,
                               intrinsics_text=args.intrinsics,
                               grasp_method=args.grasp_method)
        else:
            metrics = run_task(args)
    except (UsageError, ScenarioError, FileNotFoundError, ValueError) as e:
        print(f"laundry: {e}", file=sys.stderr)
        return 2
    print(json.dumps(metrics))
    return 0


if __name__ == "__main__":
    sys.exit(main())

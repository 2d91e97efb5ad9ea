"""The ``laundry`` command line (ARCHITECTURE §10).

``laundry run TASK [--seed N] [--episodes K] [--garments G] [--scenario-file F]
[--scenario-name S] [--scenario-text YAML] [--out DIR] [--meshcat] [--hardware
[--startup-timeout S] [--status-timeout S] [--realtime-rate R]]``

``laundry perceive METHOD INPUT [--out DIR] [--intrinsics fx,fy,cx,cy] [--camera-pose ...]``

``laundry dataset collars --out DIR --images N --seed S [--subset blue_polo|others|mixed|all]``
(rendered, annotated RGB-D images for the collar detector)

``laundry train collars --data DIR --out MODEL [--feature-set both] [--sift-words 128]
[--gdh-words 32]`` (the collar detector's model file)

``laundry hardware-sim --scenario-file F [--scenario-name S] [--scenario-text YAML]
[--duration T]`` (the simulated station behind the hardware LCM interface)

Exit status 0 when the run completed (whatever the task's outcome), 2 with a one-line reason
on bad input, 3 when a ``--hardware`` run lost the robot (no first status within
``--startup-timeout``, or its status went stale mid-run: the message names the channels).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys
from pathlib import Path

from diagrams.hardware_mode import HardwareMode, HardwareStaleError, HardwareStartupError
from diagrams.runner import RunOutputs
from diagrams.task_run import RunOptions
from stations.hardware import HardwareParams
from stations.scenario import ScenarioError, load_scenario, scenario_file

TASKS = ("washer-loading", "ironing", "bin-picking", "unfolding", "contour-tracing",
         "collar-grasp")
# The scenario a task runs when no --scenario-name is given (else "default").
DEFAULT_SCENARIOS = {"ironing": "wrinkled", "collar-grasp": "grasp"}
# The bundled scenario file of a task, where it is not the task's own name.
SCENARIO_FILES = {"collar-grasp": "collars"}
TASK_MODULES = {task: "diagrams." + task.replace("-", "_") for task in TASKS}
# Task-specific options: name → (argparse kwargs); each task reads the ones it knows.
TASK_OPTIONS: dict[str, dict] = {
    "method": {"help": "bin-picking: grasp method(s), comma-separated "
                       "(entropy,mgac,wrinkledness); washer-loading: one of them "
                       "(default entropy); collar-grasp: collar (default) or a baseline"},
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
                     help="run against the robot's LCM interface (the scenario's lcm_buses; "
                          "`laundry hardware-sim` stands in for the robot)")
    run.add_argument("--startup-timeout", type=float, default=None,
                     help="--hardware: seconds to wait for the first status (default 10)")
    run.add_argument("--status-timeout", type=float, default=None,
                     help="--hardware: seconds of silence after which a status channel is "
                          "stale (default 0.25; cameras: 10 frame periods at least)")
    run.add_argument("--realtime-rate", type=float, default=None,
                     help="--hardware: target real-time rate (default 1; a stand-in slower "
                          "than real time needs the same rate on both ends)")
    run.add_argument("--no-progress", action="store_true")
    for name, kwargs in TASK_OPTIONS.items():
        run.add_argument(f"--{name}", default=None, **kwargs)
    perceive = commands.add_parser("perceive", help="run a perception method on a capture")
    perceive.add_argument("method", choices=("wild", "grasp", "unfold", "collar"))
    perceive.add_argument("input", type=Path, help="PCD/PLY cloud or 16-bit depth PNG (mm); "
                          "collar: the colour image")
    perceive.add_argument("depth", type=Path, nargs="?", default=None,
                          help="collar: the 16-bit depth PNG (mm)")
    perceive.add_argument("--model", type=Path, default=None,
                          help="collar: the model file of `laundry train collars`")
    perceive.add_argument("--color-to-depth", default=None,
                          help="collar: s,tx,ty or sx,sy,tx,ty, depth (col, row) = s · colour "
                               "(col, row) + t, when the colour image is not registered")
    perceive.add_argument("--out", type=Path, default=None, help="output folder "
                          "(out/perceive/METHOD/)")
    perceive.add_argument("--intrinsics", default=None, help="fx,fy,cx,cy for a depth PNG")
    perceive.add_argument("--method", dest="grasp_method", default=None,
                          help="grasp: entropy (default), mgac or wrinkledness")
    perceive.add_argument("--camera-pose", default=None,
                          help="x,y,z,roll,pitch,yaw (m, deg) of the camera in a z-up world; "
                               "default 1.2 m above the origin looking down")
    from diagrams.hardware_sim import add_arguments as add_hardware_sim_arguments

    add_hardware_sim_arguments(commands.add_parser(
        "hardware-sim", help="run the simulated station behind the hardware LCM interface "
                             "(a stand-in for the robot)"))
    _add_collar_commands(commands)
    return parser


def _add_collar_commands(commands) -> None:
    """``laundry dataset collars`` and ``laundry train collars`` (diagrams.collar_dataset)."""
    dataset = commands.add_parser("dataset", help="render an annotated dataset")
    dataset.add_argument("name", choices=("collars",))
    dataset.add_argument("--out", type=Path, required=True, help="output folder")
    dataset.add_argument("--images", type=int, default=30, help="images per subset")
    dataset.add_argument("--seed", type=int, default=0)
    dataset.add_argument("--subset", default="all",
                         help="blue_polo, others, mixed or all (default)")
    dataset.add_argument("--no-progress", action="store_true")
    train = commands.add_parser("train", help="train a perception model on a dataset")
    train.add_argument("name", choices=("collars",))
    train.add_argument("--data", type=Path, required=True,
                       help="a dataset folder of `laundry dataset collars` (or one subset's)")
    train.add_argument("--out", type=Path, required=True, help="model file (.npz)")
    train.add_argument("--feature-set", default="both", help="sift, gdh or both (default)")
    train.add_argument("--sift-words", type=int, default=128)
    train.add_argument("--gdh-words", type=int, default=32)
    train.add_argument("--subset", default=None,
                       help="subset to train on (default: blue_polo when the dataset has it)")
    train.add_argument("--cloth-mask", action="store_true",
                       help="train on the cloth only (the dataset's label masks; the model "
                            "then needs a cloth mask at detection too)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--no-progress", action="store_true")


def _extra_options(args: argparse.Namespace) -> tuple[tuple[str, str], ...]:
    return tuple((k, str(v)) for k in TASK_OPTIONS if (v := getattr(args, k, None)) is not None)


def _hardware_mode(args: argparse.Namespace) -> HardwareMode | None:
    given = [f"--{k.replace('_', '-')}" for k in ("startup_timeout", "realtime_rate",
                                                  "status_timeout")
             if getattr(args, k) is not None]
    if not args.hardware:
        if given:
            raise UsageError(f"{', '.join(given)}: only with --hardware")
        return None
    if args.status_timeout is not None and not args.status_timeout > 0:
        raise UsageError(f"--status-timeout {args.status_timeout}: must be > 0")
    params = None if args.status_timeout is None else HardwareParams(
        status_timeout_s=args.status_timeout)
    return HardwareMode(startup_timeout_s=args.startup_timeout or 10.0,
                        realtime_rate=args.realtime_rate or 1.0, params=params)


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
    if args.episodes < 1:
        raise UsageError(f"--episodes {args.episodes}: must be at least 1")
    scenario = load_scenario(
        filename=args.scenario_file or scenario_file(SCENARIO_FILES.get(args.task,
                                                                        args.task)),
        scenario_name=args.scenario_name or DEFAULT_SCENARIOS.get(args.task, "default"),
        scenario_text=args.scenario_text,
    )
    if args.seed is not None:
        scenario.random_seed = args.seed
    options = RunOptions(
        task=args.task, seed=scenario.random_seed, episodes=args.episodes,
        garments=args.garments, meshcat=args.meshcat, progress=not args.no_progress,
        hardware=_hardware_mode(args), extra=_extra_options(args),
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
                               grasp_method=args.grasp_method, model_path=args.model,
                               depth_path=args.depth,
                               color_to_depth_text=args.color_to_depth)
        elif args.command == "hardware-sim":
            from diagrams.hardware_sim import run_command

            metrics = run_command(args)
        elif args.command == "dataset":
            from diagrams.collar_dataset import generate_collars

            metrics = generate_collars(args.out, args.images, args.seed, args.subset,
                                       progress=not args.no_progress)
        elif args.command == "train":
            from diagrams.collar_dataset import train_collars

            metrics = train_collars(args.data, args.out, feature_set=args.feature_set,
                                    sift_words=args.sift_words, gdh_words=args.gdh_words,
                                    subset=args.subset, cloth_mask=args.cloth_mask,
                                    seed=args.seed, progress=not args.no_progress)
        else:
            metrics = run_task(args)
    except (UsageError, ScenarioError, FileNotFoundError, ValueError) as e:
        print(f"laundry: {e}", file=sys.stderr)
        return 2
    except (HardwareStartupError, HardwareStaleError) as e:
        print(f"laundry: {e}", file=sys.stderr)
        return 3
    print(json.dumps(metrics))
    return 0


if __name__ == "__main__":
    sys.exit(main())

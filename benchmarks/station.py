"""Station speed: build time and real-time factor of every task's station.

For each bundled scenario file's ``default`` scenario: the wall time to build the station,
and the real-time factor of stepping it 2 s with every arm holding its default pose (a) with
every camera image evaluated at 10 Hz (the cameras render on demand, so this is what a
consumer sampling at 10 Hz costs) and (b) with no cameras. Prints a table and writes
``benchmarks/results/station.json``.

    .venv/bin/python benchmarks/station.py [--duration 2.0]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from pydrake.systems.analysis import Simulator

from stations.scenario import load_scenario, scenario_file
from stations.station import hold_default_commands, make_station

TASKS = ("washer_loading", "ironing", "unfolding", "bin_picking", "contour_tracing")
FRAME_RATE_HZ = 10.0
RESULTS = Path(__file__).resolve().parent / "results" / "station.json"


def measure(task: str, duration_s: float, cameras: bool) -> dict:
    scenario = load_scenario(filename=scenario_file(task), scenario_name="default")
    if not cameras:
        scenario.cameras, scenario.depth_noise = {}, {}
    start = time.perf_counter()
    station = make_station(scenario)
    build_s = time.perf_counter() - start
    simulator = Simulator(station)
    hold_default_commands(station, simulator.get_mutable_context())
    simulator.Initialize()
    context = station.GetMyContextFromRoot(simulator.get_context())
    images = [station.GetOutputPort(f"{name}.{signal}") for name in scenario.cameras
              for signal in ("rgb_image", "depth_image", "label_image")
              if station.HasOutputPort(f"{name}.{signal}")]
    start = time.perf_counter()
    for k in range(1, round(duration_s * FRAME_RATE_HZ) + 1):
        simulator.AdvanceTo(k / FRAME_RATE_HZ)
        for port in images:
            port.Eval(context)
    wall_s = time.perf_counter() - start
    return {"build_time_s": build_s, "real_time_factor": duration_s / wall_s,
            "cameras": len(scenario.cameras)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0)
    args = parser.parse_args()
    rows = {}
    print(f"{'scenario':18s} {'build s':>8s} {'RTF cams@10Hz':>14s} {'RTF no cams':>12s}")
    for task in TASKS:
        with_cameras = measure(task, args.duration, cameras=True)
        without = measure(task, args.duration, cameras=False)
        rows[task] = {
            "build_time_s": round(with_cameras["build_time_s"], 3),
            "cameras": with_cameras["cameras"],
            "rtf_cameras_10hz": round(with_cameras["real_time_factor"], 3),
            "rtf_no_cameras": round(without["real_time_factor"], 3),
        }
        r = rows[task]
        print(f"{task:18s} {r['build_time_s']:8.2f} {r['rtf_cameras_10hz']:14.2f} "
              f"{r['rtf_no_cameras']:12.2f}")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({
        "benchmark": "station", "duration_s": args.duration,
        "machine": {"processor": platform.processor() or platform.machine(),
                    "python": platform.python_version()},
        "scenarios": rows,
    }, indent=2) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()

"""Collar-grasp figures (issue #10, Ramisa et al. 2012 Fig. 1): how often the robot's grasp
lands on the collar of a polo crumpled on the table, with the collar detector and with the
grasp selector's model-free methods as baselines, through the whole ``collar-grasp`` diagram
(``diagrams.collar_grasp``: the drop, the table camera, the selector, the pick, the lift).

    .venv/bin/laundry dataset collars --out DATA --images 117 --subset blue_polo
    .venv/bin/laundry train collars --data DATA --out MODEL --cloth-mask
    .venv/bin/python benchmarks/collar_grasp.py --model MODEL --episodes 20

Per method and seed (0 … episodes − 1, the same drops for every method): ``on_collar`` (the
grasp point within 2 cm of a collar particle in the table plane), ``collar_held`` (the pads
pinch collar particles at the end of the hold), ``lifted`` (the polo rose with the lift).
Writes ``benchmarks/results/collar_grasp.json`` (every episode and the rates) and prints the
rates.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from diagrams.collar_grasp import run_episode, summarize
from stations.scenario import load_scenario, scenario_file

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, required=True,
                        help="the collar detector's model file (laundry train collars)")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--methods", default="collar,wrinkledness,entropy")
    parser.add_argument("--out", type=Path, default=RESULTS / "collar_grasp.json")
    args = parser.parse_args()
    scenario = load_scenario(filename=scenario_file("collars"), scenario_name="grasp")
    scenario = replace(scenario, collar_model=str(args.model))
    record: dict = {"model": str(args.model), "episodes": args.episodes, "methods": {}}
    for method in [m.strip() for m in args.methods.split(",") if m.strip()]:
        outcomes = []
        for seed in range(args.episodes):
            outcome = run_episode(replace(scenario, random_seed=seed), method=method)
            outcomes.append(outcome)
            m = outcome.as_metrics()
            print(f"{method} seed {seed}: on_collar {m['on_collar']} collar_held "
                  f"{m['collar_held']} lifted {m['lifted']} ({m['collar_distance_m']} m, "
                  f"{m['wall_time_s']:.0f} s)", flush=True)
        record["methods"][method] = {**summarize(outcomes),
                                     "episodes": [o.as_metrics() for o in outcomes]}
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1) + "\n")
    for method, r in record["methods"].items():
        print(f"{method:13s} on the collar {r['on_collar']}/{r['episodes_run']}  collar held "
              f"{r['collar_held']}/{r['episodes_run']}  lifted {r['lifted']}/{r['episodes_run']}"
              f"  selection {r['mean_selection_time_s']} s", flush=True)


if __name__ == "__main__":
    main()

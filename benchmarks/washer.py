"""Washer-loading figures (issue #5), like the paper's experiment (8 garments of varied size,
5 random basket configurations: 34 attempts, 18 complete / 11 partial / 5 fell) and beyond.

* ``episodes``: seeded episodes of the whole task diagram (``diagrams.washer_loading``),
  ``--garments`` garments each (drawn from the pool with the episode's seed), run until the
  basket is empty or the time bound; each episode's metrics are appended to the JSON as it
  finishes, so a long run can be split (``--start``, ``--episodes``) and resumed.
* ``summary``: merges them (files in name order; a seed run again at a later commit, in a
  file whose tag sorts later, replaces its earlier record), with the inspector accuracy on
  labelled renders that ``benchmarks/washer_inspection.py`` wrote, into
  ``benchmarks/results/washer.json``, and prints the figures:
  first-attempt complete / partial / fell rates (aim ≥ 80 % complete), the share of episodes
  with every garment in the drum (aim 100 %), inspector accuracy (aim ≥ 98 %), and the
  episodes' real-time factor (aim ≥ 1 on one core).

    .venv/bin/python benchmarks/washer.py episodes --episodes 5 --garments 8
    .venv/bin/python benchmarks/washer_inspection.py --per-kind 5
    .venv/bin/python benchmarks/washer.py summary
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from diagrams.washer_loading import DEFAULT_METHOD, episode_garments, run_episode, summarize
from stations.scenario import load_scenario, scenario_file

RESULTS = Path(__file__).resolve().parent / "results"
SEED0 = 2000  # episodes are seeds SEED0, SEED0 + 1, ...
SECONDS_PER_GARMENT = 80.0  # the episode's simulated-time bound


def episodes(start: int, count: int, garments: int, method: str, path: Path) -> None:
    done = json.loads(path.read_text()) if path.exists() else []
    have = {(r["seed"], r["garments"]) for r in done}
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    for k in range(start, start + count):
        seed = SEED0 + k
        if (seed, garments) in have:
            continue
        episode = replace(scenario, random_seed=seed, garments=episode_garments(seed, garments),
                          simulation_duration=SECONDS_PER_GARMENT * garments)
        record = run_episode(episode, method)
        record["method"] = method
        done.append(record)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(done, indent=1))
        print(f"seed {seed}: {record['garments_in_drum']}/{garments} in the drum, "
              f"{record['attempts']} attempts ({record['complete']} complete, "
              f"{record['partial']} partial, {record['fell']} fell), "
              f"{record['recoveries']} recoveries, RTF {record['real_time_factor']}, "
              f"{record['end_reason'][:60]}", flush=True)


def figures_of(records: list[dict]) -> dict:
    """The figures of a set of episode records."""
    total = summarize(records)
    attempts = total["attempts"]
    sim = sum(r["sim_time_s"] for r in records)
    wall = sum(r["wall_time_s"] for r in records)
    return {
        "episodes": len(records),
        "garments_per_episode": sorted({r["garments"] for r in records}),
        **total,
        "first_attempt_rates": {k: round(total[k] / attempts, 4) if attempts else None
                                for k in ("complete", "partial", "fell")},
        "episodes_all_loaded_share": round(total["episodes_all_loaded"] / len(records), 4)
        if records else None,
        "real_time_factor": round(sim / wall, 4) if wall else None,
    }


def summary(episode_files: list[Path], inspection_file: Path, out: Path) -> dict:
    """The figures of the largest baskets measured (the paper's experiment has 8 garments),
    with every basket size under ``by_garments``."""
    latest: dict[tuple[int, int], dict] = {}  # a seed measured again replaces its record
    for f in episode_files:
        for r in json.loads(f.read_text()) if f.exists() else []:
            if (r["seed"], r["garments"]) in latest:
                print(f"seed {r['seed']} × {r['garments']} garments: the record of {f.name} "
                      "replaces the earlier one")
            latest[(r["seed"], r["garments"])] = r
    records = list(latest.values())
    sizes = sorted({r["garments"] for r in records})
    main_size = sizes[-1] if sizes else None
    figures = {
        **figures_of([r for r in records if r["garments"] == main_size]),
        "paper": {"attempts": 34, "complete": 18, "partial": 11, "fell": 5},
        "by_garments": {str(g): figures_of([r for r in records if r["garments"] == g])
                        for g in sizes},
    }
    if inspection_file.exists():
        figures["inspection"] = json.loads(inspection_file.read_text())
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=1))
    print(json.dumps({k: v for k, v in figures.items() if k not in ("inspection", "by_garments")},
                     indent=1))
    for g, f in figures["by_garments"].items():
        print(f"{g} garments: {f['episodes']} episodes, first attempts complete/partial/fell "
              f"{f['first_attempt_rates']}, all loaded {f['episodes_all_loaded_share']}, "
              f"RTF {f['real_time_factor']}")
    if "inspection" in figures:
        print("inspection:", json.dumps(figures["inspection"].get("summary",
                                                                  figures["inspection"])))
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")  # none: the summary of the saved results
    e = sub.add_parser("episodes")
    e.add_argument("--start", type=int, default=0)
    e.add_argument("--episodes", type=int, default=5)
    e.add_argument("--garments", type=int, default=8)
    e.add_argument("--method", default=DEFAULT_METHOD)
    e.add_argument("--file-tag", default="")
    sub.add_parser("summary")
    args = parser.parse_args()
    if args.command == "episodes":
        episodes(args.start, args.episodes, args.garments, args.method,
                 RESULTS / f"washer_episodes{args.file_tag}.json")
    else:
        summary(sorted(RESULTS.glob("washer_episodes*.json")),
                RESULTS / "washer_inspection.json", RESULTS / "washer.json")


if __name__ == "__main__":
    main()

"""Drum corrections on labelled scenes (issue #5, ``washing_machine_loading_mgac.md`` §2.2):
a garment hanging out over the door's lower rim (scenario ``inspect_door_rim``, placement
``door_rim``), each kind of the washer's garment pool × seeds (the seed draws the garment's
pose). The whole diagram inspects the drum, corrects up to ``max_corrections`` times
(`diagrams.washer_loading.run_drum_correction`), and the cloth's ground truth scores the
end: the share of scenes that end with the garment in the drum, and beside it the scenes
whose first correction had it all inside as it released (the fingers leaving can drag it
out again). Each row keeps where the garment ended (``after_end``:
`diagrams.washer_loading.Washer.garment_ends`) and its share inside at each release.

    .venv/bin/python benchmarks/washer_corrections.py --seeds 2

Writes ``benchmarks/results/washer_corrections.json``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from diagrams.bin_picking import GARMENT_POOL
from diagrams.washer_inspection import case_scenario
from diagrams.washer_loading import run_drum_correction

RESULTS = Path(__file__).resolve().parent / "results"
SIMULATION_S = 40.0  # two corrections and the inspections take about 32 s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--out", type=Path, default=RESULTS / "washer_corrections.json")
    args = parser.parse_args()
    rows = []
    for kind in GARMENT_POOL:
        for seed in range(args.seeds):
            scenario = replace(case_scenario("door_rim", kind, seed),
                               simulation_duration=SIMULATION_S)
            run = run_drum_correction(scenario)
            attempt = run["attempt"]
            rows.append({"kind": kind, "seed": seed, "before": run["before"][0],
                         "after": run["after"][0], "outcome": attempt.outcome,
                         "corrections_planned": len(attempt.corrections),
                         "corrections_executed": sum(c.executed for c in attempt.corrections),
                         "reasons": [c.reason for c in attempt.corrections if c.reason],
                         "share_inside_at_releases": [e[0]["share_inside"]
                                                      for e in run["release_ends"]],
                         "sim_time_s": run["sim_time_s"], "wall_time_s": run["wall_time_s"],
                         "after_end": run["after_ends"][0]})
            print(json.dumps(rows[-1])[:300], flush=True)
    out_before = [r for r in rows if r["before"] == "partly_out"]
    fixed = [r for r in out_before if r["after"] == "in_drum"]
    figures = {
        "scenes": len(rows), "partly_out_before": len(out_before), "in_drum_after": len(fixed),
        "fixed_rate": round(len(fixed) / len(out_before), 4) if out_before else None,
        "inside_at_first_release": sum(bool(r["share_inside_at_releases"])
                                       and r["share_inside_at_releases"][0] == 1.0
                                       for r in out_before),
        "ends": {s: sum(r["after"] == s for r in rows) for s in sorted({r["after"]
                                                                        for r in rows})},
        "detected_partial": sum(r["outcome"] == "partial" for r in rows),
        "corrections_executed": sum(r["corrections_executed"] for r in rows),
        "corrections_planned": sum(r["corrections_planned"] for r in rows),
        "rows": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(figures, indent=1))
    print(json.dumps({k: v for k, v in figures.items() if k != "rows"}, indent=1))


if __name__ == "__main__":
    main()

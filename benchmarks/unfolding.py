"""Unfolding figures (issue #9), like the paper's Table 2 (5 garment categories × 20 trials,
half single- and half double-folded; pick & place stage success 70.3 %) and beyond.

* ``trials``: seeded episodes of the whole task diagram (``diagrams.unfolding``), each a
  garment laid flat and folded by the cloth generator, perceived, picked and placed until
  flat or ``MAX_ACTIONS``; each trial's metrics are appended to the JSON as it finishes, so a
  long run can be split (``--start``: the first position in :func:`trial_order`,
  ``--count``: how many positions) and resumed.
* ``summary``: merges them into ``benchmarks/results/unfolding.json`` and prints per-stage
  success (segmentation, clustering, pick & place; aim ≥ 90 % pick & place), coverage after 1
  and 2 actions (aim ≥ 0.95 after single-fold unfolding), and planning time per capture.

    .venv/bin/python benchmarks/unfolding.py trials --trials 20
    .venv/bin/python benchmarks/unfolding.py summary
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from diagrams.unfolding import GARMENTS, episode_scenario, run_episode, summarize
from stations.scenario import load_scenario, scenario_file
from systems.cloth.garments import GARMENTS as CLOTH_GARMENTS
from systems.cloth.scenes import lay_flat

RESULTS = Path(__file__).resolve().parent / "results"
SEED0 = 3000  # trial k of a category uses seed SEED0 + k


def trial_folds(k: int, trials: int) -> int:
    """The first half of a category's trials are single-folded, the rest double-folded."""
    return 1 if k < (trials + 1) // 2 else 2


def trial_order(trials: int) -> list[int]:
    """The trials of a category in the order they run: single- and double-folded ones
    alternating (0, h, 1, h + 1, ...; h the first double-folded), so that a run stopped
    early still measures both."""
    half = (trials + 1) // 2
    singles, doubles = list(range(half)), list(range(half, trials))
    order = [k for pair in zip(singles, doubles, strict=False) for k in pair]
    return order + singles[len(doubles):]


def trials(start: int, count: int, total: int, categories: list[str], scenario_name: str,
           path: Path) -> None:
    done = json.loads(path.read_text()) if path.exists() else []
    have = {(r["garment"], r["seed"]) for r in done}
    scenario = load_scenario(filename=scenario_file("unfolding"), scenario_name=scenario_name)
    for k in trial_order(total)[start:start + count]:
        for name in categories:
            seed = SEED0 + k
            kind = GARMENTS[name]
            if (kind, seed) in have:
                continue
            record = run_episode(episode_scenario(scenario, name, trial_folds(k, total), seed))
            record["category"] = name
            done.append(record)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(done, indent=1))
            print(f"{name} seed {seed} folds {record['folds']}: stages {record['stages']}, "
                  f"coverage {record['coverage']}, {record['actions']} actions, "
                  f"{record['end_reason'][:60]}", flush=True)


def flap_share(record: dict) -> float:
    """The share of the garment its last fold turned over (``lay_flat``'s ``flap_shares``):
    the trial's own when it recorded one, else that of the same seed's fold lines laid out
    again (they are drawn before the cloth settles, so this needs no simulation)."""
    if record.get("flap_share") is not None:
        return float(record["flap_share"])
    scene = lay_flat(CLOTH_GARMENTS[record["garment"]], 0.0, (0.0, 0.0),
                     folds=record["folds"], seed=record["seed"])
    return scene.ground_truth["flap_shares"][-1]


def summary(files: list[Path], out: Path) -> dict:
    records = [r for f in files if f.exists() for r in json.loads(f.read_text())]
    for r in records:
        r["flap_share"] = round(flap_share(r), 3)
    singles = [r for r in records if r["folds"] == 1]
    figures = {
        "all": summarize(records),
        "single_fold": summarize(singles),
        "double_fold": summarize([r for r in records if r["folds"] == 2]),
        # The height map cannot tell a flap on top of a larger part from a larger flap on
        # top of a smaller part (the overlap is two layers either way); the planner reads
        # every overlap as the flap, so the second kind is picked in the flap's middle.
        "single_fold_flap_not_larger": summarize(
            [r for r in singles if r["flap_share"] <= 0.5]),
        "single_fold_flap_larger": summarize(
            [r for r in singles if r["flap_share"] > 0.5]),
        "by_category": {c: summarize([r for r in records if r.get("category") == c])
                        for c in GARMENTS if any(r.get("category") == c for r in records)},
        "paper": {"pick_place_stage_success": 0.703, "trials": 100},
        "aims": {"pick_place_stage_success": 0.9, "coverage_after_single_fold": 0.95},
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=1))
    plot_coverage(records, out.with_name("unfolding_coverage.png"))
    print(json.dumps(figures, indent=1))
    return figures


def plot_coverage(records: list[dict], path: Path) -> None:
    """Bars of the mean coverage before, after 1 and after 2 actions (a trial that ended
    earlier keeps its last value) per category, single folds left and double folds right,
    with the 0.95 aim as a line."""
    W, H, left, bottom, top = 900, 360, 50, 60, 40
    img = np.full((H, W, 3), 255, np.uint8)

    def y(v: float) -> int:
        return round(H - bottom - v * (H - bottom - top))

    for v in (0.0, 0.25, 0.5, 0.75, 1.0):
        cv2.line(img, (left, y(v)), (W - 10, y(v)), (225, 225, 225), 1)
        cv2.putText(img, f"{v:.2f}", (5, y(v) + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.line(img, (left, y(0.95)), (W - 10, y(0.95)), (0, 0, 200), 1)
    colours = ((170, 170, 170), (200, 140, 60), (60, 160, 60))
    slot = (W - left - 10) / (2 * len(GARMENTS))
    for f, folds in enumerate((1, 2)):
        for c, name in enumerate(GARMENTS):
            rows = [r["coverage"] for r in records
                    if r.get("category") == name and r["folds"] == folds and r["coverage"]]
            x0 = left + (f * len(GARMENTS) + c) * slot
            for k in range(3):
                if rows:
                    mean = float(np.mean([cov[min(k, len(cov) - 1)] for cov in rows]))
                    x = round(x0 + 8 + k * (slot - 16) / 3)
                    cv2.rectangle(img, (x, y(mean)), (round(x + (slot - 16) / 3) - 2, y(0)),
                                  colours[k], -1)
            cv2.putText(img, f"{name} x{folds}", (round(x0 + 4), H - bottom + 18),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.putText(img, "coverage: before / after 1 / after 2 actions (red: aim 0.95)",
                (left, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)
    cv2.imwrite(str(path), img)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")  # none: the summary of the saved results
    t = sub.add_parser("trials")
    t.add_argument("--start", type=int, default=0)
    t.add_argument("--count", type=int, default=None,
                   help="trial positions to run from --start (default: the rest)")
    t.add_argument("--trials", type=int, default=20, help="per category")
    t.add_argument("--categories", default=",".join(GARMENTS))
    t.add_argument("--scenario-name", default="default")
    t.add_argument("--file-tag", default="")
    sub.add_parser("summary")
    args = parser.parse_args()
    if args.command == "trials":
        categories = [c for c in args.categories.split(",") if c]
        unknown = [c for c in categories if c not in GARMENTS]
        if unknown:
            parser.error(f"--categories: unknown {', '.join(unknown)} (known: "
                         f"{', '.join(GARMENTS)})")
        count = args.trials - args.start if args.count is None else args.count
        trials(args.start, count, args.trials, categories,
               args.scenario_name, RESULTS / f"unfolding_trials{args.file_tag}.json")
    else:
        summary(sorted(RESULTS.glob("unfolding_trials*.json")), RESULTS / "unfolding.json")


if __name__ == "__main__":
    main()

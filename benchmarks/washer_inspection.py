"""Inspector accuracy on labelled renders (issue #5; ``washing_machine_loading_mgac.md`` §2.2
drum, §2.3 floor).

Seeded scenes of the four outcomes of `diagrams.washer_inspection.CASES` (garment inside the
drum, over the door's rim, on the floor, nothing at the washer) for several garment kinds,
rendered by the washer station's webcams. Each inspector is scored per scene: the right
answer (item partly outside / item fallen), and, when it reports an item, its grasp pixel on
the garment in the label image; ``accuracy`` counts both. On the same renders:

* ``paper_as_written``: §2.2's ROI as the annulus between the two circles only (2 mm
  margins) and §2.3 on the whole image (no floor area);
* ``naive_difference``: the largest blob of |I − I_ref| ≥ 50 anywhere in the image
  (closing 7 px, ≥ 150 px), its centroid as the grasp point.

Writes ``benchmarks/results/washer_inspection.json`` and a contact sheet
``washer_inspection.png`` (one scene per case: the drum camera with the ROI mask and grasp
point, the floor camera with its floor area, component and grasp point).

    .venv/bin/python benchmarks/washer_inspection.py --per-kind 2
    .venv/bin/python benchmarks/washer_inspection.py --per-kind 1 --kinds towel,skirt

``inspector_accuracy(cases_per_kind, seed)`` is the figure ``benchmarks/washer.py`` imports.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import cv2
import numpy as np

from diagrams.washer_inspection import (
    CASES,
    DRUM_CAMERA,
    FLOOR_CAMERA,
    InspectedScene,
    distance_to_garment_m,
    inspect_scene,
    on_garment,
    score,
)
from systems.inspection import DrumParams, inspect_drum, inspect_floor
from systems.inspection.floor import grasp_pixel
from systems.inspection.projection import intersect_pixels_with_plane

RESULTS = Path(__file__).resolve().parent / "results"
KINDS = ("towel", "hand_towel", "t_shirt", "polo", "skirt")
AIM = 0.98  # issue 5: inspector accuracy on labelled renders
PAPER_DRUM = DrumParams(roi_margin_m=0.002, roi_beyond_outer_m=0.0)


def naive_difference(image, reference, threshold: int = 50, min_px: int = 150):
    """(reported, grasp (row, col) or None): the largest blob of the max-channel difference
    ≥ ``threshold`` anywhere in the image, after a 7 px closing."""
    diff = np.abs(image.astype(np.int16) - reference.astype(np.int16)).max(axis=2)
    mask = (diff >= threshold).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE,
                            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7)))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count < 2 or stats[1:, cv2.CC_STAT_AREA].max() < min_px:
        return False, None
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return True, grasp_pixel(labels == k)[1]


def _row(said: bool, truth: bool, on: bool | None, distance_m: float | None) -> dict:
    row = {"reported": bool(said), "truth": truth, "answer_right": said == truth}
    if said:
        row["grasp_on_garment"] = bool(on)
        if distance_m is not None:
            row["grasp_distance_m"] = distance_m
    row["correct"] = row["answer_right"] and row.get("grasp_on_garment", True)
    return row


def baselines(scene: InspectedScene) -> dict:
    """The two baselines' rows for one scene (same keys as `score`'s)."""
    truth = CASES[scene.case]
    d, f = scene.views[DRUM_CAMERA], scene.views[FLOOR_CAMERA]
    rd, rf = scene.references[DRUM_CAMERA], scene.references[FLOOR_CAMERA]
    out = {}
    drum = inspect_drum(d.rgb, rd, d.intrinsics, d.X_WC, PAPER_DRUM, keep_images=False)
    floor = inspect_floor(f.rgb, rf, f.intrinsics, f.X_WC, keep_images=False)
    out["paper_as_written"] = {
        "drum": _row(drum.item_outside, truth.item_outside,
                     drum.item_outside and on_garment(d, drum.grasp_rc, scene.garment_labels),
                     distance_to_garment_m(drum.grasp_W, scene.particles_W)
                     if drum.item_outside else None),
        "floor": _row(floor.item_fallen, truth.item_fallen,
                      floor.item_fallen and on_garment(f, floor.grasp_rc, scene.garment_labels),
                      distance_to_garment_m(floor.grasp_W, scene.particles_W)
                      if floor.item_fallen else None)}
    naive = {}
    for name, view, ref, right in (("drum", d, rd, truth.item_outside),
                                   ("floor", f, rf, truth.item_fallen)):
        said, rc = naive_difference(view.rgb, ref)
        distance = None
        if said and name == "floor":
            p, ok = intersect_pixels_with_plane(view.intrinsics, view.X_WC, [rc], [0, 0, 0],
                                                [0, 0, 1])
            distance = distance_to_garment_m(p[0], scene.particles_W) if ok[0] else None
        naive[name] = _row(said, right, said and on_garment(view, rc, scene.garment_labels),
                           distance)
    out["naive_difference"] = naive
    return out


def _inspection_times_s(scene: InspectedScene) -> tuple[float, float]:
    d, f = scene.views[DRUM_CAMERA], scene.views[FLOOR_CAMERA]
    t0 = time.perf_counter()
    inspect_drum(d.rgb, scene.references[DRUM_CAMERA], d.intrinsics, d.X_WC, keep_images=False)
    t1 = time.perf_counter()
    inspect_floor(f.rgb, scene.references[FLOOR_CAMERA], f.intrinsics, f.X_WC,
                  roi=scene.floor_roi, keep_images=False)
    return t1 - t0, time.perf_counter() - t1


def summarize(rows: list[dict], inspector: str) -> dict:
    """Accuracy, answer accuracy, grasp-on-garment rate and grasp distances of one
    inspector's rows, in total and per case."""

    def one(subset):
        n = len(subset)
        grasps = [r for r in subset if "grasp_on_garment" in r and r["truth"]]
        dist = [r["grasp_distance_m"] for r in grasps if "grasp_distance_m" in r]
        return {
            "scenes": n,
            "correct": sum(r["correct"] for r in subset),
            "accuracy": round(sum(r["correct"] for r in subset) / n, 4) if n else None,
            "answer_accuracy": round(sum(r["answer_right"] for r in subset) / n, 4)
            if n else None,
            "grasp_on_garment_rate": round(sum(r["grasp_on_garment"] for r in grasps)
                                           / len(grasps), 4) if grasps else None,
            "mean_grasp_distance_m": round(float(np.mean(dist)), 4) if dist else None,
            "max_grasp_distance_m": round(float(np.max(dist)), 4) if dist else None,
        }

    picked = [r[inspector] for r in rows]
    out = one(picked)
    out["by_case"] = {c: one([r[inspector] for r in rows if r["case"] == c]) for c in CASES}
    return out


def plan(cases_per_kind: int, seed: int, kinds=KINDS) -> list[tuple[str, str, int]]:
    """The (case, kind, seed) of every scene: ``cases_per_kind`` seeds per case and kind."""
    if cases_per_kind < 1:
        raise ValueError(f"cases_per_kind must be >= 1, got {cases_per_kind!r}")
    return [(case, kind, seed + i) for case in CASES for kind in kinds
            for i in range(cases_per_kind)]


def inspector_accuracy(cases_per_kind: int = 2, seed: int = 0, kinds=KINDS,
                       sheet: Path | None = None, verbose: bool = False) -> dict:
    """Both inspectors' accuracy on ``len(CASES) × len(kinds) × cases_per_kind`` labelled
    renders (seeds ``seed`` …), with the baselines on the same renders. ``summary`` holds
    the headline figures (``accuracy``: both inspectors' correct answers over all their
    answers). With ``sheet``, a contact sheet of the first scene of each case is written
    there."""
    t0 = time.perf_counter()
    rows, base_rows, times, shown = [], {"paper_as_written": [], "naive_difference": []}, [], []
    for case, kind, s in plan(cases_per_kind, seed, kinds):
        scene = inspect_scene(case, kind, s)
        row = score(scene)
        rows.append(row)
        for name, b in baselines(scene).items():
            base_rows[name].append({"case": case, **b})
        times.append(_inspection_times_s(scene))
        if sheet is not None and case not in {sc.case for sc in shown}:
            shown.append(scene)
        if verbose:
            print(f"{case:9s} {kind:10s} seed {s:3d}  drum {_mark(row['drum'])}  "
                  f"floor {_mark(row['floor'])}  | {scene.drum_report.reason[:48]} | "
                  f"{scene.floor_report.reason[:40]}", flush=True)
    drum, floor = summarize(rows, "drum"), summarize(rows, "floor")
    result = {
        "summary": {"scenes": len(rows), "drum_accuracy": drum["accuracy"],
                    "floor_accuracy": floor["accuracy"],
                    "accuracy": round((drum["correct"] + floor["correct"]) / (2 * len(rows)),
                                      4),
                    "aim": AIM},
        "scenes": len(rows), "cases_per_kind": cases_per_kind, "seed": seed,
        "kinds": list(kinds), "cases": list(CASES),
        "drum": drum, "floor": floor,
        "baselines": {name: {"drum": summarize(b, "drum"), "floor": summarize(b, "floor")}
                      for name, b in base_rows.items()},
        "mean_inspection_time_s": {"drum": round(float(np.mean([t[0] for t in times])), 4),
                                   "floor": round(float(np.mean([t[1] for t in times])), 4)},
        "wall_time_s": round(time.perf_counter() - t0, 1),
        "records": rows,
    }
    if sheet is not None:
        write_contact_sheet(shown, sheet)
    return result


def _mark(row: dict) -> str:
    return ("ok  " if row["correct"] else "FAIL") + (" *" if row["reported"] else "  ")


def _tile(scene: InspectedScene) -> np.ndarray:
    """Drum camera (ROI mask in red, grasp in green) | its log-polar mask | floor camera
    (floor area in blue, component in red, grasp in green); RGB."""
    d, f = scene.views[DRUM_CAMERA], scene.views[FLOOR_CAMERA]
    dr, fr = scene.drum_report, scene.floor_report
    left = d.rgb.copy()
    if dr.grasp_rc is not None:
        cv2.circle(left, (round(dr.grasp_rc[1]), round(dr.grasp_rc[0])), 7, (0, 255, 0), 2)
    lp = np.zeros((480, 160, 3), np.uint8)
    if dr.images is not None:
        m = cv2.resize(dr.images.log_polar, (160, 480), interpolation=cv2.INTER_NEAREST)
        mask = cv2.resize(dr.images.mask, (160, 480), interpolation=cv2.INTER_NEAREST) > 0
        lp = m.copy()
        lp[mask] = (255, 0, 0)
    right = f.rgb.copy()
    contours, _ = cv2.findContours(scene.floor_roi.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(right, contours, -1, (0, 0, 255), 2)
    if fr.images is not None:
        right[fr.images.component > 0] = (0.5 * right[fr.images.component > 0]
                                          + (127, 0, 0)).astype(np.uint8)
    if fr.grasp_rc is not None:
        cv2.circle(right, (round(fr.grasp_rc[1]), round(fr.grasp_rc[0])), 7, (0, 255, 0), 2)
    tile = np.hstack([left, lp, right])
    row = score(scene)
    text = (f"{scene.case} / {scene.kind} / seed {scene.seed}:  drum outside="
            f"{dr.item_outside} ({'ok' if row['drum']['correct'] else 'WRONG'})  floor fallen="
            f"{fr.item_fallen} ({'ok' if row['floor']['correct'] else 'WRONG'})")
    cv2.rectangle(tile, (0, 0), (tile.shape[1], 30), (0, 0, 0), -1)
    cv2.putText(tile, text, (8, 21), cv2.FONT_HERSHEY_SIMPLEX, 0.65, (255, 255, 255), 1,
                cv2.LINE_AA)
    return tile


def write_contact_sheet(scenes: list[InspectedScene], path: Path) -> None:
    """One `_tile` per scene, stacked, at half size (PNG)."""
    if not scenes:
        return
    sheet = np.vstack([_tile(s) for s in scenes])
    sheet = cv2.resize(sheet, (sheet.shape[1] // 2, sheet.shape[0] // 2),
                       interpolation=cv2.INTER_AREA)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))


def print_table(result: dict) -> None:
    print(f"\n{result['scenes']} scenes ({result['cases_per_kind']} per case and kind, kinds "
          f"{', '.join(result['kinds'])}), {result['wall_time_s']} s")
    print(f"{'method':18s} {'inspector':9s} {'accuracy':>8s} {'answer':>7s} {'grasp on':>8s} "
          f"{'mean d':>7s}  per case (inside / door_rim / floor / nothing)")
    methods = {"ours": {"drum": result["drum"], "floor": result["floor"]},
               **result["baselines"]}
    for method, by in methods.items():
        for inspector in ("drum", "floor"):
            s = by[inspector]
            cases = " / ".join(f"{s['by_case'][c]['correct']}/{s['by_case'][c]['scenes']}"
                               for c in CASES)
            d = s["mean_grasp_distance_m"]
            print(f"{method:18s} {inspector:9s} {s['accuracy']:8.3f} {s['answer_accuracy']:7.3f}"
                  f" {s['grasp_on_garment_rate'] or 0:8.3f} "
                  f"{'-' if d is None else f'{100 * d:5.1f}cm':>7s}  {cases}")
    t = result["mean_inspection_time_s"]
    print(f"inspection time per image: drum {1000 * t['drum']:.1f} ms, floor "
          f"{1000 * t['floor']:.1f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-kind", type=int, default=2,
                        help="seeded scenes per case and garment kind")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kinds", default=",".join(KINDS))
    args = parser.parse_args()
    kinds = tuple(k for k in args.kinds.split(",") if k)
    RESULTS.mkdir(exist_ok=True)
    result = inspector_accuracy(args.per_kind, args.seed, kinds,
                                sheet=RESULTS / "washer_inspection.png", verbose=True)
    print_table(result)
    path = RESULTS / "washer_inspection.json"
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {path} and {RESULTS / 'washer_inspection.png'}")


if __name__ == "__main__":
    main()

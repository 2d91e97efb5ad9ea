"""Contour tracing (Osawa, Kanou & Yamada 2014) against the paper's Tables 1–3, §4.1 and §4.3.

    .venv/bin/python benchmarks/contour.py [--quick]

1. **Station traces** — the triangle (460 / 330 / 330 mm), rectangle (230 × 215 mm) and circle
   (Ø 180 mm) traced in the two-arm station (``diagrams.contour_tracing``: arm dynamics,
   joint drivers, full-pose IK, regrasps; the cloth is the flat stand-in held by the
   hanging hand). Each shape is traced once; ς = 50 and 200 (eq. 4) are applied to that same
   trace. Side-length errors, corner angles, start–end gap and E_H before / after the
   correction (eqs. 7–9, 11). Naive baseline: the traced contour's bounding box as the shape.
2. **Kinematic traces** — the same pipeline with a hand that executes every command exactly
   (``systems.contour.kinematic_trace``), no regrasp hand-overs: the tracer's own error.
3. **Corner detection** over 30 straight-edge and 4 corner pinches of the rectangle (§4.1,
   paper 96 %), repeated over 10 random pinch sets; baseline: "a corner wherever the contour
   leaves the view through the fingertip side".
4. **Local image processing time** (§4.1 Fig. 8, paper 25–50 ms): ``extract_local_contour``
   alone, and the whole cycle (with the corner test and the command), per 640 × 480 image.

Writes ``benchmarks/results/contour.json`` and prints a table.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from diagrams.contour_tracing import run_contour_tracing  # noqa: E402
from stations.scenario import load_scenario, scenario_file  # noqa: E402
from systems.contour.acquisition import (  # noqa: E402
    acquire_shape,
    osawa_outline,
    shape_report,
)
from systems.contour.dual_arm import default_acquisition  # noqa: E402
from systems.contour.finger_view import PinholeIntrinsics, render_flat_cloth  # noqa: E402
from systems.contour.form import DiscrepancyParams, shape_discrepancy  # noqa: E402
from systems.contour.kinematic_trace import (  # noqa: E402
    AXIS_MARGIN_PX,
    station_camera,
    trace_outline,
)
from systems.contour.local_image import LocalImageParams, extract_local_contour  # noqa: E402
from systems.contour.tracing_cycle import plan_cycle  # noqa: E402
from systems.contour.tracing_law import TracingParams  # noqa: E402

SHAPES = ("triangle", "rectangle", "circle")
VARSIGMAS = (50, 200)
PAPER = {
    "side_error_max_m": 0.020,
    "E_H_before": {"triangle": 0.19, "rectangle": 0.22, "circle": 0.39},
    "E_H_after": {"triangle": 0.075, "rectangle": 0.13, "circle": 0.052},
    "gap_after_m": 1.7e-10,
    "corner_detection_rate": 0.96,
    "local_image_time_s": [0.025, 0.050],
}
AIMS = {"side_error_max_m": 0.005, "E_H_after": 0.05, "corner_detection_rate": 0.98,
        "local_image_time_s": 0.005}


def _bbox_E_H(points_m: np.ndarray, shape: str) -> float:
    lo, hi = points_m.min(axis=0), points_m.max(axis=0)
    box = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]], [hi[0], lo[1]]])
    return float(shape_discrepancy(osawa_outline(shape), box,
                                   DiscrepancyParams(allow_reflection=True)).E_H)


def _figures(points_m: np.ndarray, shape: str, varsigma: int) -> dict:
    acq = acquire_shape(points_m, default_acquisition(varsigma))
    if not acq.ok:
        return {"ok": False, "reason": acq.reason}
    m = shape_report(acq, shape).as_metrics()
    errs = np.abs(np.asarray(m["side_length_errors_m"], float))
    m.update(ok=True, side_error_max_m=float(errs.max()) if errs.size else None,
             trace_return_residual_m=round(acq.loop_residual_m, 6))
    return m


def station_traces(seed: int) -> dict:
    scenario = load_scenario(filename=scenario_file("contour_tracing"), scenario_name="default")
    scenario.random_seed = seed
    out = {}
    for shape in SHAPES:
        t0 = time.perf_counter()
        timing, status, *_ = run_contour_tracing(scenario, shape, 200)
        wall = time.perf_counter() - t0
        pts = status.trace.points_m(LocalImageParams(camera=station_camera()[0],
                                                     axis_margin_px=AXIS_MARGIN_PX))
        entry = {"status": status.mode, "reason": status.reason, "images": status.trace.images,
                 "regrasps": len(status.events), "sim_time_s": timing.sim_time_s,
                 "wall_time_s": round(wall, 3),
                 "local_image_time_mean_s": float(np.mean(status.local_times_s)),
                 "E_H_naive_bbox": _bbox_E_H(pts, shape) if len(pts) > 2 else None}
        for v in VARSIGMAS:
            entry[f"varsigma_{v}"] = _figures(pts, shape, v)
        out[shape] = entry
    return out


def kinematic_traces() -> dict:
    out = {}
    for shape in SHAPES:
        tr = trace_outline(osawa_outline(shape))
        entry = {"closed": tr.closed, "reason": tr.reason, "images": tr.cycles,
                 "regrasps": tr.regrasps, "E_H_naive_bbox": _bbox_E_H(tr.points_m, shape)}
        for v in VARSIGMAS:
            entry[f"varsigma_{v}"] = _figures(tr.points_m, shape, v)
        out[shape] = entry
    return out


def _pinch_image(outline_w: np.ndarray, origin: np.ndarray, beta: float, wd: float,
                 k: PinholeIntrinsics, rng) -> np.ndarray:
    c, s = np.cos(beta), np.sin(beta)
    R = np.array([[c, -s], [s, c]])
    M = np.array([[0.0, 1.0], [-1.0, 0.0]])
    X = np.eye(4)
    X[:2, :2] = M @ R.T
    X[:2, 3] = -(M @ R.T @ origin)
    X[2, 3] = wd
    return render_flat_cloth(outline_w, X, k, rng)


def corner_pinches(seed: int, local: LocalImageParams, k: PinholeIntrinsics) -> dict:
    """30 straight-edge and 4 corner pinches of the rectangle (§4.1)."""
    rng = np.random.default_rng(seed)
    tracing = TracingParams()
    cam = local.camera
    poly_D = osawa_outline("rectangle")
    poly_w = poly_D[:, ::-1]
    n = len(poly_w)
    x_ref = tracing.g_h_ref_m - cam.fingertip_offset_m
    half = 0.5 * (cam.width_px - 1) * cam.m_per_px_col
    cases = []
    for j in range(34):
        side = j % n
        a, b = poly_w[side], poly_w[(side + 1) % n]
        L = float(np.linalg.norm(b - a))
        d = (b - a) / L
        beta0 = float(np.arctan2(-d[0], d[1]))
        if j < 30:  # straight: the view (±half) stays ≥ 10 mm from both corners
            t = rng.uniform(half + 0.01, L - half - 0.01)
            corner = None
        else:  # the corner b in the pinch, between the y_c axis ends (±24 mm)
            t = L - rng.uniform(-0.015, 0.018)
            corner = b
        beta = beta0 + np.radians(rng.uniform(-8.0, 8.0))
        depth = x_ref + rng.uniform(-0.003, 0.003)
        e = a + t * d
        c, s = np.cos(beta), np.sin(beta)
        o = e - np.array([[c, -s], [s, c]]) @ np.array([depth, 0.0])
        img = _pinch_image(poly_w, o, beta, cam.working_distance_m, k, rng)
        t0 = time.perf_counter()
        lc = extract_local_contour(img, local)
        t1 = time.perf_counter()
        dec = plan_cycle(lc, cam, tracing)
        t2 = time.perf_counter()
        found = dec.kind == "corner"
        ok = (not found) if corner is None else found
        if corner is not None and found:  # the right place: within 2 mm of the corner
            R = np.array([[c, -s], [s, c]])
            corner_c = R.T @ (corner - o)
            ok = bool(np.linalg.norm(cam.px_to_c(dec.corner_px) - corner_c) < 2e-3)
        naive = lc.ok and lc.exit_edge == "bottom"
        cases.append({"corner": corner is not None, "ok": ok,
                      "naive_ok": (not naive) if corner is None else naive,
                      "extract_s": t1 - t0, "cycle_s": t2 - t0})
    return {"rate": float(np.mean([c["ok"] for c in cases])),
            "naive_rate": float(np.mean([c["naive_ok"] for c in cases])),
            "straight_false_corners": int(sum(not c["ok"] for c in cases if not c["corner"])),
            "corners_missed": int(sum(not c["ok"] for c in cases if c["corner"])),
            "extract_s": [c["extract_s"] for c in cases],
            "cycle_s": [c["cycle_s"] for c in cases]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the station traces")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/contour.json")
    args = parser.parse_args(argv)
    geometry, k = station_camera()
    local = LocalImageParams(camera=geometry, axis_margin_px=AXIS_MARGIN_PX)
    t_start = time.perf_counter()
    pinches = [corner_pinches(seed, local, k) for seed in range(10)]
    extract = np.concatenate([p["extract_s"] for p in pinches])
    cycle = np.concatenate([p["cycle_s"] for p in pinches])
    kin = kinematic_traces()
    station = {} if args.quick else station_traces(seed=0)
    result = {
        "benchmark": "contour",
        "command": ".venv/bin/python benchmarks/contour.py",
        "machine": {"processor": platform.machine(), "python": platform.python_version()},
        "paper": PAPER, "aims": AIMS,
        "station": station,
        "kinematic": kin,
        "corner_detection": {
            "pinches_per_set": 34, "sets": len(pinches),
            "rate_first_set": pinches[0]["rate"],
            "rate_mean": float(np.mean([p["rate"] for p in pinches])),
            "rate_min": float(np.min([p["rate"] for p in pinches])),
            "naive_rate_mean": float(np.mean([p["naive_rate"] for p in pinches])),
            "straight_false_corners": int(sum(p["straight_false_corners"] for p in pinches)),
            "corners_missed": int(sum(p["corners_missed"] for p in pinches)),
        },
        "local_image_time_s": {
            "extract_median": float(np.median(extract)),
            "extract_p95": float(np.percentile(extract, 95)),
            "cycle_median": float(np.median(cycle)),
            "cycle_p95": float(np.percentile(cycle, 95)),
            "images": len(extract),
        },
        "wall_time_s": round(time.perf_counter() - t_start, 2),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    _print(result)
    return 0


def _fmt(v, scale=1.0, nd=1):
    return "—" if v is None else f"{v * scale:.{nd}f}"


def _print(r: dict) -> None:
    print(f"{'set':10} {'shape':9} {'ς':>4} {'side err max mm':>15} {'gap before mm':>13} "
          f"{'gap after mm':>12} {'E_H before':>10} {'E_H after':>9} {'E_H bbox':>8} "
          f"{'corners':>7}  corner angles (deg)")
    for name in ("station", "kinematic"):
        for shape, e in r[name].items():
            for v in VARSIGMAS:
                f = e[f"varsigma_{v}"]
                if not f.get("ok"):
                    print(f"{name:10} {shape:9} {v:>4}  no shape: {f.get('reason')}")
                    continue
                print(f"{name:10} {shape:9} {v:>4} {_fmt(f['side_error_max_m'], 1e3):>15} "
                      f"{_fmt(f['gap_before_m'], 1e3, 2):>13} "
                      f"{f['gap_after_m'] * 1e3:>12.1e} {f['E_H_before']:>10.3f} "
                      f"{f['E_H_after']:>9.3f} {_fmt(e['E_H_naive_bbox'], 1, 3):>8} "
                      f"{f['corners_detected']:>7}  "
                      f"{[round(a, 1) for a in f['corner_angles_deg']]}")
    cd = r["corner_detection"]
    print(f"corner detection: {cd['rate_first_set']:.3f} (first 34-pinch set), mean "
          f"{cd['rate_mean']:.3f}, min {cd['rate_min']:.3f} over {cd['sets']} sets; naive "
          f"{cd['naive_rate_mean']:.3f}; false corners {cd['straight_false_corners']}, "
          f"missed {cd['corners_missed']}")
    t = r["local_image_time_s"]
    print(f"local image: extract {1e3 * t['extract_median']:.2f} ms median "
          f"({1e3 * t['extract_p95']:.2f} p95), whole cycle {1e3 * t['cycle_median']:.2f} ms "
          f"median ({1e3 * t['cycle_p95']:.2f} p95) over {t['images']} images")


if __name__ == "__main__":
    sys.exit(main())

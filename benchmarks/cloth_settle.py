"""How still a crumpled pile is after `drop_on_table`'s settle: crease jitter and slumping.

The polo of `tests/systems/cloth/test_table_drop.py` (seed 4) on a 1.2 × 0.8 m table whose
top is at z = 0.75 m, over the floor. The drop's layout is perturbed by
N(0, (1e-12 m)²) per coordinate in draws 1 … N−1. Draw 0 is unperturbed. Each draw is then
relaxed (`relax_layout`) and settled for 1 s, as `drop_on_table` does. Per draw, the
benchmark records:
- the particles' speeds after the settle: mean, 99th percentile and max;
- how far the particles move over the next 0.2 s: median, 95th percentile and max.

Prints a table and writes ``benchmarks/results/cloth_settle.json``.

    .venv/bin/python benchmarks/cloth_settle.py [--draws 12]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from systems.cloth.colliders import Box, Colliders, HalfSpace
from systems.cloth.garments import GARMENTS
from systems.cloth.scenes import drop_on_table, relax_layout
from systems.cloth.solver import simulate

RESULTS = Path(__file__).resolve().parent / "results" / "cloth_settle.json"
TABLE_TOP_Z = 0.75
DT = 0.01


def table_and_floor() -> tuple[Colliders, np.ndarray]:
    table = np.eye(4)
    table[2, 3] = TABLE_TOP_Z - 0.02
    shapes = [HalfSpace(name="floor"), Box((1.2, 0.8, 0.04), name="table", mu_static=0.6,
                                           mu_kinetic=0.6)]
    return Colliders.from_shapes(shapes), np.array([np.eye(4), table])


def draw(index: int, colliders: Colliders, X_WS: np.ndarray) -> dict:
    scene = drop_on_table([GARMENTS["polo"]], colliders, X_WS, TABLE_TOP_Z, (0.0, 0.0),
                          seed=4, settle_s=0.0)
    x = scene.state.positions
    if index:
        x = x + np.random.default_rng(index).normal(size=x.shape) * 1e-12
    state = relax_layout(scene.model, replace(scene.state, positions=x), scene.params,
                         colliders, X_WS, DT)
    state = simulate(scene.model, state, scene.params, colliders, X_WS, 1.0, DT)
    later = simulate(scene.model, state, scene.params, colliders, X_WS, 0.2, DT)
    speed = np.linalg.norm(state.velocities, axis=1)
    moved = np.linalg.norm(later.positions - state.positions, axis=1)
    return {"draw": index, "speed_mean_m_s": float(speed.mean()),
            "speed_p99_m_s": float(np.percentile(speed, 99)), "speed_max_m_s": float(speed.max()),
            "moved_median_m": float(np.median(moved)),
            "moved_p95_m": float(np.percentile(moved, 95)), "moved_max_m": float(moved.max())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--draws", type=int, default=12)
    args = parser.parse_args()
    colliders, X_WS = table_and_floor()
    rows = []
    print("draw  speed mean / p99 / max (m/s)   moved in 0.2 s median / p95 / max (mm)")
    for k in range(args.draws):
        r = draw(k, colliders, X_WS)
        rows.append(r)
        print(f"{k:4d}  {r['speed_mean_m_s']:.3f} / {r['speed_p99_m_s']:.3f} / "
              f"{r['speed_max_m_s']:.3f}          {1e3 * r['moved_median_m']:.1f} / "
              f"{1e3 * r['moved_p95_m']:.1f} / {1e3 * r['moved_max_m']:.1f}", flush=True)
    summary = {k: [min(r[k] for r in rows), max(r[k] for r in rows)]
               for k in rows[0] if k != "draw"}
    summary["share_of_draws_max_speed_over_0.3"] = float(
        np.mean([r["speed_max_m_s"] > 0.3 for r in rows]))
    print("ranges:", json.dumps(summary))
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"draws": rows, "ranges": summary}, indent=1))


if __name__ == "__main__":
    main()

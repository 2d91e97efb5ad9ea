"""Cloth speed and accuracy: real-time factors and constraint error.

Cases (the colliders are the washer-loading station's, read from its scene graph):

* ``single_32x32``: one 0.5 m terry towel (32 × 32 particles) dropped from 0.3 m above (its
  middle; tilted 30°, so that one edge lands first and the rest swings down after it) the floor
  beside the arm (`OPEN_FLOOR_W`, clear of the pedestal, the washer and the
  basket's stand), falling and settling for 3 s (no self-collision);
* ``basket_5``: five garments (towel, T-shirt, polo, skirt, hand towel) folded to fit and
  dropped into the basket, settling for 3 s with self-collision;
* ``station_basket_3``: the whole washer-loading station (plant, drivers, cloth; no cameras)
  with three towels in the basket, 2 s.

For each: the real-time factor (simulated / wall time, cloth steps of 10 ms, numba compiled
beforehand) and the constraint error after every step (relative stretch |ℓ − ℓ₀| / ℓ₀ of the
distance constraints: mean and max over the run). Prints a table and writes
``benchmarks/results/cloth.json`` (keys ``single_32x32_rtf``, ``basket_5_rtf``, ...).

    .venv/bin/python benchmarks/cloth.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from stations.cloth_setup import default_collider_poses
from stations.scenario import load_scenario, scenario_file
from stations.station import hold_default_commands, make_station, station_plant
from systems.cloth.garments import GARMENTS
from systems.cloth.model import build_model
from systems.cloth.scene_graph_colliders import colliders_from_scene_graph
from systems.cloth.scenes import drop_into_basket
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

RESULTS = Path(__file__).resolve().parent / "results" / "cloth.json"
DT = 0.01
OPEN_FLOOR_W = np.array([0.3, -0.6, 0.0])  # floor with nothing on it within 0.3 m


def station_colliders():
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    scenario.cameras, scenario.depth_noise, scenario.garments = {}, {}, []
    station = make_station(scenario)
    plant = station_plant(station)
    scene_graph = station.GetSubsystemByName("scene_graph")
    scene = colliders_from_scene_graph(scene_graph.model_inspector())
    return plant, scene.colliders, default_collider_poses(plant, scene_graph, scene.geometry_ids)


def strain(model, state: ClothState) -> np.ndarray:
    d = model.distance
    length = np.linalg.norm(state.positions[d.i] - state.positions[d.j], axis=1)
    return np.abs(length - state.rest_length) / state.rest_length


def run(model, state, params, colliders, X_WS, duration_s: float) -> dict:
    step(model, state, params, colliders, X_WS, DT)  # compile
    errors = []
    start = time.perf_counter()
    for _ in range(round(duration_s / DT)):
        state = step(model, state, params, colliders, X_WS, DT).state
        errors.append(strain(model, state))
    wall = time.perf_counter() - start
    mean = float(np.mean([e.mean() for e in errors]))
    return {"rtf": duration_s / wall, "particles": model.n_particles,
            "strain_mean": mean, "strain_max": float(max(e.max() for e in errors)),
            "strain_mean_last": float(errors[-1].mean()), "final_state": state}


def main() -> None:
    plant, colliders, X_WS = station_colliders()
    context = plant.CreateDefaultContext()
    rows = {}

    towel = build_model([GARMENTS["towel"]])
    assert towel.n_particles == 32 * 32, towel.n_particles
    tilt = np.radians(30.0)
    R = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(tilt), -np.sin(tilt)],
                  [0.0, np.sin(tilt), np.cos(tilt)]])
    start = (towel.mesh.rest_positions - towel.mesh.rest_positions.mean(axis=0)) @ R.T
    start += OPEN_FLOOR_W + np.array([0.0, 0.0, 0.3])
    rows["single_32x32"] = run(towel, ClothState.at_rest(towel, start), ClothParams(),
                               colliders, X_WS, 3.0)

    basket = plant.GetModelInstanceByName("basket")
    lo = plant.GetFrameByName("rim_inner_min", basket).CalcPoseInWorld(context).translation()
    hi = plant.GetFrameByName("rim_inner_max", basket).CalcPoseInWorld(context).translation()
    specs = [GARMENTS[k] for k in ("towel", "t_shirt", "polo", "skirt", "hand_towel")]
    scene = drop_into_basket(specs, colliders, X_WS, 0.5 * (lo + hi), np.abs(hi - lo)[:2],
                             settle_s=0.0)
    rows["basket_5"] = run(scene.model, scene.state, scene.params, colliders, X_WS, 3.0)

    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default",
                             scenario_text="{garments: [{kind: towel, placement: basket, "
                                           "count: 3}], simulation_duration: 2.0}")
    scenario.cameras, scenario.depth_noise = {}, {}
    station = make_station(scenario)
    simulator = Simulator(station)
    hold_default_commands(station, simulator.get_mutable_context())
    simulator.AdvanceTo(DT)
    start_wall = time.perf_counter()
    simulator.AdvanceTo(2.0 + DT)
    rows["station_basket_3"] = {"rtf": 2.0 / (time.perf_counter() - start_wall)}

    print(f"{'case':18s} {'particles':>9s} {'RTF':>7s} {'strain mean':>12s} {'strain max':>11s}")
    for name, r in rows.items():
        mean, worst = r.get("strain_mean", float("nan")), r.get("strain_max", float("nan"))
        print(f"{name:18s} {r.get('particles', 0):9d} {r['rtf']:7.2f} {mean:12.4f} {worst:11.4f}")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    summary = {
        "benchmark": "cloth", "dt_s": DT,
        "single_32x32_rtf": round(rows["single_32x32"]["rtf"], 3),
        "basket_5_rtf": round(rows["basket_5"]["rtf"], 3),
        "station_basket_3_rtf": round(rows["station_basket_3"]["rtf"], 3),
        "cases": {name: {k: (round(v, 5) if isinstance(v, float) else v)
                         for k, v in r.items() if k != "final_state"}
                  for name, r in rows.items()},
    }
    RESULTS.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()

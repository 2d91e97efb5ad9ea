"""Where the washer-loading arm can plan a load from (issue #5, ``washing_machine_loading_mgac.md``
§2.4): whole collision-free loads (`systems.planning.load_plan.LoadPlanner`) from the
inspection pose, planned on the station's planning model (no simulation), of

- basket grasps: the basket's middle at three heights above its floor × wrinkle yaws every
  15° (`LoadPlanner.plan_load`, which turns a grasp a quarter when it has no plan);
- floor corrections: a grid over the floor strip the floor inspector looks at
  (`systems.inspection.floor_in_front_of_washer`), with the sequencer's approach leans
  (`LoadPlanner.plan_floor_load`).

Prints the shares that plan and every failure's reason; writes
``benchmarks/results/washer_reach.json`` and ``washer_reach.png`` (the floor grid over the
strip, planned or not, seen from above).

    .venv/bin/python benchmarks/washer_reach.py
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from diagrams.washer_loading import loading_params
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.grasp.types import grasp_rotation
from systems.inspection import floor_in_front_of_washer
from systems.planning.load_plan import DrumAxis, LoadPlanner

RESULTS = Path(__file__).resolve().parent / "results"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--yaw-step-deg", type=float, default=15.0)
    parser.add_argument("--heights-m", default="0.08,0.2,0.3",
                        help="basket grasp heights above its inner floor (m)")
    parser.add_argument("--floor-grid", default="4x5", help="ROWSxCOLS over the floor strip")
    parser.add_argument("--out", type=Path, default=RESULTS / "washer_reach.json")
    args = parser.parse_args()
    scenario = load_scenario(filename=scenario_file("washer_loading"), scenario_name="default")
    planner = LoadPlanner(make_planning_model(scenario))
    plant, context = planner.plant, planner.context

    def frame(name: str, model: str):
        return plant.GetFrameByName(name, plant.GetModelInstanceByName(model)
                                    ).CalcPoseInWorld(context)

    X_WO = frame("drum_opening_center", "washer")
    drum = DrumAxis(X_WO.translation(), X_WO.rotation().col(0))
    q_home = plant.GetPositions(context, planner.arm)
    params = loading_params(scenario)

    basket_rows = []
    floor_W = frame("inner_floor_center", "basket").translation()
    for dz in (float(h) for h in args.heights_m.split(",")):
        for yaw_deg in np.arange(0.0, 180.0, args.yaw_step_deg):
            a = np.radians(yaw_deg)
            R = grasp_rotation(np.array([np.cos(a), np.sin(a), 0.0]), np.array([0, 0, 1.0]))
            start = time.perf_counter()
            result = planner.plan_load(q_home, floor_W + np.array([0.0, 0.0, dz]), R,
                                       params.basket_pick, drum, params.load)
            basket_rows.append({"height_m": dz, "yaw_deg": float(yaw_deg),
                                "planned": result.success, "reason": result.reason,
                                "plan_time_s": round(time.perf_counter() - start, 2)})
            print(json.dumps(basket_rows[-1])[:240], flush=True)

    rows, cols = (int(n) for n in args.floor_grid.split("x"))
    floor_z = frame("floor", "floor").translation()[2]
    corners = floor_in_front_of_washer(X_WO, floor_z_m=floor_z)
    floor_rows = []
    for i in range(rows):
        for j in range(cols):
            u, v = (i + 0.5) / rows, (j + 0.5) / cols  # cell centres: along the axis, across
            near = corners[0] + v * (corners[3] - corners[0])
            far = corners[1] + v * (corners[2] - corners[1])
            p = near + u * (far - near)
            start = time.perf_counter()
            result = planner.plan_floor_load(q_home, p, params.floor_pick, drum,
                                             params.floor_leans_deg, params.load)
            floor_rows.append({"point_m": [round(float(c), 4) for c in p],
                               "planned": result.success, "reason": result.reason,
                               "plan_time_s": round(time.perf_counter() - start, 2)})
            print(json.dumps(floor_rows[-1])[:240], flush=True)

    figures = {
        "basket_planned": sum(r["planned"] for r in basket_rows),
        "basket_grasps": len(basket_rows),
        "floor_planned": sum(r["planned"] for r in floor_rows),
        "floor_points": len(floor_rows),
        "floor_leans_deg": list(params.floor_leans_deg),
        "floor_strip_corners_m": np.round(corners, 4).tolist(),
        "basket": basket_rows, "floor": floor_rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(figures, indent=1))
    _draw(figures, args.out.with_suffix(".png"))
    print(json.dumps({k: v for k, v in figures.items() if k not in ("basket", "floor")}))


def _draw(figures: dict, path: Path) -> None:
    """The floor strip from above, each grid point green (planned) or red (not), with the
    arm's base at the origin."""
    fig, ax = plt.subplots(figsize=(6, 6))
    c = np.array(figures["floor_strip_corners_m"])
    ax.fill(c[:, 0], c[:, 1], color="0.9", label="floor strip inspected")
    for r in figures["floor"]:
        x, y = r["point_m"][:2]
        ax.plot(x, y, "o", color="tab:green" if r["planned"] else "tab:red", ms=10)
    ax.plot(0, 0, "ks", label="arm base")
    ax.plot([], [], "o", color="tab:green", label="load planned")
    ax.plot([], [], "o", color="tab:red", label="no plan")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"floor corrections: {figures['floor_planned']} of {figures['floor_points']} "
                 f"planned; basket grasps {figures['basket_planned']} of "
                 f"{figures['basket_grasps']}", fontsize=9)
    ax.axvline(c[:, 0].max() + 0.10, color="0.4", lw=2, label="washer's front face")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()

# %% [markdown]
# # Washer loading
#
# Builds the washer-loading task diagram (station, grasp selector, drum and floor inspectors,
# loading sequencer), plans one load on the planning model and checks it for collisions,
# then runs the first seconds of the episode and shows them in Meshcat. Run as a script
# (`.venv/bin/python notebooks/washer_loading.py`) or open it as a notebook with jupytext.
# The whole episode: `laundry run washer-loading --garments 4`.

# %%
from pathlib import Path

import numpy as np

from diagrams.camera_pictures import write_camera_pictures
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.runner import make_simulator
from diagrams.washer_loading import build_washer_loading, loading_params
from stations.planning_model import make_planning_model
from stations.scenario import load_scenario, scenario_file
from systems.grasp.types import grasp_rotation
from systems.planning.load_plan import DrumAxis, LoadPlanner

# %%
scenario = load_scenario(
    filename=scenario_file("washer_loading"), scenario_name="default",
    scenario_text="{simulation_duration: 3.0}",
)

# %% [markdown]
# A load of a grasp in the middle of the basket, planned on the planning model.

# %%
planner = LoadPlanner(make_planning_model(scenario))
plant, context = planner.plant, planner.context
X_WO = plant.GetFrameByName("drum_opening_center", plant.GetModelInstanceByName("washer")
                            ).CalcPoseInWorld(context)
drum = DrumAxis(X_WO.translation(), X_WO.rotation().col(0))
floor = plant.GetFrameByName("inner_floor_center", plant.GetModelInstanceByName("basket")
                             ).CalcPoseInWorld(context).translation()
q_home = plant.GetPositions(context, planner.arm)
result = planner.plan_load(q_home, floor + np.array([0.0, 0.0, 0.08]),
                           grasp_rotation(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])),
                           loading_params(scenario).basket_pick, drum)
print(result.reason or f"plan: {result.plan.duration_s:.1f} s, phases "
      f"{sorted(set(result.plan.phase_of_knot))}")
print("collision-free:", planner.plan_is_collision_free(result.plan))

# %%
meshcat = make_meshcat()
print("Meshcat:", meshcat.web_url())
diagram, systems = build_washer_loading(scenario, "entropy", meshcat)
simulator = make_simulator(diagram, scenario)
start_recording(meshcat, live=True)
simulator.AdvanceTo(scenario.simulation_duration)
out = Path("out/notebooks/washer_loading")
save_replay(meshcat, out / "replay.html")
station = systems["station"]
station_context = station.GetMyContextFromRoot(simulator.get_context())
print([p.name for p in write_camera_pictures(station, station_context, out)])
status = systems["sequencer"].GetOutputPort("status").Eval(
    systems["sequencer"].GetMyContextFromRoot(simulator.get_context()))
print("sequencer:", status.mode, status.phase, f"{len(status.attempts)} attempt(s)")

# %% [markdown]
# # Washer loading station
#
# Builds the washer-loading station from its scenario, runs the scripted reach into the drum,
# and shows it in Meshcat. Run as a script (`.venv/bin/python notebooks/washer_loading.py`)
# or open it as a notebook with jupytext.

# %%
from pathlib import Path

import numpy as np
from pydrake.all import Simulator

from diagrams.camera_pictures import write_camera_pictures
from diagrams.replay import make_meshcat, save_replay, start_recording
from diagrams.washer_loading import build_washer_loading
from stations.scenario import load_scenario, scenario_file

# %%
scenario = load_scenario(
    filename=scenario_file("washer_loading"), scenario_name="default",
    scenario_text="{simulation_duration: 4.0}",
)
meshcat = make_meshcat()
print("Meshcat:", meshcat.web_url())
diagram, station, reach = build_washer_loading(scenario, meshcat)
print("reach knots (rad):\n", np.round(reach.q_knots, 3))

# %%
simulator = Simulator(diagram)
start_recording(meshcat, live=True)
simulator.AdvanceTo(scenario.simulation_duration)
out = Path("out/notebooks/washer_loading")
save_replay(meshcat, out / "replay.html")
station_context = station.GetMyContextFromRoot(simulator.get_context())
print([p.name for p in write_camera_pictures(station, station_context, out)])

# %%
plant = station.GetSubsystemByName("plant")
arm = plant.GetModelInstanceByName("arm")
q = station.GetOutputPort("arm.state_estimated").Eval(station_context)[:6]
print("final arm error (rad):", np.abs(q - reach.q_knots[-1]).max())

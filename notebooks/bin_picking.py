# %% [markdown]
# # Bin picking
#
# One seeded bin of the bin-picking station: the garments settle in the basket, the
# `GraspSelector` ranks grasps on the Pico Flexx-like depth image, the `PickSequencer` picks
# the best reachable one, lifts it 30 cm and holds it 2 s; the pick is scored from the cloth's
# ground truth. Run as a script (`.venv/bin/python notebooks/bin_picking.py`) or open it as a
# notebook with jupytext. Change `METHOD` to `mgac` or `wrinkledness` to compare.

# %%
from dataclasses import replace
from pathlib import Path

from diagrams.bin_picking import episode_garments, run_episode
from diagrams.replay import make_meshcat, save_replay, start_recording
from stations.scenario import load_scenario, scenario_file

METHOD = "entropy"
SEED = 4

# %%
scenario = load_scenario(filename=scenario_file("bin_picking"), scenario_name="default")
scenario = replace(scenario, random_seed=SEED, garments=episode_garments(SEED, 1))
print("garments:", [g.kind for g in scenario.garments])
meshcat = make_meshcat(camera_W=(0.0, -1.2, 2.2), target_W=(0.7, 0.0, 0.9))
print("Meshcat:", meshcat.web_url())

# %%
out = Path("out/notebooks/bin_picking")
start_recording(meshcat, live=True)
outcome = run_episode(scenario, METHOD, meshcat=meshcat, out_dir=out)
save_replay(meshcat, out / "replay.html")
print(outcome.as_metrics())
print("pictures:", sorted(p.name for p in out.glob("*.png")))

# %% [markdown]
# # Perception on real Kinect captures
#
# Runs the WiLD ironing planner and the point-cloud (entropy) grasp selector on a real
# Kinect capture of a folded towel from `../shared/data/real/textiles/` — no station needed.
# Run as a script (`.venv/bin/python notebooks/perceive_real_data.py`) or open it with jupytext.

# %%
from pathlib import Path

import numpy as np

from diagrams.perceive import perceive

capture = Path(__file__).resolve().parents[2] / "shared/data/real/textiles/towel01_1_fold.pcd"
out = Path("out/notebooks/perceive_real_data")

# %% WiLD: the largest wrinkle and the ironing path over it
wild = perceive("wild", capture, out / "wild")
print("wrinkleness:", wild["wrinkleness"], "| status:", wild["status"], wild["reason"])
print("path waypoints (m):", np.round(wild["path_m"][:3], 3), "...")

# %% Entropy grasp poses, best first
grasp = perceive("grasp", capture, out / "grasp")
for g in grasp["grasps"][:3]:
    print("grasp at", np.round(g["position_m"], 3), "score", round(g["score"], 3))
print("pictures:", sorted(p.name for p in out.rglob("*.png")))

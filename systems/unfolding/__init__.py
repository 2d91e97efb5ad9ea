"""Model-less garment unfolding (Estévez et al., §3): segmentation of the garment's height
map (§3.1), watershed clustering of its heights (§3.2) and the pick and place points of one
unfolding action by the bumpiness of candidate paths (§3.3).

``plan_unfold(cloud) -> UnfoldPlan`` is the whole pipeline (``plan_unfold_depth`` on a depth
image and camera pose); ``UnfoldPlanner`` (in ``unfold_planner_system``) wraps it as a Drake
system.
"""

from systems.unfolding.params import UnfoldParams
from systems.unfolding.pictures import write_pictures
from systems.unfolding.planner import (
    ALREADY_UNFOLDED,
    FAILED,
    NO_GARMENT,
    OK,
    UnfoldPlan,
    plan_unfold,
    plan_unfold_depth,
)

__all__ = ["ALREADY_UNFOLDED", "FAILED", "NO_GARMENT", "OK", "UnfoldParams", "UnfoldPlan",
           "plan_unfold", "plan_unfold_depth", "write_pictures"]

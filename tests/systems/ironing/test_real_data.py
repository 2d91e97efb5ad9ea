"""The planner on real Kinect-class captures (../shared/data/real/textiles, see its README):
folded towels and a blanket on a white table, seen from above at about 1 m."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from systems.ironing.fusion import CameraIntrinsics, depth_to_cloud
from systems.ironing.planner import plan_ironing

DATA = Path(__file__).resolve().parents[4] / "shared" / "data" / "real" / "textiles"
PCDS = sorted(DATA.glob("*.pcd"))


def test_the_real_captures_are_there():
    """shared/ lies beside the checkout (as in CI); its captures must not silently vanish."""
    assert len(PCDS) >= 3, f"no real captures in {DATA}"

# The captures are in the camera frame (optical axis down onto the table). World frame: the
# camera 1.2 m above the origin looking straight down, so Z is up.
X_WC = np.diag([1.0, -1.0, -1.0, 1.0])
X_WC[2, 3] = 1.2


def load_world(path: Path) -> tuple[o3d.geometry.PointCloud, np.ndarray]:
    cloud = o3d.io.read_point_cloud(str(path), remove_nan_points=False)
    p_C = np.asarray(cloud.points)
    assert p_C.shape == (640 * 480, 3)
    cloud.points = o3d.utility.Vector3dVector(p_C @ X_WC[:3, :3].T + X_WC[:3, 3])
    return cloud, p_C


@pytest.mark.parametrize("path", PCDS, ids=[p.stem for p in PCDS])
def test_pipeline_on_real_clouds_gives_a_plan_or_a_reason(path):
    cloud, p_C = load_world(path)
    assert np.isnan(p_C).any()  # the captures have no-return pixels
    plan = plan_ironing(cloud)
    assert plan.is_empty == bool(plan.reason)
    assert plan.segmentation_method == "color k-means"
    finite = np.isfinite(plan.wild_image)
    assert finite.sum() > 10_000
    assert np.all((plan.wild_image[finite] >= -1.0) & (plan.wild_image[finite] <= 1.0))
    # The table is the board: its normal is close to world Z (the camera is a few degrees
    # off vertical).
    assert plan.board_normal_W[2] > np.cos(np.radians(15))
    # The garment is darker than the white table around it.
    colors = np.asarray(cloud.colors)
    garment = np.zeros(len(colors), bool)
    ok = np.isfinite(p_C).all(axis=1)
    mask_idx = plan.projection.winner[plan.garment_mask]
    assert len(mask_idx) > 1000
    assert 0 <= plan.wrinkleness <= 1
    if plan.is_empty:
        return
    garment[plan.path_input_index] = True
    assert ok[plan.path_input_index].all()
    table = ok & ~garment
    assert colors[plan.path_input_index].mean() < colors[table].mean()
    # Waypoints are on the garment mask and a few cm above the table at most.
    assert plan.garment_mask[plan.path_px[:, 0], plan.path_px[:, 1]].all()
    heights = (plan.path_W - plan.board_point_W) @ plan.board_normal_W
    assert np.all((heights > -0.02) & (heights < 0.1))
    steps = np.abs(np.diff(plan.path_px, axis=0)).max(axis=1)
    assert np.all(steps == 1)


def test_depth_only_capture_runs_without_colour():
    """polo01_1_fold.mat: 640 lines × 480 depths in mm (transpose to 480 × 640), 0 invalid."""
    path = DATA / "polo01_1_fold.mat"
    assert path.exists(), f"no polo depth capture at {path}"
    depth = np.loadtxt(path).T / 1000.0
    assert depth.shape == (480, 640)
    K = CameraIntrinsics(640, 480, 525.0, 525.0, 319.5, 239.5)
    cloud = depth_to_cloud(depth, K, X_WC)
    assert len(cloud.points) == int((depth > 0).sum())
    plan = plan_ironing(cloud)
    assert plan.is_empty == bool(plan.reason)
    if plan.projection is not None:
        assert plan.segmentation_method == "board-plane (no colour)"
        finite = np.isfinite(plan.wild_image)
        assert np.all(np.abs(plan.wild_image[finite]) <= 1.0)
